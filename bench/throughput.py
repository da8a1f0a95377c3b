"""Benchmark: pair throughput of the force loop, 3D.

Pair interactions inside the support processed per second per core: the
periodic 3D speed deck (bench/in.speed.sphgrid: Wendland C2, h = 1.5 dx,
Morris viscosity, continuity density; uniform h), 1 rank. The pairs inside
the support are counted by compute sphgrid/atom after the timed run (each
pair once); the time is LAMMPS's Pair time, which holds the pair loop and
the per-particle preparation (prepare_particles, a few per cent). With
--perf, `perf stat` gives the core's cycles over the run, so the cycles per
pair are measured, not assumed.

    .venv/bin/python bench/throughput.py [--n 32] [--rounds 5] [--perf]

Writes bench/results/throughput.json and .md.
"""

import argparse
import re
import shutil
import subprocess

import common


def perf_cycles(n, steps):
    """Cycles and instructions of one whole run under perf stat (user space)."""
    e = common.env()
    cmd = ["perf", "stat", "-x", ",", "-e", "cycles:u,instructions:u", e["SPHGRID_LMP"], "-in",
           str(common.HERE / "in.speed.sphgrid"), "-log", "none", "-screen", "none", "-var", "plugin",
           e["SPHGRID_PLUGIN"], "-var", "n", str(n), "-var", "dim", "3", "-var", "steps", str(steps)]
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=common.RESULTS)
    vals = {}
    for line in p.stderr.splitlines():
        w = line.split(",")
        if len(w) > 2 and re.match(r"^[0-9]+$", w[0]):
            vals[w[2].split(":")[0]] = float(w[0])
    return vals


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--perf", action="store_true")
    a = ap.parse_args()
    v = {"n": a.n, "dim": 3, "steps": a.steps}
    res = common.alternate({"run": lambda: common.run_lmp(common.HERE / "in.speed.sphgrid", v)}, a.rounds,
                           log=lambda s: print(s, flush=True))["run"]
    r0 = res[0]
    # the pairs at the end of the same run, counted by compute sphgrid/atom (each pair at both particles)
    counted = common.run_lmp(common.HERE / "in.speed.sphgrid", dict(v, count="yes"))
    pairs = counted["thermo"][-1]["c_pairs"] / 2.0
    pair_time = common.median(res, "pair") / a.steps
    loop_time = common.median(res, "loop") / a.steps
    row = {"atoms": r0["atoms"], "steps": a.steps, "pairs_in_support": pairs, "candidates": r0.get("neighbors"),
           "pair_s_per_step": pair_time, "loop_s_per_step": loop_time,
           "pairs_per_s": pairs / pair_time, "pairs_per_s_loop": pairs / loop_time}
    if "windows" in r0:
        # every lane of a window and of a gathered block is computed
        lanes = (r0["windows"] + r0["blocks"]) * r0["lanes"] * r0["atoms"]
        row.update(windows_per_particle=r0["windows"], blocks_per_particle=r0["blocks"], lanes=r0["lanes"],
                   candidates_in_windows=r0["in_windows"], lanes_computed=lanes, useful_lanes=pairs / lanes)
    if a.perf and shutil.which("perf"):
        pc = perf_cycles(a.n, a.steps)
        if "cycles" in pc:
            # the whole run's cycles over its wall time give the clock; Pair's share of them the cycles per pair
            row["cycles_total"] = pc["cycles"]
            row["instructions_total"] = pc.get("instructions")
            row["cycles_per_pair"] = pc["cycles"] * (r0["pair"] / r0["wall"]) / (pairs * a.steps)
            row["ghz"] = pc["cycles"] / r0["wall"] / 1e9
    md = ["# Pair throughput (3D, 1 rank)", "",
          f"bench/throughput.py; periodic 3D speed deck, {row['atoms']} particles, Wendland C2 h = 1.5 dx, "
          f"Morris viscosity, continuity density; median of {a.rounds} runs of {a.steps} steps.", "",
          "| particles | pairs inside the support | list candidates | Pair ms/step | pairs per second (Pair) | "
          "pairs per second (whole step) |", "|---|---|---|---|---|---|",
          f"| {row['atoms']} | {pairs:.0f} | {row['candidates']} | {1e3 * pair_time:.2f} | "
          f"{row['pairs_per_s']:.3g} | {row['pairs_per_s_loop']:.3g} |"]
    if "useful_lanes" in row:
        md += ["", f"The style's set-up line: {row['windows_per_particle']:.2f} windows of {row['lanes']} "
                   f"consecutive particles and {row['blocks_per_particle']:.2f} gathered blocks per particle "
                   f"({100 * row['candidates_in_windows']:.0f} % of the candidates in windows): "
                   f"{row['lanes_computed'] / row['atoms']:.0f} lanes computed per particle per pass for "
                   f"{pairs / row['atoms']:.1f} pairs inside the support, {100 * row['useful_lanes']:.0f} % of the "
                   "lanes useful."]
    if "cycles_per_pair" in row:
        md += ["", f"perf stat: {row['ghz']:.2f} GHz average clock over the run; about "
                   f"{row['cycles_per_pair']:.0f} cycles per pair inside the support."]
    common.save("throughput", {"benchmark": "throughput", "rounds": a.rounds, "row": row}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
