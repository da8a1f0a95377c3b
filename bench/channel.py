"""Benchmark: time per step of this package against LAMMPS's SPH package in a
channel with walls: the body-force Poiseuille flow (2D, periodic along the
flow), ours with Adami no-slip walls (bench/in.channel.sphgrid), the SPH
package with its frozen wall particles (fix sph/stationary,
bench/in.channel.sph), on the same particles (N across, 4 wall layers on each
side, the columns of examples/poiseuille), support 3 dx (Wendland C2 h =
1.5 dx; Lucy h = 3 dx), skin 1 dx, time step and steps, wall-wall pairs
excluded from the lists in both. Every build of the plugin (bench/speed.py:
AVX2, AVX-512 where the CPU has it, native) alternates with the SPH package in
every round; medians and their ratios reported.

    .venv/bin/python bench/channel.py [--N 40 80] [--steps 4000] [--rounds 5]
                                      [--march x86-64-v3 x86-64-v4]
                                      [--baseline LABEL=PATH ...] [--dim 3]

--baseline adds a build of another commit (before a change) as a column of
its own, so that the change is a ratio measured in the same run.

--dim 3 runs the same channel in 3D, with as many columns along z as along
x (default there: N 20 40, 500 steps).

Writes bench/results/channel_vs_sph.json and .md (channel_vs_sph_3d.* with
--dim 3).
"""

import argparse
import os

import common


def markdown(data):
    """The Markdown of a result (the JSON this script writes)."""
    builds = data["provenance"]["builds"]
    dim = data.get("dim", 2)
    md = [f"# This package against LAMMPS's SPH package in a channel with walls, {dim}D, 1 rank", "",
          "Body-force Poiseuille flow, periodic along the flow; ours with Adami no-slip walls, the SPH package "
          "with frozen wall particles (fix sph/stationary); the same particles (N across, 4 wall layers a side"
          f"{', periodic along z with as many columns as along x' if dim == 3 else ''}), "
          "Tait EOS, Morris viscosity, continuity density, support 3 dx (Wendland C2 h = 1.5 dx; Lucy h = 3 dx), "
          f"skin 1 dx, wall-wall pairs excluded from the lists, the same time step, {data['steps']} steps from "
          f"rest; median of {data['rounds']} alternating rounds (bench/channel.py, bench/in.channel.sphgrid and "
          "bench/in.channel.sph).", ""]
    md += common.machine_lines(builds, data["load_average_start"], data["provenance"])
    md += common.cpu_use_line(data["rows"])
    if data["rebuilt_during_run"]:
        md += [f"Warning: the plugin of {', '.join(data['rebuilt_during_run'])} was rebuilt during the run.", ""]
    return "\n".join(md + common.against_sph_tables(data["rows"], builds, first="N across (particles)",
                                                    key=lambda r: f"{r['N']} ({r['atoms']})"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--N", type=int, nargs="+", help="fluid particles across the channel (default 40 80; 3D 20 40)")
    ap.add_argument("--steps", type=int, help="steps of a run (default 4000; 3D 500)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--march", nargs="*", default=list(common.PORTABLE),
                    help="portable builds besides the native one (default: %(default)s)")
    ap.add_argument("--baseline", action="append", metavar="LABEL=PATH",
                    help="also a build of another commit (e.g. before a change), as a column of its own")
    a = ap.parse_args()
    a.N = a.N or ([40, 80] if a.dim == 2 else [20, 40])
    a.steps = a.steps or (4000 if a.dim == 2 else 500)
    load = os.getloadavg()
    builds = common.add_baselines(common.plugin_builds(a.march), a.baseline)
    cases = [(N, {"N": N, "steps": a.steps, "dim": a.dim}) for N in a.N]
    rows = common.against_sph(cases, common.HERE / "in.channel.sphgrid", common.HERE / "in.channel.sph", builds,
                              a.rounds, log=lambda s: print(f"N={s}", flush=True))
    for r in rows:
        r["N"] = r["case"]
    where = dict(common.provenance(), builds=builds)
    name = "channel_vs_sph" if a.dim == 2 else "channel_vs_sph_3d"
    data = {"benchmark": name, "dim": a.dim, "steps": a.steps, "rounds": a.rounds, "load_average_start": list(load),
            "rebuilt_during_run": common.builds_changed(builds), "rows": rows, "provenance": where}
    md = markdown(data)
    common.save(name, data, md)
    print(md)


if __name__ == "__main__":
    main()
