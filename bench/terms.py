"""Benchmark: what each optional term of pair sphgrid costs, and that a term
a deck does not switch on costs nothing (compile-time dispatch).

Runs bench/in.terms for each variant, alternating the variants in every
round (this machine is noisy), and reports the median LAMMPS "Pair" time per
step from LAMMPS's own timer breakdown, and its ratio to the minimal variant.

    .venv/bin/python bench/terms.py [--N 128] [--steps 200] [--rounds 5]

Writes bench/results/terms.json and bench/results/terms.md.
"""

import argparse
from pathlib import Path

import numpy as np

import common

HERE = Path(__file__).resolve().parent
VARIANTS = [
    # name, pair_style options, mu
    ("pressure only (viscosity none, mu 0)", "viscosity none", 0.0),
    ("viscosity morris with mu = 0 (term compiled out)", "", 0.0),
    ("artificial 0 0 (term compiled out)", "viscosity none artificial 0 0", 0.0),
    ("+ Morris viscosity", "", 1.0e-3),
    ("+ artificial viscosity", "artificial 0.1 0.0", 1.0e-3),
    ("+ Adami walls", "wall walls adami noslip", 1.0e-3),
    ("summation density instead of continuity", "density summation", 1.0e-3),
    ("everything on", "density summation artificial 0.1 0.1 wall walls adami noslip", 1.0e-3),
    # issue #17: the regularisation terms, each compiled out when off
    ("diffusion none shifting none (terms compiled out)", "diffusion none shifting none", 1.0e-3),
    ("+ diffusion molteni", "diffusion molteni 0.1", 1.0e-3),
    ("+ diffusion fourtakas", "diffusion fourtakas 0.1 accel 0 -9.81 0", 1.0e-3),
    ("+ diffusion antuono", "diffusion antuono 0.1", 1.0e-3),
    ("+ shifting sun", "shifting sun 4", 1.0e-3),
    ("+ diffusion fourtakas + shifting sun", "diffusion fourtakas 0.1 accel 0 -9.81 0 shifting sun 4", 1.0e-3),
    ("+ diffusion antuono + shifting sun", "diffusion antuono 0.1 shifting sun 4", 1.0e-3),
    ("walls + diffusion fourtakas + shifting sun", "wall walls adami noslip accel 0 -9.81 0 diffusion fourtakas 0.1 shifting sun 4", 1.0e-3),
    ("walls + diffusion antuono + shifting sun", "wall walls adami noslip diffusion antuono 0.1 shifting sun 4", 1.0e-3),
    # the transport velocity: its sums in the force pass; correct yes (the default) adds the shifting's sums pass
    ("+ transport, correct no", "transport 1 correct no", 1.0e-3),
    ("+ transport", "transport 1", 1.0e-3),
    ("+ diffusion molteni + transport, correct no", "diffusion molteni 0.1 transport 1 correct no", 1.0e-3),
    ("+ diffusion antuono + transport", "diffusion antuono 0.1 transport 1", 1.0e-3),
    ("walls + diffusion molteni + transport, correct no", "wall walls adami noslip diffusion molteni 0.1 transport 1 correct no", 1.0e-3),
    ("walls + diffusion antuono + transport", "wall walls adami noslip diffusion antuono 0.1 transport 1", 1.0e-3),
]
# the plain step the regularisation terms are measured against: (walls off, walls on)
PLAIN = ("+ Morris viscosity", "+ Adami walls")


def run(N, steps, options, mu):
    """Pair and loop time per step (LAMMPS's timer, the average over ranks) and the atoms of one run."""
    r = common.run_lmp(HERE / "in.terms", {"N": N, "steps": steps, "options": options, "mu": mu})
    return r["pair"] / steps, r["loop"] / steps, r["atoms"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, default=128)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    pair = {v[0]: [] for v in VARIANTS}
    loop = {v[0]: [] for v in VARIANTS}
    natoms = None
    for r in range(a.rounds):
        for name, opts, mu in VARIANTS:
            p, l, natoms = run(a.N, a.steps, opts, mu)
            pair[name].append(p)
            loop[name].append(l)
        print(f"round {r + 1}/{a.rounds} done", flush=True)
    base = float(np.median(pair[VARIANTS[0][0]]))
    rows = []
    for name, opts, mu in VARIANTS:
        med = float(np.median(pair[name]))
        plain = PLAIN[1] if "wall" in opts else PLAIN[0]
        step = float(np.median(loop[name]))
        rows.append({"variant": name, "options": opts, "mu": mu, "pair_per_step_s": med,
                     "loop_per_step_s": step, "ratio_to_minimal": med / base,
                     "step_ratio_to_plain": step / float(np.median(loop[plain])), "plain": plain,
                     "samples": pair[name], "loop_samples": loop[name]})
    res = {"benchmark": "terms", "N_across": a.N, "natoms": natoms, "steps": a.steps, "rounds": a.rounds,
           "rows": rows}
    md = [f"# Cost of the optional pair terms ({natoms} particles, 2D, Wendland C2, h/dx = 1.5, 1 rank)", "",
          f"Median over {a.rounds} alternating rounds of LAMMPS's Pair time per step; script bench/terms.py.", "",
          "The last column is the whole step (LAMMPS's loop time) over the plain step of the same scene: "
          f"'{PLAIN[0]}' without walls, '{PLAIN[1]}' with them.", "",
          "| variant | pair_style options | Pair time per step (ms) | Pair ratio to minimal | step ratio to plain |",
          "|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['variant']} | `{r['options']}` | {1e3 * r['pair_per_step_s']:.3f} | "
                  f"{r['ratio_to_minimal']:.3f} | {r['step_ratio_to_plain']:.3f} |")
    common.save("terms", res, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
