"""Benchmark: this package against LAMMPS's RHEO package on the Poiseuille
flow (examples/poiseuille/in.poiseuille and in.poiseuille.rheo: RHEO's
examples/rheo/poiseuille set-up scaled to the same channel and N), 1 rank,
alternating, to the same simulated time t nu / L^2 = --tend.

Each code runs with its own stable time step, so two ratios are reported:
time per particle-step (the cost of the loop) and time to reach the same
simulated time (what a user waits).

    .venv/bin/python bench/rheo.py [--N 20 40] [--tend 0.02] [--rounds 3]

Writes bench/results/speed_vs_rheo.json and .md.
"""

import argparse

import common

EXAMPLES = common.HERE.parent / "examples" / "poiseuille"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, nargs="+", default=[20, 40])
    ap.add_argument("--tend", type=float, default=0.02)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    rows = []
    for N in a.N:
        variants = {
            "sphgrid": lambda: common.run_lmp(EXAMPLES / "in.poiseuille", {"N": N, "tend": a.tend, "prefix": "b"}),
            # no initial disorder, as in the validation study (python/sphgrid/study.py)
            "rheo": lambda: common.run_lmp(EXAMPLES / "in.poiseuille.rheo",
                                           {"N": N, "tend": a.tend, "prefix": "b", "disorder": 0}),
        }
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"N={N}: {s}", flush=True))
        row = {"N": N}
        for k in variants:
            r0 = res[k][0]
            loop = common.median(res[k], "loop")
            row[k] = {"atoms": r0["atoms"], "steps": r0["steps"], "loop": loop,
                      "per_particle_step": loop / (r0["atoms"] * r0["steps"])}
        row["ratio_per_particle_step"] = row["rheo"]["per_particle_step"] / row["sphgrid"]["per_particle_step"]
        row["ratio_same_time"] = row["rheo"]["loop"] / row["sphgrid"]["loop"]
        rows.append(row)
    md = ["# This package against LAMMPS's RHEO package, Poiseuille flow (2D, 1 rank)", "",
          f"bench/rheo.py; both run to t nu / L^2 = {a.tend} with their own stable time steps; median of "
          f"{a.rounds} alternating rounds of LAMMPS's loop time.", "",
          "| N across | ours: particles | steps | loop s | RHEO: particles | steps | loop s | "
          "ratio per particle-step | ratio to the same time |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        o, h = r["sphgrid"], r["rheo"]
        md.append(f"| {r['N']} | {o['atoms']} | {o['steps']} | {o['loop']:.3f} | {h['atoms']} | {h['steps']} | "
                  f"{h['loop']:.3f} | {r['ratio_per_particle_step']:.1f} | {r['ratio_same_time']:.1f} |")
    common.save("speed_vs_rheo", {"benchmark": "speed_vs_rheo", "tend": a.tend, "rounds": a.rounds, "rows": rows},
                "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
