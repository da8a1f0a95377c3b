"""Benchmark: load balance on a non-uniform case, the dam break
(examples/dambreak/in.dambreak: a water column collapsing in a mostly empty
tank), with LAMMPS's default brick decomposition and with `comm_style tiled`
+ `fix balance ... rcb` (recursive coordinate bisection every nbal steps).
Reports the particle imbalance (max over mean of the atoms per rank, at the
end of the run, from LAMMPS's Nlocal statistics) and the loop time, median of
alternating rounds. 2 ranks for time and imbalance; 4 ranks (oversubscribed
on 2 cores) for the imbalance only.

    .venv/bin/python bench/balance.py [--N 40] [--tend 3] [--rounds 2]

Writes bench/results/balance.json and .md.
"""

import argparse

import common

DECK = common.HERE.parent / "examples" / "dambreak" / "in.dambreak"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--N", type=int, default=40)
    ap.add_argument("--tend", type=float, default=3.0)
    ap.add_argument("--rounds", type=int, default=2)
    a = ap.parse_args()
    base = {"N": a.N, "tend": a.tend, "prefix": "bench_dambreak"}
    modes = {"brick": {"balance": "none"}, "rcb": {"balance": "rcb"}}
    rows = []
    for np_ in (2, 4):
        variants = {m: (lambda v=v: common.run_lmp(DECK, dict(base, **v), np_=np_)) for m, v in modes.items()}
        res = common.alternate(variants, a.rounds if np_ == 2 else 1,
                               log=lambda s: print(f"np {np_}: {s}", flush=True))
        for m in modes:
            rows.append({"ranks": np_, "mode": m, "atoms": res[m][0]["atoms"], "steps": res[m][0]["steps"],
                         "loop": common.median(res[m], "loop"), "imbalance": common.median(res[m], "imbalance"),
                         "comm": common.median(res[m], "comm")})
    md = ["# Load balance: dam break (2D), brick against comm_style tiled + fix balance rcb", "",
          f"bench/balance.py; examples/dambreak at N = {a.N} to t sqrt(g/H) = {a.tend}; rcb every 100 steps "
          "with threshold 1.05. Imbalance = max over mean of the atoms per rank at the end of the run. "
          "Loop times on 4 ranks are oversubscribed (2 cores) and not a speed measure.", "",
          "| ranks | decomposition | particles | steps | loop s | Comm s | imbalance |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['ranks']} | {r['mode']} | {r['atoms']} | {r['steps']} | {r['loop']:.2f} | "
                  f"{r['comm']:.2f} | {r['imbalance']:.3f} |")
    common.save("balance", {"benchmark": "balance", "N": a.N, "tend": a.tend, "rows": rows}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
