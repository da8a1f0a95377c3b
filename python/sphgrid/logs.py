"""Reading what LAMMPS writes: a log file or the screen output of ``lmp``.

The one reader of LAMMPS's wording for the tools of this package and the
benchmarks in bench/. Each function takes the text and returns plain values:

- :func:`thermo_runs`: the thermo table of every run (column -> array), and
  :func:`thermo_rows` the same rows as dicts;
- :func:`loop_times`: the "Loop time of T on P procs for S steps with N atoms"
  line of every run; :func:`last_summary` the text from the last of them on;
- :func:`timer_breakdown`: LAMMPS's "Section | min time | avg time | max time"
  table (Pair, Neigh, Comm, ...) of a run;
- :func:`memory_mb`: the "Per MPI rank memory allocation (min/avg/max)" lines;
- :func:`neighbor_totals`: total neighbours, average per atom, list builds and
  dangerous builds of a run; :func:`nlocal` its Nlocal statistics;
- :func:`messages`: the distinct ERROR or WARNING messages;
- :func:`timesteps`: the arguments of the ``timestep`` commands the log echoes;
- :func:`printed_values`: key=value pairs of lines a deck prints with a tag;
- :func:`pair_statistics`: the statistics lines of pair sphgrid (its windows
  and gathered blocks at set-up, its pruning, its prunes and list builds).

Functions "of a run" read the first match in the text they are given: pass
:func:`last_summary` for the last run.
"""

import re

import numpy as np

NUMBER = r"[-+0-9.eE]+"
LOOP_TIME = re.compile(rf"Loop time of ({NUMBER}) on (\d+) procs for (\d+) steps with (\d+) atoms")
TIMER_SECTIONS = ("Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other")
_TIMER_ROW = re.compile(r"^(\w+)\s*\|\s*(" + NUMBER + r")?\s*\|\s*(" + NUMBER + r")\s*\|\s*(" + NUMBER + r")?\s*\|",
                        re.M)
_MEMORY = re.compile(rf"Per MPI rank memory allocation \(min/avg/max\) = ({NUMBER}) \| ({NUMBER}) \| ({NUMBER}) "
                     "Mbytes")
_NLOCAL = re.compile(rf"Nlocal:\s+({NUMBER}) ave\s+({NUMBER}) max\s+({NUMBER}) min")
_LOCATION = re.compile(r"\s*\([^()]*\.(?:cpp|h):\d+\)\s*$")   # LAMMPS's " (src/file.cpp:123)"

# pair sphgrid's statistics lines (pair_sphgrid.rst, "Output"): at set-up, how its lists fell into
# windows of consecutive particles and gathered blocks, and, with prune, what pruning kept; at the end
# of a run, its prunes and list builds
_PAIR_WINDOWS = re.compile(rf"pair sphgrid: ({NUMBER}) list candidates per particle, (\d+) % of them in "
                           rf"({NUMBER}) windows of (\d+) consecutive particles, the rest in ({NUMBER}) gathered "
                           "blocks")
_PAIR_PRUNED = re.compile(rf"pair sphgrid: pruned to the support \+ ({NUMBER}): ({NUMBER}) candidates per "
                          rf"particle in ({NUMBER}) windows and ({NUMBER}) gathered blocks, (\d+) lanes per "
                          r"particle \((\d+) without")
_PAIR_PRUNES = re.compile(rf"pair sphgrid: ({NUMBER}) prunes and ({NUMBER}) list builds per rank in (\d+) steps")


def _float(word):
    try:
        return float(word)
    except ValueError:
        return None


def thermo_runs(text):
    """The thermo table of every run, in order: a list of dicts column -> array (one
    per "Step ..." header; a header without rows gives arrays of length 0). A row is a
    line of as many numbers as the header has columns (nan and inf included) between the
    header and the run's "Loop time"; other lines there (a WARNING) are skipped."""
    runs, header, rows = [], None, []

    def close():
        if header is not None:
            a = np.array(rows, dtype=float).reshape(len(rows), len(header))
            runs.append({c: a[:, k] for k, c in enumerate(header)})

    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            close()
            header, rows = words, []
        elif header is not None and line.startswith("Loop time"):
            close()
            header = None
        elif header is not None and len(words) == len(header):
            values = [_float(w) for w in words]
            if None not in values:
                rows.append(values)
    close()
    return runs


def thermo_rows(text):
    """The thermo rows of every run, in order, each a dict column -> float."""
    return [{c: float(t[c][k]) for c in t} for t in thermo_runs(text) for k in range(len(t["Step"]))]


def loop_times(text):
    """Every run's "Loop time" line: list of {"loop_time", "ranks", "steps", "atoms"}."""
    return [{"loop_time": float(t), "ranks": int(p), "steps": int(s), "atoms": int(n)}
            for t, p, s, n in LOOP_TIME.findall(text)]


def cpu_use(text):
    """LAMMPS's "% CPU use" of the last run in text (CPU time over wall time of its loop), in
    per cent; nan when no run finished."""
    m = re.findall(r"([0-9.]+)% CPU use", text)
    return float(m[-1]) if m else float("nan")


def last_summary(text):
    """The text from the last "Loop time" line on (the last run's timings and statistics),
    '' when no run finished."""
    k = text.rfind("Loop time of")
    return text[k:] if k >= 0 else ""


def timer_breakdown(text):
    """LAMMPS's timer table of the first run in text: {section (lower case): {"min", "avg",
    "max"}} in seconds, over the ranks ("Other" has its avg only: min and max None)."""
    out = {}
    for name, lo, avg, hi in _TIMER_ROW.findall(text):
        if name in TIMER_SECTIONS and name.lower() not in out:
            out[name.lower()] = {"min": _float(lo), "avg": float(avg), "max": _float(hi)}
    return out


def memory_mb(text):
    """Every "Per MPI rank memory allocation" line: list of (min, avg, max) in Mbytes."""
    return [tuple(float(v) for v in m) for m in _MEMORY.findall(text)]


def neighbor_totals(text):
    """The neighbour statistics of the first run in text: "neighbors" (Total # of
    neighbors), "ave_neighs" (per atom), "builds" (Neighbor list builds), "dangerous"
    (Dangerous builds); the ones the text lacks are left out."""
    out = {}
    for key, pattern, kind in (("neighbors", r"Total # of neighbors = (\d+)", int),
                               ("ave_neighs", rf"Ave neighs/atom = ({NUMBER})", float),
                               ("builds", r"Neighbor list builds = (\d+)", int),
                               ("dangerous", r"Dangerous builds = (\d+)", int)):
        m = re.search(pattern, text)
        if m:
            out[key] = kind(m.group(1))
    return out


def nlocal(text):
    """The last Nlocal statistics line in text: {"ave", "max", "min"} (atoms per rank), or None."""
    m = _NLOCAL.findall(text)
    return dict(zip(("ave", "max", "min"), (float(v) for v in m[-1]))) if m else None


def strip_location(line):
    """A message line without LAMMPS's source location " (src/file.cpp:123)"."""
    return _LOCATION.sub("", line.strip())


def messages(text, kind):
    """The first line of each distinct message of a kind ("ERROR" or "WARNING"), in order,
    without LAMMPS's source location."""
    seen = []
    for line in text.splitlines():
        if line.startswith(kind):
            m = strip_location(line)
            if m not in seen:
                seen.append(m)
    return seen


def timesteps(text):
    """The argument of every ``timestep`` command the log echoes, in order."""
    return [float(v) for v in re.findall(rf"^\s*timestep\s+({NUMBER})", text, flags=re.M)]


def printed_values(text, tag):
    """key=value pairs of the lines starting with tag (numbers as floats, the rest as text)."""
    out = {}
    for line in text.splitlines():
        if line.startswith(tag):
            for kv in line[len(tag):].split():
                if "=" in kv:
                    k, v = kv.split("=", 1)
                    f = _float(v)
                    out[k] = v if f is None else f
    return out


def pair_statistics(text):
    """What pair sphgrid's statistics lines say: from its first set-up line, "candidates",
    "in_windows" (fraction of the candidates in windows), "windows", "lanes" (per window),
    "blocks" (gathered, per particle); from its first pruning line, "prune_margin",
    "pruned_candidates", "pruned_windows", "pruned_blocks", "pruned_lanes",
    "unpruned_lanes" (lanes per particle per pass); from its last end-of-run line,
    "prunes", "list_builds" (per rank) and "prune_steps". Lines the text lacks give no keys."""
    out = {}
    m = _PAIR_WINDOWS.search(text)
    if m:
        out.update(candidates=float(m.group(1)), in_windows=float(m.group(2)) / 100.0,
                   windows=float(m.group(3)), lanes=int(m.group(4)), blocks=float(m.group(5)))
    m = _PAIR_PRUNED.search(text)
    if m:
        out.update(prune_margin=float(m.group(1)), pruned_candidates=float(m.group(2)),
                   pruned_windows=float(m.group(3)), pruned_blocks=float(m.group(4)),
                   pruned_lanes=int(m.group(5)), unpruned_lanes=int(m.group(6)))
    m = _PAIR_PRUNES.findall(text)
    if m:
        out.update(prunes=float(m[-1][0]), list_builds=float(m[-1][1]), prune_steps=int(m[-1][2]))
    return out
