"""Shared pieces of the benchmarks: paths, running lmp, what its output says,
which build on which machine a result came from, saving results.

lmp runs through sphgrid.runner and its output is read by sphgrid.logs (the
package in python/, installed in .venv). Every benchmark alternates its
variants within each round (these machines are noisy) and reports medians;
results go to bench/results/ as JSON, Markdown and PNG, and every JSON
records where it came from (provenance()).
"""

import json
import os
import platform
import re
import subprocess
import time
from pathlib import Path

import numpy as np

from sphgrid import logs, runner

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"
# MPI may run as root here (also said on mpirun's command line)
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def env():
    """The paths of build/sphgrid.env (SPHGRID_LMP, SPHGRID_PLUGIN, ...)."""
    return runner.read_env()


def lmp_command(deck, variables, np_=1, **options):
    """The lmp command line of a benchmark run: the plugin's path as variable `plugin`, then
    `variables`; several ranks bound to a core each unless they outnumber the cores."""
    e = env()
    bind = None
    if np_ > 1:
        bind = "core" if np_ <= (os.cpu_count() or 1) else "none"    # oversubscribed ranks cannot have a core each
    return runner.command(deck, {"plugin": e["SPHGRID_PLUGIN"], **variables}, lmp=e["SPHGRID_LMP"], np_=np_,
                          bind=bind, mpiexec="mpirun", **options)


def start_lmp(deck, variables, np_=1, cwd=None, timeout=3600):
    """Start lmp on a deck (sphgrid.runner.Launch: finish() waits for it)."""
    cwd = Path(cwd or RESULTS / "tmp")
    return runner.start(lmp_command(deck, variables, np_), cwd, MPI_ENV, timeout)


def finish(launch, what):
    """The Result of a started run (sphgrid.runner.Result), checked: RuntimeError with the end
    of its output if it failed."""
    return launch.finish().check(f"lmp on {what}")


def run(deck, variables, np_=1, cwd=None, timeout=3600):
    """Run lmp on a deck: its sphgrid.runner.Result (output, wall_time, max_rss), checked."""
    return finish(start_lmp(deck, variables, np_, cwd, timeout), f"{deck} {variables}")


def run_lmp(deck, variables, np_=1, cwd=None, timeout=3600):
    """Run lmp on a deck; returns the parsed timings of its last run (parse()), its wall
    clock ("wall") and every thermo row ("thermo")."""
    r = run(deck, variables, np_, cwd, timeout)
    out = parse(r.output)
    out.update(wall=r.wall_time, thermo=thermo(r.output))
    return out


def thermo(out):
    """The thermo rows of every run of a log: a list of dicts, column -> value."""
    return logs.thermo_rows(out)


def parse(out):
    """The timings of the last run of an lmp output: "loop", "procs", "steps", "atoms", the
    average over ranks of each section of LAMMPS's timer ("pair", "neigh", "comm", "modify",
    "output", "other"), "mem_mb_max" (the first run's memory estimate, max over ranks),
    "neighbors" and "builds" (list builds), "imbalance" (max / ave of the atoms per rank), and
    pair sphgrid's statistics (sphgrid.logs.pair_statistics: windows, prunes, ...)."""
    loops = logs.loop_times(out)
    if not loops:
        raise RuntimeError(f"no 'Loop time' in the lmp output: the run did not finish\n{out[-3000:]}")
    tail = logs.last_summary(out)
    r = {"loop": loops[-1]["loop_time"], "procs": loops[-1]["ranks"], "steps": loops[-1]["steps"],
         "atoms": loops[-1]["atoms"]}
    timer = logs.timer_breakdown(tail)
    for sec in ("pair", "neigh", "comm", "modify", "output"):
        if sec in timer:
            r[sec] = timer[sec]["avg"]
    r["other"] = timer["other"]["avg"] if "other" in timer else 0.0
    mem = logs.memory_mb(out)
    if mem:
        r["mem_mb_max"] = mem[0][2]
    nb = logs.neighbor_totals(tail)
    if "neighbors" in nb:
        r["neighbors"] = nb["neighbors"]
    setup, last = logs.pair_statistics(out), logs.pair_statistics(tail)
    r.update({k: v for k, v in setup.items() if k not in ("candidates", "prunes", "list_builds", "prune_steps")})
    r.update({k: last[k] for k in ("prunes", "list_builds") if k in last})     # the prunes of the last run
    if "builds" in nb:
        r["builds"] = nb["builds"]
    n = logs.nlocal(tail)
    if n:
        r["imbalance"] = n["max"] / n["ave"] if n["ave"] > 0 else None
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


# -march values with AVX-512 (F) or at most AVX2; the rest are looked up in the compiler's macros
_MARCH_ISA = {"x86-64-v4": "avx512", "x86-64-v3": "avx2", "x86-64-v2": "sse4.2", "x86-64": "sse2"}


def isa_of(flags, cpu_flags=()):
    """The widest x86 vector ISA a compile for these flags may use: "avx512" (AVX-512 F),
    "avx2", "avx", "sse4.2" or "sse2"; -march=native is the CPU's own (cpu_flags, the
    flags line of /proc/cpuinfo). Other -march names: the ISA from their name when it says
    (…avx512…), else "unknown (-march=NAME)"."""
    march = [f.split("=", 1)[1] for f in flags if f.startswith("-march=")]
    m = {f[2:] for f in flags if f.startswith("-m") and not f.startswith(("-march", "-mtune"))}
    if march and march[-1] == "native":
        have = set(cpu_flags)
    elif march and march[-1] in _MARCH_ISA:
        have = {"avx512": {"avx512f", "avx2", "avx"}, "avx2": {"avx2", "avx"}, "sse4.2": {"sse4_2"},
                "sse2": set()}[_MARCH_ISA[march[-1]]]
    elif march:
        if "avx512" in march[-1]:
            return "avx512"
        return f"unknown (-march={march[-1]})"
    else:
        have = set()
    have |= {f.replace(".", "_") for f in m}
    for isa, flag in (("avx512", "avx512f"), ("avx2", "avx2"), ("avx", "avx"), ("sse4.2", "sse4_2")):
        if flag in have:
            return isa
    return "sse2" if platform.machine() in ("x86_64", "AMD64") else platform.machine()


def _cpu():
    """(model name, flags) of the first CPU in /proc/cpuinfo."""
    model, flags = None, []
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and model is None:
                model = value.strip()
            elif key.strip() == "flags" and not flags:
                flags = value.split()
    except OSError:
        pass
    return model or platform.processor() or platform.machine(), flags


def _plugin_compile(build):
    """(compiler, flags) of the plugin's sources in build/compile_commands.json (the
    options of the command that compiles src/USER-SPHGRID/sphgrid_loops.cpp (the pair loops), or of the
    first source of the package), or (None, [])."""
    try:
        entries = json.loads((build / "compile_commands.json").read_text())
    except (OSError, ValueError):
        return None, []
    mine = [e for e in entries if "/src/USER-SPHGRID/" in e.get("file", "")]
    mine.sort(key=lambda e: not e["file"].endswith("/sphgrid_loops.cpp"))
    if not mine:
        return None, []
    words = mine[0].get("arguments") or mine[0]["command"].split()
    flags = [w for w in words[1:] if re.match(r"-(O|g|m|f|std=|D ?NDEBUG)", w)]
    return words[0], flags


def _git(*args):
    try:
        return subprocess.run(["git", *args], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def provenance(build=None):
    """Where a result comes from: the git commit of the work tree (and whether it had
    uncommitted changes), the CPU model (/proc/cpuinfo) and core count, the vector ISA the
    plugin was built for (isa_of() on its compile flags and the CPU's flags), the
    compiler and the compile flags (build/compile_commands.json)."""
    build = Path(build or ROOT / "build")
    model, cpu_flags = _cpu()
    compiler, flags = _plugin_compile(build)
    version = None
    if compiler:
        try:
            version = subprocess.run([compiler, "--version"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                     text=True).stdout.splitlines()[0]
        except (OSError, IndexError):
            pass
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {"commit": _git("rev-parse", "HEAD"), "uncommitted_changes": bool(status) if status is not None else None,
            "cpu_model": model, "cores": os.cpu_count(),
            "isa": isa_of(flags, cpu_flags) if compiler else None,
            "compiler": version or compiler, "compiler_flags": " ".join(flags) if compiler else None}


def save(name, data, markdown):
    """bench/results/NAME.json (data with the machine, the date and provenance()) and NAME.md."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    data = dict(data, machine=platform.processor() or platform.machine(), cores=os.cpu_count(),
                date=time.strftime("%Y-%m-%d"), provenance=provenance())
    (RESULTS / f"{name}.json").write_text(json.dumps(data, indent=1))
    (RESULTS / f"{name}.md").write_text(markdown)
