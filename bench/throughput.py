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
from sphgrid import runner


def perf_run(perf, n, steps):
    """One run of the 3D speed deck under a perf command (its output in the Result's)."""
    cmd = common.lmp_command(common.HERE / "in.speed.sphgrid", {"n": n, "dim": 3, "steps": steps},
                             screen="none", nocite=False, wrapper=perf)
    return runner.execute(cmd, common.RESULTS)


def perf_cycles(n, steps):
    """Cycles and instructions of one whole run under perf stat (user space)."""
    r = perf_run(["perf", "stat", "-x", ",", "-e", "cycles:u,instructions:u"], n, steps)
    vals = {}
    for line in r.output.splitlines():
        w = line.split(",")
        if len(w) > 2 and re.match(r"^[0-9]+$", w[0]):
            vals[w[2].split(":")[0]] = float(w[0])
    return vals


def perf_split(n, steps):
    """Shares of the run's samples (perf record, cpu-clock when the machine
    has no hardware counters) in the force loop, in the continuity-rate loop
    and in the whole pair style."""
    data = common.RESULTS / "throughput.perf.data"
    if perf_run(["perf", "record", "-q", "-o", str(data)], n, steps).rc != 0:
        return {}
    rep = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "symbol"],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True).stdout
    data.unlink(missing_ok=True)
    share = {"force": 0.0, "rate": 0.0, "pair": 0.0}
    for line in rep.splitlines():
        m = re.match(r"\s*([0-9.]+)%\s+\[\.\]\s+(.*)", line)
        if not m:
            continue
        if "PairSPHGrid::" in m.group(2):
            share["pair"] += float(m.group(1)) / 100.0
        if "PairSPHGrid::eval_forces<3" in m.group(2):
            share["force"] += float(m.group(1)) / 100.0
        elif "PairSPHGrid::eval_rate<3" in m.group(2):
            share["rate"] += float(m.group(1)) / 100.0
    return share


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
                   candidates_in_windows=r0["in_windows"], lanes_computed=lanes, useful_lanes=pairs / lanes,
                   list_lanes_computed=lanes, list_useful_lanes=pairs / lanes)
    if "pruned_lanes" in r0:
        # between LAMMPS's list builds the loops walk the pruned windows (pair_style sphgrid prune auto)
        lanes = r0["pruned_lanes"] * r0["atoms"]
        row.update(pruned_windows_per_particle=r0["pruned_windows"], pruned_blocks_per_particle=r0["pruned_blocks"],
                   prune_margin=r0["prune_margin"], prunes=r0.get("prunes"), list_builds=r0.get("list_builds"),
                   unpruned_lanes_computed=r0["unpruned_lanes"] * r0["atoms"], lanes_computed=lanes,
                   useful_lanes=pairs / lanes)
    if a.perf and shutil.which("perf"):
        pc = perf_cycles(a.n, a.steps)
        if "cycles" in pc:
            # the whole run's cycles over its wall time give the clock; Pair's share of them the cycles per pair
            row["cycles_total"] = pc["cycles"]
            row["instructions_total"] = pc.get("instructions")
            row["cycles_per_pair"] = pc["cycles"] * (r0["pair"] / r0["wall"]) / (pairs * a.steps)
            row["ghz"] = pc["cycles"] / r0["wall"] / 1e9
    if a.perf and shutil.which("perf"):
        sp = perf_split(a.n, a.steps)
        if sp.get("force", 0.0) > 0.0:
            # the force loop's time: its share of the pair style's samples in a
            # run of the same steps, times the median Pair time
            row["force_share"], row["rate_share"], row["pair_share"] = sp["force"], sp["rate"], sp["pair"]
            row["force_s_per_step"] = pair_time * sp["force"] / sp["pair"]
            row["pairs_per_s_force_loop"] = pairs / row["force_s_per_step"]
            row["pairs_per_s_rate_loop"] = pairs / (pair_time * sp["rate"] / sp["pair"])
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
                   f"{row['list_lanes_computed'] / row['atoms']:.0f} lanes per particle per pass for "
                   f"{pairs / row['atoms']:.1f} pairs inside the support, {100 * row['list_useful_lanes']:.0f} % of "
                   "the lanes useful, on the whole list (the gathered blocks counted as 8 lanes)."]
    if "pruned_windows_per_particle" in row:
        md += ["", f"Pruned at set-up to the support + {row['prune_margin']:.3g} m: "
                   f"{row['pruned_windows_per_particle']:.2f} windows and {row['pruned_blocks_per_particle']:.2f} "
                   f"gathered blocks per particle, {row['lanes_computed'] / row['atoms']:.0f} lanes per particle per "
                   f"pass ({row['unpruned_lanes_computed'] / row['atoms']:.0f} without pruning), "
                   f"{100 * row['useful_lanes']:.0f} % of them useful; {row['prunes']:.0f} prunes and "
                   f"{row['list_builds']:.0f} list builds in {a.steps} steps."]
    if "cycles_per_pair" in row:
        md += ["", f"perf stat: {row['ghz']:.2f} GHz average clock over the run; about "
                   f"{row['cycles_per_pair']:.0f} cycles per pair inside the support."]
    if "pairs_per_s_force_loop" in row:
        md += ["", f"perf record, one run of the same steps: of the pair style's samples the force loop "
                   f"(eval_forces) took {100 * row['force_share'] / row['pair_share']:.0f} % and the "
                   f"continuity-rate loop {100 * row['rate_share'] / row['pair_share']:.0f} %; with the median "
                   "Pair time the force loop processed "
                   f"{row['pairs_per_s_force_loop']:.3g} pairs inside the support per second and the rate loop "
                   f"{row['pairs_per_s_rate_loop']:.3g} (the Pair time also holds the column refresh and the "
                   "communication)."]
    common.save("throughput", {"benchmark": "throughput", "rounds": a.rounds, "row": row}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
