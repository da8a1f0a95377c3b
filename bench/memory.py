"""Benchmark: memory per particle, this package against LAMMPS's SPH package.

Peak resident memory (the kernel's maxrss of the lmp process) of the
periodic 2D speed decks (bench/in.speed.sphgrid, bench/in.speed.sph: the same
particles, support 3 dx, skin 0.3 dx) for N from 1e4 to 1e6, 1 rank, a few
steps, the two alternating. Bytes per particle is the slope of a straight-line
fit of peak memory against N, so the fixed cost of the executable and
libraries drops out. LAMMPS's own estimate ("Per MPI rank memory
allocation") is reported next to it.

    .venv/bin/python bench/memory.py [--n 100 200 400 700 1000]

Writes bench/results/memory.json, .md and .png.
"""

import argparse

import numpy as np

import common


def peak_rss(deck, variables):
    """Run lmp once; (peak resident bytes, LAMMPS's memory estimate in MB)."""
    r = common.run(deck, variables)
    return r.max_rss, common.parse(r.output).get("mem_mb_max")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[100, 200, 400, 700, 1000])
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    decks = {"sphgrid": common.HERE / "in.speed.sphgrid", "sph": common.HERE / "in.speed.sph"}
    rows = []
    for n in a.n:
        v = {"n": n, "dim": 2, "steps": 5}
        variants = {k: (lambda d=d: peak_rss(d, v)) for k, d in decks.items()}
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"n={n}: {s}", flush=True))
        row = {"n": n, "atoms": n * n}
        for k in decks:
            row[k] = {"rss_bytes": float(np.median([r[0] for r in res[k]])), "lammps_mb": res[k][0][1]}
        rows.append(row)
    N = np.array([r["atoms"] for r in rows], float)
    fit = {k: np.polyfit(N, [r[k]["rss_bytes"] for r in rows], 1) for k in decks}
    est = {k: np.polyfit(N, [1e6 * r[k]["lammps_mb"] for r in rows], 1) for k in decks}
    md = ["# Memory per particle: this package against LAMMPS's SPH package (2D, 1 rank)", "",
          f"bench/memory.py; peak resident memory of lmp, median of {a.rounds} alternating runs of 5 steps; "
          "bytes per particle = slope of a straight-line fit against N.", "",
          "| particles | ours: peak MB | SPH: peak MB | ours: LAMMPS estimate MB | SPH: LAMMPS estimate MB |",
          "|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['atoms']} | {r['sphgrid']['rss_bytes'] / 1e6:.1f} | {r['sph']['rss_bytes'] / 1e6:.1f} | "
                  f"{r['sphgrid']['lammps_mb']:.1f} | {r['sph']['lammps_mb']:.1f} |")
    md += ["", "| | ours | SPH package | ratio |", "|---|---|---|---|",
           f"| bytes per particle (peak RSS slope) | {fit['sphgrid'][0]:.0f} | {fit['sph'][0]:.0f} | "
           f"{fit['sphgrid'][0] / fit['sph'][0]:.2f} |",
           f"| bytes per particle (LAMMPS estimate slope) | {est['sphgrid'][0]:.0f} | {est['sph'][0]:.0f} | "
           f"{est['sphgrid'][0] / est['sph'][0]:.2f} |"]
    common.save("memory", {"benchmark": "memory", "rounds": a.rounds, "rows": rows,
                           "bytes_per_particle": {k: float(fit[k][0]) for k in decks},
                           "bytes_per_particle_lammps_estimate": {k: float(est[k][0]) for k in decks}},
                "\n".join(md) + "\n")
    print("\n".join(md))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for k, label in (("sphgrid", "USER-SPHGRID"), ("sph", "SPH package")):
        ax.loglog(N, [r[k]["rss_bytes"] / 1e6 for r in rows], "o-", label=f"{label} ({fit[k][0]:.0f} B/particle)")
    ax.set_xlabel("particles N")
    ax.set_ylabel("peak resident memory (MB)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(common.RESULTS / "memory.png", dpi=110)


if __name__ == "__main__":
    main()
