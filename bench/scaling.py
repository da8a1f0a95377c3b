"""Benchmark: O(N). Time per particle-step of the periodic speed deck
(bench/in.speed.sphgrid: Wendland C2, h = 1.5 dx, skin 0.3 dx, rebuild when
needed) from about 1e3 to 1e6 particles in 2D (and to ~3e5 in 3D with --dim 3),
1 rank, medians over rounds; the fitted log-log slope of time per step
against N (1 is linear).

    .venv/bin/python bench/scaling.py [--dim 2] [--rounds 3]

Writes bench/results/scaling_<dim>d.json, .md and .png.
"""

import argparse

import numpy as np

import common


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dim", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    ns = [32, 64, 128, 256, 512, 1024] if a.dim == 2 else [10, 20, 32, 50, 68]
    work = 1.0e7   # particle-steps per run, so every size takes about as long
    # at most 200 steps: the deck's fixed time step is stable for a few hundred steps of its random start
    rows = []
    variants = {}
    for n in ns:
        N = n ** a.dim
        steps = int(max(10, min(200, work / N)))
        variants[n] = (lambda n=n, steps=steps: common.run_lmp(common.HERE / "in.speed.sphgrid",
                                                               {"n": n, "dim": a.dim, "steps": steps}))
    res = common.alternate(variants, a.rounds, log=lambda s: print(s, flush=True))
    for n in ns:
        r0 = res[n][0]
        loop = common.median(res[n], "loop")
        rows.append({"n": n, "atoms": r0["atoms"], "steps": r0["steps"], "loop": loop,
                     "per_step": loop / r0["steps"], "per_particle_step": loop / r0["steps"] / r0["atoms"],
                     "pair_per_particle_step": common.median(res[n], "pair") / r0["steps"] / r0["atoms"],
                     "mem_mb": common.median(res[n], "mem_mb_max")})
    N = np.array([r["atoms"] for r in rows], float)
    t = np.array([r["per_step"] for r in rows])
    slope = float(np.polyfit(np.log(N), np.log(t), 1)[0])
    md = [f"# O(N): time per step against N ({a.dim}D, 1 rank)", "",
          f"bench/scaling.py; median of {a.rounds} alternating rounds; fitted log-log slope {slope:.3f}.", "",
          "| particles | steps | time per step (ms) | per particle-step (us) | Pair per particle-step (us) | memory (MB) |",
          "|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['atoms']} | {r['steps']} | {1e3 * r['per_step']:.3f} | {1e6 * r['per_particle_step']:.3f} | "
                  f"{1e6 * r['pair_per_particle_step']:.3f} | {r['mem_mb']:.1f} |")
    common.save(f"scaling_{a.dim}d", {"benchmark": "scaling", "dim": a.dim, "slope": slope, "rows": rows},
                "\n".join(md) + "\n")
    print("\n".join(md))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.loglog(N, 1e6 * t / N, "o-")
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per particle-step (us)")
    ax.set_title(f"{a.dim}D: fitted slope of time per step against N = {slope:.3f}")
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(common.RESULTS / f"scaling_{a.dim}d.png", dpi=110)


if __name__ == "__main__":
    main()
