"""Benchmark: does the Pair time follow the pairs or the blocks of neighbours?

The pair loops of pair sphgrid walk each neighbour list in blocks of 8
(one AVX-512 vector, pair_sphgrid.cpp neighbor_blocks); a block past the
list's end is computed in full. This runs the 2D speed deck at several h/dx
(so several list lengths), alternating them in every round, and reports the
median Pair time per step next to the list candidates, the blocks and the
pairs inside the support, each as a ratio to the smallest h/dx.

    .venv/bin/python bench/blocks.py [--n 128] [--steps 300] [--rounds 3] [--hdx 1.5 2.1 3.0]

The blocks per particle are ceil(mean half-list length / 8) on an ideal
square lattice with the deck's cut-off (2h + skin), an estimate: LAMMPS's
half lists are not all of the same length; the candidates and pairs are
LAMMPS's counts of the run. Writes bench/results/blocks.json
and .md.
"""

import argparse
import math
import os
import subprocess

import numpy as np

from common import HERE, RESULTS, alternate, env, parse, save, thermo

LANES = 8
SKIN = 0.3    # in.speed.sphgrid's default skin, in dx


def lattice_blocks(hdx):
    """ceil(mean half-list length / LANES) on a square lattice (cut-off in dx)."""
    rc = 2.0 * hdx + SKIN
    m = int(rc) + 1
    full = sum(1 for a in range(-m, m + 1) for b in range(-m, m + 1) if (a or b) and a * a + b * b < rc * rc)
    # LAMMPS's half/bin/newton lists give each particle half of its neighbours
    return math.ceil(full / 2 / LANES)


def run(e, n, steps, hdx):
    cmd = [e["SPHGRID_LMP"], "-in", str(HERE / "in.speed.sphgrid"), "-log", "none", "-nocite",
           "-var", "plugin", e["SPHGRID_PLUGIN"], "-var", "n", str(n), "-var", "steps", str(steps),
           "-var", "hdx", str(hdx), "-var", "count", "yes"]
    work = RESULTS / "tmp"
    work.mkdir(parents=True, exist_ok=True)
    out = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         env=dict(os.environ, OMP_NUM_THREADS="1"), check=True).stdout
    timed = out[:out.index("Loop time of", out.index("Loop time of") + 1)]    # the timed run, not the count
    r = parse(timed)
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
    e = env()
    res = alternate({h: (lambda h=h: run(e, a.n, a.steps, h)) for h in a.hdx}, a.rounds)
    rows = []
    for h in a.hdx:
        rr = res[h]
        atoms = rr[0]["atoms"]
        rows.append({"hdx": h, "atoms": atoms, "pair_per_step": float(np.median([r["pair"] for r in rr])) / a.steps,
                     "candidates_per_particle": float(np.median([r["neighbors"] for r in rr])) / atoms,
                     "pairs_per_particle": float(np.median([r["pairs"] for r in rr])) / atoms,
                     "blocks_per_particle": lattice_blocks(h),
                     "samples": [r["pair"] for r in rr]})
    b = rows[0]
    md = ["# Pair time against the blocks of neighbours (2D speed deck, 1 rank)", "",
          f"bench/blocks.py; {b['atoms']} particles, Wendland C2, skin {SKIN} dx, {a.steps} steps, "
          f"median of {a.rounds} alternating rounds of LAMMPS's Pair time. Blocks of {LANES}: "
          "ceil(mean half-list length / 8) on an ideal lattice, an estimate; candidates and pairs inside the support: "
          "LAMMPS's counts per particle.", "",
          "| h/dx | Pair ms/step | candidates | blocks | pairs inside | Pair time ratio | blocks ratio | pairs ratio |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['hdx']} | {1e3 * r['pair_per_step']:.3f} | {r['candidates_per_particle']:.1f} | "
                  f"{r['blocks_per_particle']} | {r['pairs_per_particle']:.1f} | "
                  f"{r['pair_per_step'] / b['pair_per_step']:.2f} | "
                  f"{r['blocks_per_particle'] / b['blocks_per_particle']:.2f} | "
                  f"{r['pairs_per_particle'] / b['pairs_per_particle']:.2f} |")
    md.append("")
    save("blocks", {"benchmark": "blocks", "n": a.n, "steps": a.steps, "rounds": a.rounds, "lanes": LANES,
                    "rows": rows}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
