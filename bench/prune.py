"""Benchmark: the Pair time with and without pruning of the pair lists.

Between LAMMPS's list builds pair sphgrid walks the pairs within the
support + a margin at the last prune (pair_style sphgrid prune auto, the
default), instead of the whole list, which holds the pairs within the
support + skin (prune no). This runs the speed decks (bench/in.speed.sphgrid:
Wendland C2, h = 1.5 dx, skin 0.3 dx, Morris viscosity, continuity density)
in 2D and 3D with prune no, prune auto and a fixed margin of skin/8,
alternating the variants in every round, and reports the median Pair and
loop times per step, their ratios to prune no, and from the style's log
the lanes computed per particle per pass and the prunes and list builds of
the run.

    .venv/bin/python bench/prune.py [--rounds 7]

Writes bench/results/prune.json and .md.
"""

import argparse

from common import HERE, alternate, median, run_lmp, save

DECKS = {"2d": {"dim": 2, "n": 256, "steps": 300}, "3d": {"dim": 3, "n": 32, "steps": 100}}
SKIN_DX = 0.3
DX = 1.0e-3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=7)
    a = ap.parse_args()
    prunes = {"no": "no", "auto": "auto", "skin/8": f"{SKIN_DX * DX / 8:.6g}"}
    variants = {(d, p): (lambda v=v, p=pv: run_lmp(HERE / "in.speed.sphgrid", dict(v, prune=p)))
                for d, v in DECKS.items() for p, pv in prunes.items()}
    res = alternate(variants, a.rounds, log=lambda s: print(s, flush=True))
    rows = []
    for (d, p), rr in res.items():
        steps = DECKS[d]["steps"]
        r0 = rr[0]
        rows.append({"deck": d, "prune": p, "atoms": r0["atoms"], "steps": steps,
                     "pair_per_step": median(rr, "pair") / steps, "loop_per_step": median(rr, "loop") / steps,
                     "lanes_per_particle": r0.get("pruned_lanes"),
                     "unpruned_lanes_per_particle": r0.get("unpruned_lanes"),
                     "prunes": r0.get("prunes", 0.0), "list_builds": r0.get("builds"),
                     "prune_margin": r0.get("prune_margin"),
                     "samples": [r["pair"] for r in rr]})
    base = {r["deck"]: r for r in rows if r["prune"] == "no"}
    for r in rows:    # prune no walks the lanes the pruned runs log as "without pruning"
        if r["prune"] != "no" and r["unpruned_lanes_per_particle"]:
            base[r["deck"]]["lanes_per_particle"] = r["unpruned_lanes_per_particle"]
    md = ["# Pruning the pair lists (speed decks, 1 rank)", "",
          f"bench/prune.py; Wendland C2, h = 1.5 dx, skin {SKIN_DX} dx; median of {a.rounds} alternating rounds "
          "of LAMMPS's Pair and loop times. Lanes per particle per pass: from the style's set-up line (prune "
          "no: its lanes without pruning). Prunes and list builds: over the run.",
          "",
          "| deck | particles | prune | margin at set-up | Pair ms/step | loop ms/step | Pair / prune no | "
          "loop / prune no | lanes per particle | prunes | list builds |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        b = base[r["deck"]]
        margin = f"{r['prune_margin']:.3g}" if r["prune_margin"] else "-"
        md.append(f"| {r['deck']} | {r['atoms']} | {r['prune']} | {margin} | {1e3 * r['pair_per_step']:.3f} | "
                  f"{1e3 * r['loop_per_step']:.3f} | {r['pair_per_step'] / b['pair_per_step']:.3f} | "
                  f"{r['loop_per_step'] / b['loop_per_step']:.3f} | {r['lanes_per_particle']:.0f} | "
                  f"{r['prunes']:.0f} | {r['list_builds']} |")
    md.append("")
    save("prune", {"benchmark": "prune", "rounds": a.rounds, "decks": DECKS, "rows": rows}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
