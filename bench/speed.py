"""Benchmark: time per step of this package against LAMMPS's SPH package on
the same physics (Tait equation of state, Morris viscosity, continuity
density; the same particles, support 3 dx, neighbour skin, steps), side by
side: every build alternates with the SPH package in every round, medians and
their ratios reported.

The builds: the portable ones of bench/isa_builds.sh (build-isa/x86-64-v3,
AVX2, and build-isa/x86-64-v4, AVX-512, where the CPU has AVX-512 F: else its
column says "not available"), configured and built when missing, and
build/sphgridplugin.so (-march=native). --march with no value runs the
native build alone.

    .venv/bin/python bench/speed.py [--n 128 256] [--dim 2] [--steps 100] [--rounds 5]
                                    [--march x86-64-v3 x86-64-v4]

Writes bench/results/speed_vs_sph.json and .md (speed_vs_sph_3d.* with --dim 3).
"""

import argparse
import os

import common


def markdown(data):
    """The Markdown of a result (the JSON this script writes)."""
    builds = data["provenance"]["builds"]
    md = [f"# This package against LAMMPS's SPH package, {data['dim']}D, same physics, 1 rank", "",
          "Tait EOS, Morris viscosity, continuity density, support 3 dx (Wendland C2 h = 1.5 dx; Lucy h = 3 dx), "
          f"skin 0.3 dx, {data['steps']} steps; median of {data['rounds']} alternating rounds (bench/speed.py).", ""]
    md += common.machine_lines(builds, data["load_average_start"], data["provenance"])
    md += common.cpu_use_line(data["rows"])
    if data["rebuilt_during_run"]:
        md += [f"Warning: the plugin of {', '.join(data['rebuilt_during_run'])} was rebuilt during the run.", ""]
    return "\n".join(md + common.against_sph_tables(data["rows"], builds))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--march", nargs="*", default=list(common.PORTABLE),
                    help="portable builds besides the native one (default: %(default)s)")
    ap.add_argument("--baseline", action="append", metavar="LABEL=PATH",
                    help="also a build of another commit (e.g. before a change), as a column of its own")
    a = ap.parse_args()
    load = os.getloadavg()
    builds = common.add_baselines(common.plugin_builds(a.march), a.baseline)
    cases = [(n, {"n": n, "dim": a.dim, "steps": a.steps}) for n in a.n]
    rows = common.against_sph(cases, common.HERE / "in.speed.sphgrid", common.HERE / "in.speed.sph", builds,
                              a.rounds, log=lambda s: print(f"n={s}", flush=True))
    for r in rows:
        r["n"] = r["case"]
    where = dict(common.provenance(), builds=builds)
    data = {"benchmark": "speed_vs_sph", "dim": a.dim, "steps": a.steps, "rounds": a.rounds,
            "load_average_start": list(load), "rebuilt_during_run": common.builds_changed(builds), "rows": rows,
            "provenance": where}
    md = markdown(data)
    common.save("speed_vs_sph" if a.dim == 2 else f"speed_vs_sph_{a.dim}d", data, md)
    print(md)


if __name__ == "__main__":
    main()
