"""Benchmark: the Pair time against the windows and gathered blocks of the lists.

The pair loops of pair sphgrid walk each half list in windows of 8
consecutive particle indices (one vector load per column) and gather the j
of windows with fewer than 3 pairs in blocks of 8 (sphgrid_loops.cpp,
for_neighbors). How many windows a list needs depends on how close in
memory the neighbours of a particle are, so on atom_modify sort. This runs
the 2D speed deck at several h/dx (several list lengths) with the deck's
sorting, and at the first h/dx without sorting, alternating the variants in
every round. It reports the median Pair time per step beside the windows,
gathered blocks, candidates and pairs inside the support per particle (the
first three from the style's set-up line, the pairs from LAMMPS's count).

    .venv/bin/python bench/windows.py [--n 128] [--steps 300] [--rounds 3] [--hdx 1.5 2.1 3.0]

Writes bench/results/windows.json and .md.
"""

import argparse

import numpy as np

import common
from common import HERE, alternate, parse, save, thermo

SKIN = 0.3    # in.speed.sphgrid's default skin, in dx


def run(n, steps, hdx, sort):
    out = common.run(HERE / "in.speed.sphgrid", {"n": n, "steps": steps, "hdx": hdx, "sort": sort,
                                                 "count": "yes"}).output
    timed = out[:out.index("Loop time of", out.index("Loop time of") + 1)]    # the timed run, not the count
    r = parse(timed)    # with the windows of the style's set-up line (common.parse)
    # the count run's thermo: c_pairs sums the pairs over both particles of each pair
    r["pairs"] = thermo(out)[-1]["c_pairs"] / 2.0
    return r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=128)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--hdx", type=float, nargs="+", default=[1.5, 2.1, 3.0])
    a = ap.parse_args()
    variants = {(h, 200): (lambda h=h: run(a.n, a.steps, h, 200)) for h in a.hdx}
    variants[(a.hdx[0], 0)] = lambda: run(a.n, a.steps, a.hdx[0], 0)
    res = alternate(variants, a.rounds)
    rows = []
    for (h, sort), rr in res.items():
        atoms = rr[0]["atoms"]
        rows.append({"hdx": h, "sort": sort, "atoms": atoms,
                     "pair_per_step": float(np.median([r["pair"] for r in rr])) / a.steps,
                     "candidates_per_particle": float(np.median([r["neighbors"] for r in rr])) / atoms,
                     "pairs_per_particle": float(np.median([r["pairs"] for r in rr])) / atoms,
                     "windows_per_particle": rr[0]["windows"], "blocks_per_particle": rr[0]["blocks"],
                     "candidates_in_windows": rr[0]["in_windows"], "lanes": rr[0]["lanes"],
                     "samples": [r["pair"] for r in rr]})
    b = rows[0]
    units = lambda r: r["windows_per_particle"] + r["blocks_per_particle"]
    md = ["# Pair time against the windows and gathered blocks of the lists (2D speed deck, 1 rank)", "",
          f"bench/windows.py; {b['atoms']} particles, Wendland C2, skin {SKIN} dx, {a.steps} steps, "
          f"median of {a.rounds} alternating rounds of LAMMPS's Pair time. Windows of {b['lanes']} consecutive "
          "particles and gathered blocks per particle: the style's set-up line; candidates and pairs inside "
          "the support: LAMMPS's counts per particle. sort: atom_modify sort every that many steps (0: never).",
          "",
          "| h/dx | sort | Pair ms/step | candidates | in windows | windows | gathered blocks | pairs inside | "
          "Pair time ratio | windows + blocks ratio | pairs ratio |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['hdx']} | {r['sort']} | {1e3 * r['pair_per_step']:.3f} | {r['candidates_per_particle']:.1f} | "
                  f"{100 * r['candidates_in_windows']:.0f} % | {r['windows_per_particle']:.2f} | "
                  f"{r['blocks_per_particle']:.2f} | {r['pairs_per_particle']:.1f} | "
                  f"{r['pair_per_step'] / b['pair_per_step']:.2f} | {units(r) / units(b):.2f} | "
                  f"{r['pairs_per_particle'] / b['pairs_per_particle']:.2f} |")
    md.append("")
    save("windows", {"benchmark": "windows", "n": a.n, "steps": a.steps, "rounds": a.rounds, "rows": rows},
         "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
