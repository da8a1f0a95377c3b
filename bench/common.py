"""Shared pieces of the benchmarks: paths, running lmp, what its output says,
which build on which machine a result came from, saving results.

lmp runs through sphgrid.runner and its output is read by sphgrid.logs (the
package in python/, installed in .venv). Every benchmark alternates its
variants within each round (these machines are noisy) and reports medians;
results go to bench/results/ as JSON, Markdown and PNG, and every JSON
records where it came from (provenance()).
"""

import hashlib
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
# MPI may run as root here (also said on mpirun's command line); no plugins loaded at
# start-up from LAMMPS_PLUGIN_PATH (`source .venv/bin/activate` sets it to build/'s): every
# deck loads the plugin it is given, and LAMMPS ignores a second load of the same styles, so a
# start-up load would run build/'s plugin in place of another build's
MPI_ENV = {"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1", "LAMMPS_PLUGIN_PATH": ""}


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
    of its output if it failed, or if LAMMPS ignored the load of the plugin (another build's
    styles were loaded already)."""
    r = launch.finish().check(f"lmp on {what}")
    if "Ignoring load of" in (r.output or ""):
        raise RuntimeError(f"lmp on {what}: LAMMPS ignored the load of the plugin (the styles of "
                           f"another build were loaded first, e.g. from LAMMPS_PLUGIN_PATH)")
    return r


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
    "output", "other"), "cpu_use" (LAMMPS's "% CPU use" of the loop: below 100 on a shared
    machine), "mem_mb_max" (the first run's memory estimate, max over ranks),
    "neighbors" and "builds" (list builds), "imbalance" (max / ave of the atoms per rank), and
    pair sphgrid's statistics (sphgrid.logs.pair_statistics: windows, prunes, ...)."""
    loops = logs.loop_times(out)
    if not loops:
        raise RuntimeError(f"no 'Loop time' in the lmp output: the run did not finish\n{out[-3000:]}")
    tail = logs.last_summary(out)
    r = {"loop": loops[-1]["loop_time"], "procs": loops[-1]["ranks"], "steps": loops[-1]["steps"],
         "atoms": loops[-1]["atoms"]}
    use = re.findall(r"^([0-9.]+)% CPU use with", tail, re.M)
    if use:
        r["cpu_use"] = float(use[-1])    # the CPU time of the loop over its wall time, in %: below 100, the rank shared its core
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
    """(model name, flags) of the first CPU in /proc/cpuinfo; the model name with its cpu family
    and model numbers (a virtual machine's name may be only "AMD EPYC", the same for Zen 4, family
    25, and Zen 5, family 26)."""
    model, flags, ids = None, [], {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "model name" and model is None:
                model = value.strip()
            elif key in ("cpu family", "model") and key not in ids:
                ids[key] = value.strip()
            elif key == "flags" and not flags:
                flags = value.split()
    except OSError:
        pass
    if model and ids:
        model += f" (cpu family {ids.get('cpu family', '?')}, model {ids.get('model', '?')})"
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
    uncommitted changes), the CPU model (/proc/cpuinfo), its widest vector ISA (cpu_isa) and
    core count, the load average (the machine may be shared), the vector ISA the plugin was
    built for (isa_of() on its compile flags and the CPU's flags), the compiler and the
    compile flags (build/compile_commands.json)."""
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
            "cpu_model": model, "cpu_isa": isa_of(["-march=native"], cpu_flags), "cores": os.cpu_count(),
            "load_average": [round(x, 2) for x in os.getloadavg()],
            "isa": isa_of(flags, cpu_flags) if compiler else None,
            "compiler": version or compiler, "compiler_flags": " ".join(flags) if compiler else None}


# The portable builds of bench/isa_builds.sh (build-isa/MARCH): -march -> the ISA the tables name
PORTABLE = {"x86-64-v3": "AVX2", "x86-64-v4": "AVX-512"}
NOT_AVAILABLE = "not available"


def cpu_isa():
    """The widest vector ISA of this CPU: "avx512" (AVX-512 F), "avx2", ..."""
    return isa_of(["-march=native"], _cpu()[1])


def isa_plugins(marches=tuple(PORTABLE)):
    """march -> the plugin built for it (build-isa/MARCH/sphgridplugin.so, by bench/isa_builds.sh:
    configured and built when missing, rebuilt when the sources changed, else reused), or None
    where this CPU cannot run that ISA (x86-64-v4 without AVX-512 F)."""
    if not marches:
        return {}
    out = subprocess.run([str(HERE / "isa_builds.sh"), *marches], stdout=subprocess.PIPE, text=True,
                         check=True).stdout
    found = dict(line.split(" ", 1) for line in out.splitlines() if " " in line)
    return {m: (None if found.get(m, "not-available") == "not-available" else found[m]) for m in marches}


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def build_record(plugin, march=None):
    """What a plugin build is: its file, sha256 and time, the -march it was asked for (None:
    build/'s, native by default), the ISA, compiler and flags of provenance() on its folder."""
    plugin = Path(plugin)
    p = provenance(plugin.parent)
    return {"plugin": str(plugin), "march": march, "sha256": _sha256(plugin),
            "mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(plugin.stat().st_mtime)),
            "isa": p["isa"], "compiler": p["compiler"], "compiler_flags": p["compiler_flags"]}


def plugin_builds(marches=tuple(PORTABLE)):
    """The builds of the plugin a speed comparison runs, in the order of its columns: label ->
    build_record() or NOT_AVAILABLE: each portable ISA of `marches` (isa_plugins(); labelled by
    PORTABLE, e.g. "AVX2") and "native", the plugin of build/sphgrid.env (build/sphgridplugin.so,
    -march=native unless configured otherwise)."""
    builds = {}
    for m, so in isa_plugins(marches).items():
        builds[PORTABLE.get(m, m)] = build_record(so, m) if so else NOT_AVAILABLE
    builds["native"] = build_record(env()["SPHGRID_PLUGIN"])
    return builds


def add_baselines(builds, specs):
    """Builds of another commit beside this tree's (--baseline LABEL=PATH, repeated), so that a
    change is measured as a ratio in one run: label -> build_record(PATH) marked "baseline" (which
    bench/summary.py leaves out of the targets), after the others."""
    for spec in specs or []:
        label, sep, path = spec.partition("=")
        if not sep or not label or not Path(path).is_file():
            raise SystemExit(f"--baseline {spec}: give LABEL=PATH of a plugin file")
        builds[label] = dict(build_record(Path(path).resolve()), baseline=True)
    return builds


def builds_changed(builds):
    """The labels of the builds whose plugin file changed since plugin_builds() (rebuilt during the run)."""
    return [k for k, b in builds.items() if b != NOT_AVAILABLE and _sha256(b["plugin"]) != b["sha256"]]


def against_sph(cases, ours_deck, sph_deck, builds, rounds, log=print):
    """Every available build of `builds` (plugin_builds()) on ours_deck and LAMMPS's SPH package on
    sph_deck, alternating in every round (alternate()), for each case of `cases` (a list of
    (label, variables)). Per case a row: "case", "atoms", "steps", "ours": label -> the medians
    per step ("loop_per_step", "pair_per_step", "mem_mb", "samples": the loop times) and the
    speed-ups over the SPH package ("ratio_loop", "ratio_pair": SPH's time over ours), or
    NOT_AVAILABLE; "sph": its medians; and, for the readers of older results, "sphgrid",
    "ratio_loop" and "ratio_pair" of the native build."""
    rows = []
    for label, v in cases:
        variants = {k: (lambda so=b["plugin"]: run_lmp(ours_deck, {**v, "plugin": so}))
                    for k, b in builds.items() if b != NOT_AVAILABLE}
        variants["sph"] = lambda: run_lmp(sph_deck, v)
        res = alternate(variants, rounds, log=lambda s: log(f"{label}: {s}"))
        steps = res["sph"][0]["steps"]
        med = {k: {"loop_per_step": median(r, "loop") / steps, "pair_per_step": median(r, "pair") / steps,
                   "mem_mb": median(r, "mem_mb_max"), "samples": [x["loop"] for x in r],
                   "pair_samples": [x["pair"] for x in r], "cpu_use": [x.get("cpu_use") for x in r]}
               for k, r in res.items()}
        row = {"case": label, "variables": v, "atoms": res["sph"][0]["atoms"], "steps": steps, "rounds": rounds,
               "sph": med["sph"], "ours": {}}
        for k, b in builds.items():
            if b == NOT_AVAILABLE:
                row["ours"][k] = NOT_AVAILABLE
                continue
            o = dict(med[k], atoms=res[k][0]["atoms"])
            o["ratio_loop"] = med["sph"]["loop_per_step"] / o["loop_per_step"]
            o["ratio_pair"] = med["sph"]["pair_per_step"] / o["pair_per_step"]
            row["ours"][k] = o
        if "native" in med:
            row["sphgrid"] = row["ours"]["native"]
            row["ratio_loop"], row["ratio_pair"] = row["sphgrid"]["ratio_loop"], row["sphgrid"]["ratio_pair"]
        rows.append(cpu_time(row))
    return rows


def cpu_time(row):
    """Adds to a row of against_sph() the CPU time of the loop per step ("cpu_per_step": the
    median over the rounds of the loop time times LAMMPS's CPU use, over the steps) and its
    speed-up ("ratio_cpu"), where every run reported its CPU use. On a shared machine the wall
    time of a run depends on the share of the core it got (its CPU use, 50 to 100 %); its CPU
    time much less (but on shared cores, caches and memory still count)."""
    def per_step(o):
        if not isinstance(o, dict) or not o.get("cpu_use") or None in o["cpu_use"]:
            return None
        return float(np.median([t * u / 100 for t, u in zip(o["samples"], o["cpu_use"])])) / row["steps"]
    sph = per_step(row["sph"])
    if sph is None:
        return row
    row["sph"]["cpu_per_step"] = sph
    for o in row["ours"].values():
        t = per_step(o)
        if t is not None:
            o["cpu_per_step"], o["ratio_cpu"] = t, sph / t
    return row


def build_name(label, b):
    """A column's name for a build: "ours, AVX2 (x86-64-v3)", "ours, native (avx2)"."""
    # (a baseline from a folder without a build record names neither)
    if b == NOT_AVAILABLE or not (b.get("march") or b.get("isa")):
        return f"ours, {label}"
    return f"ours, {label} ({b['march'] or b['isa']})" if b.get("march") else f"ours, {label} ({b['isa']})"


def against_sph_tables(rows, builds, first="particles", key=lambda r: r["atoms"]):
    """Markdown: the loop and the Pair time per step (ms) of every build and of the SPH package, and
    the speed-ups (SPH's time over ours), one table each, rows of against_sph()."""
    md = []
    tables = [("LAMMPS's loop time", "loop_per_step", "ratio_loop"), ("LAMMPS's Pair time", "pair_per_step", "ratio_pair")]
    if all("cpu_per_step" in r["sph"] for r in rows):
        tables.append(("The CPU time of the loop (loop time x LAMMPS's CPU use, median over the rounds; "
                       "the steadier measure on a shared machine)", "cpu_per_step", "ratio_cpu"))
    for what, k, ratio in tables:
        names = [build_name(lb, b) for lb, b in builds.items()]
        md += [f"{what} per step (ms), and the speed-up over the SPH package (its time over ours):", "",
               f"| {first} | " + " | ".join(names) + " | SPH package | " +
               " | ".join(f"speed-up {lb}" for lb in builds) + " |",
               "|---" * (2 + 2 * len(builds)) + "|"]
        for r in rows:
            times = [NOT_AVAILABLE if o == NOT_AVAILABLE else f"{1e3 * o[k]:.3f}" if k in o else "n/a"
                     for o in r["ours"].values()]
            ups = [NOT_AVAILABLE if o == NOT_AVAILABLE else f"{o[ratio]:.2f}" if ratio in o else "n/a"
                   for o in r["ours"].values()]
            md.append(f"| {key(r)} | " + " | ".join(times) + f" | {1e3 * r['sph'][k]:.3f} | " + " | ".join(ups) + " |")
        md.append("")
    return md


def cpu_use_line(rows):
    """Markdown: the range of LAMMPS's "% CPU use" over the runs of against_sph() rows ("" without it)."""
    use = [u for r in rows for o in [*r["ours"].values(), r["sph"]] if isinstance(o, dict)
           for u in o.get("cpu_use", []) if u is not None]
    if not use:
        return []
    return [f"LAMMPS's CPU use of the runs (CPU time over wall time of the loop): {min(use):.0f} to "
            f"{max(use):.0f} % (below 100 %: the rank shared its core with other jobs).", ""]


def machine_lines(builds, load_start=None, where=None):
    """Markdown: the machine (CPU model and ISA, cores, the load average), each build's ISA and
    flags; where: the provenance() of the result (default: now)."""
    p = where or provenance()
    load = f"load average {load_start[0]:.2f} at the start, " if load_start else ""
    md = [f"Machine: {p['cpu_model']}, {p['cores']} cores, widest vector ISA {p['cpu_isa']}"
          f"{'' if p['cpu_isa'] == 'avx512' else ' (no AVX-512 F)'}; {load}{p['load_average'][0]:.2f} at the end "
          f"(the load of other jobs: the machine was shared, so compare the ratios of this run, measured "
          f"alternately, not its times). Commit {(p['commit'] or '?')[:7]}"
          f"{' with uncommitted changes' if p['uncommitted_changes'] else ''}.", "", "Builds of the plugin:", ""]
    for lb, b in builds.items():
        if b == NOT_AVAILABLE:
            md.append(f"- {lb}: {NOT_AVAILABLE} (this CPU has no {lb})")
        elif b.get("isa") or b.get("compiler_flags"):
            md.append(f"- {lb}: `{b['plugin']}`, built for {b['isa']}: `{b['compiler_flags']}`")
        else:    # (a baseline whose folder has no build record)
            md.append(f"- {lb}: `{b['plugin']}` (sha256 {b['sha256'][:12]}), its ISA and flags not recorded")
    return md + [""]


def save(name, data, markdown, builds=None):
    """bench/results/NAME.json (data with the machine, the date and provenance(), or the ones data
    holds; with builds, a dict label -> build_record() or NOT_AVAILABLE, provenance "builds" says
    which plugins ran) and NAME.md."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    where = data.get("provenance") or provenance()
    if builds:
        where["builds"] = builds
    data = dict(data, machine=platform.processor() or platform.machine(), cores=os.cpu_count(),
                date=data.get("date") or time.strftime("%Y-%m-%d"), provenance=where)
    (RESULTS / f"{name}.json").write_text(json.dumps(data, indent=1))
    (RESULTS / f"{name}.md").write_text(markdown)
