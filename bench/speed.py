"""Benchmark: time per step of this package against LAMMPS's SPH package on
the same physics (Tait equation of state, Morris viscosity, continuity
density; the same particles, support 3 dx, neighbour skin, steps), side by
side: the two alternate in every round, medians and their ratio reported.

    .venv/bin/python bench/speed.py [--n 128 256] [--dim 2] [--steps 100] [--rounds 5]

Writes bench/results/speed_vs_sph.json and .md (speed_vs_sph_3d.* with --dim 3).
"""

import argparse

import common


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[64, 128, 256])
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    rows = []
    for n in a.n:
        v = {"n": n, "dim": a.dim, "steps": a.steps}
        variants = {
            "sphgrid": lambda: common.run_lmp(common.HERE / "in.speed.sphgrid", v),
            "sph": lambda: common.run_lmp(common.HERE / "in.speed.sph", v),
        }
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"n={n}: {s}", flush=True))
        row = {"n": n, "atoms": res["sphgrid"][0]["atoms"], "steps": a.steps}
        for k in variants:
            row[k] = {"loop_per_step": common.median(res[k], "loop") / a.steps,
                      "pair_per_step": common.median(res[k], "pair") / a.steps,
                      "mem_mb": common.median(res[k], "mem_mb_max"), "samples": [r["loop"] for r in res[k]]}
        row["ratio_loop"] = row["sph"]["loop_per_step"] / row["sphgrid"]["loop_per_step"]
        row["ratio_pair"] = row["sph"]["pair_per_step"] / row["sphgrid"]["pair_per_step"]
        rows.append(row)
    md = [f"# This package against LAMMPS's SPH package, {a.dim}D, same physics, 1 rank", "",
          "Tait EOS, Morris viscosity, continuity density, support 3 dx (Wendland C2 h = 1.5 dx; Lucy h = 3 dx), "
          f"skin 0.3 dx, {a.steps} steps; median of {a.rounds} alternating rounds (bench/speed.py).", "",
          "| particles | ours: loop ms/step | SPH: loop ms/step | speed-up (loop) | ours: Pair ms/step | SPH: Pair ms/step | speed-up (Pair) |",
          "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['atoms']} | {1e3 * r['sphgrid']['loop_per_step']:.3f} | {1e3 * r['sph']['loop_per_step']:.3f} | "
                  f"{r['ratio_loop']:.2f} | {1e3 * r['sphgrid']['pair_per_step']:.3f} | "
                  f"{1e3 * r['sph']['pair_per_step']:.3f} | {r['ratio_pair']:.2f} |")
    common.save("speed_vs_sph" if a.dim == 2 else f"speed_vs_sph_{a.dim}d", {"benchmark": "speed_vs_sph", "dim": a.dim, "rounds": a.rounds, "rows": rows},
                "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
