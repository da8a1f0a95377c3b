"""Benchmark: the paper's claim, the grid search against brute force.

On the periodic 2D speed deck (bench/in.speed.sphgrid, Wendland C2, h = 1.5 dx)
for N = n^2 particles it times, alternating in every round:
- the paper's setting, neighbour search every step (neigh_modify every 1
  check no, skin eps kappa h_max with eps = 0.01): the paper's grid
  (bins of kappa h_max (1 + eps), own and adjacent bins) against brute force
  (neighbor nsq);
- LAMMPS's usual setting (skin 0.3 dx, rebuild when a particle moved half
  the skin): the grid against nsq, and the paper's cell against LAMMPS's
  default bins (half the list cut-off, 5^d stencil). These runs are longer
  (--usual-steps) with 10x faster random velocities, so that the lists are
  rebuilt every ten or so steps, as in a flow.
Speed-ups are ratios of medians of LAMMPS's loop time (and of its Neigh time).

    .venv/bin/python bench/grid.py [--n 32 64 128 224] [--rounds 3]

Writes bench/results/grid.json, grid.md and grid.png.
"""

import argparse

import common

CUT = 3.0    # kappa h_max in dx


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[32, 64, 128, 224])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--usual-steps", type=int, default=100)
    a = ap.parse_args()
    paper = {"skin": 0.01 * CUT, "every": 1, "check": "no", "steps": a.steps}
    usual = {"skin": 0.3, "every": 1, "check": "yes", "steps": a.usual_steps, "vel": 10.0}
    rows = []
    for n in a.n:
        base = {"n": n, "dim": 2}
        V = {
            "paper_grid": dict(base, **paper, search="bin", bins="paper"),
            "paper_nsq": dict(base, **paper, search="nsq"),
            "usual_grid": dict(base, **usual, search="bin", bins="paper"),
            "usual_lammps_bins": dict(base, **usual, search="bin", bins="lammps"),
            "paper_lammps_bins": dict(base, **paper, search="bin", bins="lammps"),
            "usual_nsq": dict(base, **usual, search="nsq"),
        }
        variants = {k: (lambda v=v: common.run_lmp(common.HERE / "in.speed.sphgrid", v)) for k, v in V.items()}
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"n={n}: {s}", flush=True))
        row = {"n": n, "atoms": res["paper_grid"][0]["atoms"], "steps": a.steps, "usual_steps": a.usual_steps}
        for k in V:
            row[k] = {"loop": common.median(res[k], "loop"), "neigh": common.median(res[k], "neigh"),
                      "builds": res[k][0].get("builds"), "steps": V[k]["steps"]}
        row["speedup_paper"] = row["paper_nsq"]["loop"] / row["paper_grid"]["loop"]
        row["speedup_paper_neigh"] = row["paper_nsq"]["neigh"] / row["paper_grid"]["neigh"]
        row["speedup_usual"] = row["usual_nsq"]["loop"] / row["usual_grid"]["loop"]
        row["paper_cell_vs_lammps_bins"] = row["usual_lammps_bins"]["loop"] / row["usual_grid"]["loop"]
        # with a skin the lists may not be rebuilt within the run: compare the searches in the paper's setting
        row["paper_cell_vs_lammps_bins_neigh"] = row["paper_lammps_bins"]["neigh"] / row["paper_grid"]["neigh"]
        rows.append(row)
    md = ["# The paper's grid against brute force (2D, Wendland C2, h = 1.5 dx, 1 rank)", "",
          f"Medians of {a.rounds} alternating rounds of LAMMPS's loop time (bench/grid.py). Paper's setting: "
          f"search every step, skin 0.01 kappa h, {a.steps} steps. Usual: skin 0.3 dx, rebuild when needed, "
          f"{a.usual_steps} steps with random speeds of ~0.4 m/s (builds: list builds in the run). "
          "Times are per step.", "",
          "| particles | paper setting: grid ms | nsq ms | speed-up | (Neigh only) | usual: grid ms | nsq ms "
          "| builds | speed-up | paper cell vs LAMMPS bins (loop, usual) | (Neigh only, every step) |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        per = lambda k: 1e3 * r[k]["loop"] / r[k]["steps"]
        md.append(f"| {r['atoms']} | {per('paper_grid'):.3f} | {per('paper_nsq'):.3f} | "
                  f"{r['speedup_paper']:.1f} | {r['speedup_paper_neigh']:.1f} | {per('usual_grid'):.3f} | "
                  f"{per('usual_nsq'):.3f} | {r['usual_grid']['builds']} | {r['speedup_usual']:.1f} | "
                  f"{r['paper_cell_vs_lammps_bins']:.2f} | {r['paper_cell_vs_lammps_bins_neigh']:.2f} |")
    common.save("grid", {"benchmark": "grid", "rounds": a.rounds, "rows": rows}, "\n".join(md) + "\n")
    print("\n".join(md))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    N = [r["atoms"] for r in rows]
    for key, label in [("paper_grid", "grid, search every step"), ("paper_nsq", "nsq, search every step"),
                       ("usual_grid", "grid, skin"), ("usual_lammps_bins", "LAMMPS bins, skin"),
                       ("usual_nsq", "nsq, skin")]:
        ax.loglog(N, [r[key]["loop"] / r[key]["steps"] for r in rows], "o-", label=label)
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per step (s)")
    ax.set_title("neighbour search: the paper's grid against brute force")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(common.RESULTS / "grid.png", dpi=110)


if __name__ == "__main__":
    main()
