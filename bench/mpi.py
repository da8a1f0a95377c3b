"""Benchmark: MPI parallel efficiency, 1 against 2 ranks (2D).

The periodic 2D speed deck (bench/in.speed.sphgrid) at about 2e5 and 1e6
particles, on 1 and 2 ranks alternately; efficiency = T1 / (2 T2) from the
medians of LAMMPS's loop time. As a control of the machine, two independent
1-rank runs at once: when they slow each other down (shared caches, memory
bandwidth, two hardware threads of one core), that bounds what any 2-rank
run can reach. A 4-rank run (oversubscribed on this 2-core
machine) is a correctness check only: its last thermo row must equal the
1-rank one to round-off (the same pairs summed in another order).

    .venv/bin/python bench/mpi.py [--n 448 1000] [--rounds 3]

Writes bench/results/mpi.json and .md.
"""

import argparse

import common


def two_serial_at_once(deck, v):
    """Loop time of each of two independent 1-rank runs started together: how
    much this machine slows one core's work when the other core works too
    (shared caches, memory bandwidth, or two hardware threads of one core)."""
    runs = [common.start_lmp(deck, v) for _ in range(2)]
    return max(common.parse(common.finish(r, f"{deck} {v}").output)["loop"] for r in runs)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="+", default=[448, 1000])
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    rows = []
    for n in a.n:
        steps = 50 if n * n <= 3e5 else 20
        v = {"n": n, "dim": 2, "steps": steps}
        deck = common.HERE / "in.speed.sphgrid"
        variants = {1: lambda: common.run_lmp(deck, v, np_=1), 2: lambda: common.run_lmp(deck, v, np_=2),
                    "pair": lambda: {"loop": two_serial_at_once(deck, v)}}
        res = common.alternate(variants, a.rounds, log=lambda s: print(f"n={n}: {s}", flush=True))
        check = common.run_lmp(deck, v, np_=4)
        t1, t2 = common.median(res[1], "loop"), common.median(res[2], "loop")
        tpair = common.median(res["pair"], "loop")
        last1, last4 = res[1][0]["thermo"][-1], check["thermo"][-1]
        dev = max(abs(last4[k] - last1[k]) / max(abs(last1[k]), 1e-300) for k in ("Temp", "Press"))
        rows.append({"n": n, "atoms": res[1][0]["atoms"], "steps": steps, "loop_1": t1, "loop_2": t2,
                     "speedup": t1 / t2, "efficiency": t1 / (2 * t2),
                     "loop_two_serial_at_once": tpair, "machine_efficiency": t1 / tpair,
                     "efficiency_of_machine": (t1 / (2 * t2)) / (t1 / tpair),
                     "comm_share_2": common.median(res[2], "comm") / t2,
                     "imbalance_2": res[2][0].get("imbalance"), "np4_thermo_rel_dev": dev})
    md = ["# MPI: 1 against 2 ranks (2D, speed deck)", "",
          f"bench/mpi.py; median of {a.rounds} alternating rounds of LAMMPS's loop time; efficiency = T1 / (2 T2). "
          "np 4 (oversubscribed): largest relative deviation of the last thermo row (Temp, Press) from 1 rank. "
          "Machine: two independent 1-rank runs started together; machine efficiency = T1 / T(each of the two), "
          "the most any 2-rank run can reach here; the last column is our efficiency over it.", "",
          "| particles | steps | 1 rank s | 2 ranks s | speed-up | efficiency | Comm share (2 ranks) | "
          "imbalance (2 ranks) | np 4 check | two serial at once s | machine efficiency | efficiency / machine |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['atoms']} | {r['steps']} | {r['loop_1']:.3f} | {r['loop_2']:.3f} | {r['speedup']:.2f} | "
                  f"{100 * r['efficiency']:.1f} % | {100 * r['comm_share_2']:.1f} % | {r['imbalance_2']:.3f} | "
                  f"{r['np4_thermo_rel_dev']:.1e} | {r['loop_two_serial_at_once']:.3f} | "
                  f"{100 * r['machine_efficiency']:.1f} % | {100 * r['efficiency_of_machine']:.1f} % |")
    common.save("mpi", {"benchmark": "mpi", "rounds": a.rounds, "rows": rows}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
