"""Shared pieces of the benchmarks: paths, running lmp, LAMMPS's timer breakdown.

Every benchmark alternates its variants within each round (these machines
are noisy) and reports medians; results go to bench/results/ as JSON,
Markdown and PNG.
"""

import json
import os
import platform
import re
import subprocess
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"


def env():
    e = {}
    for line in (HERE.parent / "build" / "sphgrid.env").read_text().splitlines():
        k, v = line.split("=", 1)
        e[k] = v
    return e


def run_lmp(deck, variables, np_=1, cwd=None, timeout=3600):
    """Run lmp on a deck; returns the parsed timings of its last run."""
    e = env()
    cwd = Path(cwd or RESULTS / "tmp")
    cwd.mkdir(parents=True, exist_ok=True)
    variables = {"plugin": e["SPHGRID_PLUGIN"], **variables}
    cmd = [e["SPHGRID_LMP"], "-in", str(deck), "-log", "none", "-nocite"]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    if np_ > 1:
        bind = "core" if np_ <= (os.cpu_count() or 1) else "none"    # oversubscribed ranks cannot have a core each
        cmd = ["mpirun", "-np", str(np_), "--allow-run-as-root", "--oversubscribe", "--bind-to", bind] + cmd
    t0 = time.time()
    p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout,
                       env=dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1",
                                OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1"))
    if p.returncode != 0:
        raise RuntimeError(f"lmp failed on {deck} {variables}:\n{p.stdout[-3000:]}")
    out = p.stdout
    r = parse(out)
    r["wall"] = time.time() - t0
    r["thermo"] = thermo(out)
    return r


def thermo(out):
    """The thermo rows of every run of a log: a list of dicts, column -> value."""
    rows, header = [], None
    for line in out.splitlines():
        w = line.split()
        if w and w[0] == "Step":
            header = w
        elif header and line.startswith("Loop time"):
            header = None
        elif header and len(w) == len(header):
            try:
                rows.append(dict(zip(header, (float(x) for x in w))))
            except ValueError:
                pass
    return rows


def parse(out):
    tail = out[out.rfind("Loop time of"):]
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", tail)
    r = {"loop": float(m.group(1)), "procs": int(m.group(2)), "steps": int(m.group(3)), "atoms": int(m.group(4))}
    for sec in ("Pair", "Neigh", "Comm", "Modify", "Output", "Other"):
        mm = re.search(rf"^{sec}\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)", tail, re.M)
        if mm:
            r[sec.lower()] = float(mm.group(2))    # average over ranks
        elif sec == "Other":
            mm = re.search(r"^Other\s*\|\s*\|\s*([0-9.eE+-]+)", tail, re.M)
            r["other"] = float(mm.group(1)) if mm else 0.0
    mm = re.search(r"Per MPI rank memory allocation \(min/avg/max\) = ([0-9.]+) \| ([0-9.]+) \| ([0-9.]+) Mbytes",
                   out)
    if mm:
        r["mem_mb_max"] = float(mm.group(3))
    mm = re.search(r"Total # of neighbors = (\d+)", tail)
    if mm:
        r["neighbors"] = int(mm.group(1))
    # pair sphgrid's set-up line: how its lists fell into windows (the first run's)
    mm = re.search(r"pair sphgrid: ([0-9.]+) list candidates per particle, (\d+) % of them in ([0-9.]+) windows "
                   r"of (\d+) consecutive particles, the rest in ([0-9.]+) gathered blocks", out)
    if mm:
        r.update(windows=float(mm.group(3)), in_windows=float(mm.group(2)) / 100.0, lanes=int(mm.group(4)),
                 blocks=float(mm.group(5)))
    # its pruned windows (pair_style sphgrid prune) at set-up, and the prunes of the run
    mm = re.search(r"pair sphgrid: pruned to the support \+ ([0-9.eE+-]+): ([0-9.]+) candidates per particle in "
                   r"([0-9.]+) windows and ([0-9.]+) gathered blocks, (\d+) lanes per particle \((\d+) without", out)
    if mm:
        r.update(prune_margin=float(mm.group(1)), pruned_candidates=float(mm.group(2)),
                 pruned_windows=float(mm.group(3)), pruned_blocks=float(mm.group(4)),
                 pruned_lanes=int(mm.group(5)), unpruned_lanes=int(mm.group(6)))
    mm = re.search(r"pair sphgrid: ([0-9.]+) prunes and ([0-9.]+) list builds per rank in (\d+) steps", tail)
    if mm:
        r.update(prunes=float(mm.group(1)), list_builds=float(mm.group(2)))
    mm = re.search(r"Neighbor list builds = (\d+)", tail)
    if mm:
        r["builds"] = int(mm.group(1))
    mm = re.findall(r"Nlocal:\s+([0-9.]+) ave\s+([0-9.]+) max\s+([0-9.]+) min", tail)
    if mm:
        ave, mx, mn = (float(v) for v in mm[-1])
        r["imbalance"] = mx / ave if ave > 0 else None
    return r


def alternate(variants, rounds, log=print):
    """variants: dict name -> callable returning a result dict; runs every
    variant once per round, in order, and returns name -> list of results."""
    res = {k: [] for k in variants}
    for i in range(rounds):
        for name, fn in variants.items():
            res[name].append(fn())
        log(f"round {i + 1}/{rounds} done")
    return res


def median(results, key):
    return float(np.median([r[key] for r in results]))


def save(name, data, markdown):
    RESULTS.mkdir(parents=True, exist_ok=True)
    data = dict(data, machine=platform.processor() or platform.machine(), cores=os.cpu_count(),
                date=time.strftime("%Y-%m-%d"))
    (RESULTS / f"{name}.json").write_text(json.dumps(data, indent=1))
    (RESULTS / f"{name}.md").write_text(markdown)
