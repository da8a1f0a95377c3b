"""Benchmark: what bounds the pair loop. Builds and runs
bench/floor/pairloop_floor.cpp (the memory floor: moving the 10 doubles the
force loop reads of each j and updating f[j] and drho[j], with gathers or
scalar loads; the compute floor: the pair's arithmetic on contiguous data)
on the 3D speed deck's neighbour pattern, and sets them next to the
measured throughput of pair sphgrid (bench/results/throughput.json, from
bench/throughput.py).

    .venv/bin/python bench/floor.py [--n 32]

Writes bench/results/floor.json and .md.
"""

import argparse
import json
import subprocess

import common


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--reps", type=int, default=20)
    a = ap.parse_args()
    build = common.HERE.parent / "build"
    subprocess.run(["cmake", "--build", str(build), "--target", "sphgrid_pairloop_floor"], check=True,
                   stdout=subprocess.DEVNULL)
    out = subprocess.run([str(build / "sphgrid_pairloop_floor"), str(a.n), str(a.reps)], check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    fl = json.loads(out)
    thr = json.loads((common.RESULTS / "throughput.json").read_text())["row"]
    best_memory = max(fl["memory_floor_aos_pairs_per_s"], fl["memory_floor_soa_pairs_per_s"],
                      fl["memory_floor_aos_scalar_pairs_per_s"])
    bound = min(best_memory, fl["compute_floor_pairs_per_s"])
    md = ["# What bounds the pair loop (3D, 1 core)", "",
          f"bench/floor.py: bench/floor/pairloop_floor.cpp on {fl['particles']} particles of the 3D speed deck's "
          f"lattice, {fl['candidates']} list candidates, {fl['pairs_inside']} pairs inside the support; best of "
          f"{a.reps} repetitions. Pairs per second count the pairs inside the support.", "",
          "| loop | pairs per second |", "|---|---|",
          f"| memory floor: gathers of the 128-byte records (omp simd) | {fl['memory_floor_aos_pairs_per_s']:.3g} |",
          f"| memory floor: gathers from separate arrays (omp simd) | {fl['memory_floor_soa_pairs_per_s']:.3g} |",
          f"| memory floor: scalar loads of the records | {fl['memory_floor_aos_scalar_pairs_per_s']:.3g} |",
          f"| compute floor: the pair's arithmetic, contiguous data (omp simd) | "
          f"{fl['compute_floor_pairs_per_s']:.3g} |",
          f"| machine limit for this loop: the lower of the best memory and the compute floor | {bound:.3g} |",
          f"| pair sphgrid, measured (bench/throughput.py, Pair time) | {thr['pairs_per_s']:.3g} |", "",
          f"Pair sphgrid runs at {100 * thr['pairs_per_s'] / bound:.0f} % of the lower floor. It passes over "
          "each pair twice (the continuity rate, then the forces), and the floors are for one pass: "
          f"per pass that is {200 * thr['pairs_per_s'] / bound:.0f} %."]
    if thr.get("pairs_per_s_force_loop") and thr.get("useful_lanes"):
        # the windows load j's data as vectors from columns, as the compute floor does, and
        # compute every lane: compare lanes per second with the floor's candidates per second
        lanes_per_s = thr["pairs_per_s_force_loop"] / thr["useful_lanes"]
        floor_cand = fl["compute_floor_pairs_per_s"] * fl["candidates"] / fl["pairs_inside"]
        md += ["", f"Per lane: the force loop (throughput.md, perf record) processed "
                   f"{thr['pairs_per_s_force_loop']:.3g} pairs inside the support per second with "
                   f"{100 * thr['useful_lanes']:.0f} % of its lanes holding one, so {lanes_per_s:.3g} lanes per "
                   f"second, against the compute floor's {floor_cand:.3g} candidates per second (contiguous "
                   f"data as in a window, without the j sums the force loop also updates): "
                   f"{100 * lanes_per_s / floor_cand:.0f} %. What is left is mostly in the lanes without a pair "
                   "inside the support."]
    md += ["", "The floors model the loop for particles of different masses, which reads 10 doubles of each "
               "j. The speed deck's particles share one mass and one viscosity, so pair sphgrid runs its "
               "one-mass loop: it reads 8 doubles of j (position, velocity, p/rho^2, 1/rho) besides the j force "
               "sums, and the mass multiplies each sum once (pair_style sphgrid, Implementation notes)."]
    common.save("floor", {"benchmark": "floor", "floor": fl, "measured_pairs_per_s": thr["pairs_per_s"],
                          "bound_pairs_per_s": bound}, "\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
