"""Benchmark: two builds of the plugin side by side on the speed decks.

For a change that must keep the speed (a restructure) or claims a speed-up:
the speed deck (bench/in.speed.sphgrid: periodic box, Tait, Morris
viscosity, continuity density) and the wall-bounded Poiseuille deck, in 2D
and 3D, with this tree's plugin and another (--other), alternating in every
round; medians of the Pair time and of the whole loop per step, and their
ratios (other / this: above 1 means this build is faster).

    .venv/bin/python bench/builds.py --other /path/to/old/sphgridplugin.so --label "restructure"

Writes bench/results/builds.json and .md.
"""

import argparse
from pathlib import Path

import common

TOP = Path(__file__).resolve().parent.parent
CASES = [
    ("periodic 2D, 16384 particles", common.HERE / "in.speed.sphgrid", {"n": 128, "dim": 2, "steps": 200}),
    ("periodic 3D, 13824 particles", common.HERE / "in.speed.sphgrid", {"n": 24, "dim": 3, "steps": 100}),
    ("Poiseuille 2D, Adami walls, N = 40", TOP / "examples/poiseuille/in.poiseuille", {"N": 40, "tend": 0.05}),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--other", required=True)
    ap.add_argument("--plugin", default=str(TOP / "build/sphgridplugin.so"))
    ap.add_argument("--label", default="")
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    rows = []
    for name, deck, v in CASES:
        variants = {
            "this": lambda: common.run_lmp(deck, {**v, "plugin": a.plugin}),
            "other": lambda: common.run_lmp(deck, {**v, "plugin": a.other}),
        }
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"{name}: {s}", flush=True))
        row = {"case": name, "variables": v, "rounds": a.rounds}
        for k in ("this", "other"):
            steps = res[k][0]["steps"]
            row[k] = {"pair_per_step": common.median(res[k], "pair") / steps,
                      "loop_per_step": common.median(res[k], "loop") / steps, "steps": steps}
        row["pair_ratio"] = row["other"]["pair_per_step"] / row["this"]["pair_per_step"]
        row["loop_ratio"] = row["other"]["loop_per_step"] / row["this"]["loop_per_step"]
        rows.append(row)
        print(f"{name}: Pair other/this {row['pair_ratio']:.3f}, loop {row['loop_ratio']:.3f}", flush=True)
    where = common.provenance()
    md = [f"# Two builds side by side: {a.label}", "",
          f"This: {a.plugin}; other: {a.other}.",
          f"Machine: {where['cpu_model']}, built for {where['isa']} ({where['compiler_flags']}), "
          f"commit {where['commit']}. Medians of {a.rounds} alternating rounds.", "",
          "| case | Pair/step this (ms) | other (ms) | other/this | loop/step this (ms) | other (ms) | other/this |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['case']} | {1e3 * r['this']['pair_per_step']:.3f} | {1e3 * r['other']['pair_per_step']:.3f} "
                  f"| {r['pair_ratio']:.3f} | {1e3 * r['this']['loop_per_step']:.3f} | "
                  f"{1e3 * r['other']['loop_per_step']:.3f} | {r['loop_ratio']:.3f} |")
    common.save("builds", {"label": a.label, "plugin": a.plugin, "other": a.other, "cases": rows}, "\n".join(md) + "\n")


if __name__ == "__main__":
    main()
