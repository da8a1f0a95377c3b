"""Fuzzer of the example decks: bad input must end in a clean LAMMPS ERROR.

Each case takes one of the example decks (examples/poiseuille/in.poiseuille,
examples/couette/in.couette, examples/poiseuille3d/in.poiseuille3d) at a tiny
size and run time, with a ``compute sphgrid/atom`` (summed into the thermo
output) and ``set ... d_h / d_rho`` lines added so that every style of the
plugin is on the input, and the styles' keywords spelled out at their
defaults (the same run, but every keyword can be mutated). It mutates the
deck one to three times: it drops, duplicates or swaps arguments, replaces
one by a corrupted token (-1, 0, 1e308, nan, a word, a huge integer, a
keyword of one of the styles, a group that does not exist, a type index 0 or
99, ...), drops a whole line or swaps the order of two lines. Only the lines
that use the plugin's styles (``pair_style sphgrid``, ``pair_coeff``,
``fix ... sphgrid``, ``compute ... sphgrid/atom``) and the lines they depend
on (``mass``, ``timestep``, ``atom_style``, ``dimension``, ``neighbor``,
``set``) are mutated. Then it runs ``lmp`` on the case (one rank, a time
bound per case) and classifies the result:

- ran: exit 0 and no ERROR line;
- error: non-zero exit with a line starting with ERROR (the expected clean refusal);
- signal: killed by a signal (negative exit code, or 128 + n), or a crash
  message ("Segmentation fault", "signal") in the output;
- hang: still running at the time bound (then killed);
- nan: exit 0 but a thermo row holds nan or inf;
- silent failure: an exit code that disagrees with the output (non-zero without
  an ERROR line, or 0 with one).

The last four are failures; their decks (self-contained: the variables are
set at the top) and outputs are written to ``--out``/failures, next to
fuzz.json and fuzz.md (the summary).

``--sweep`` runs, instead of random cases, every number of the mutated lines
replaced by each extreme value (-1, 0, +-1e308, +-1e-300, 99999999999) one
at a time: the values that pass LAMMPS's parser and reach the physics, which
random cases hit rarely.

    sphgrid-fuzz --cases 400 --seed 1 --out fuzz-output
    sphgrid-fuzz --sweep --out fuzz-sweep
"""

import argparse
import json
import random
import re
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

from . import logs, runner
from .runner import read_env, repo_root

DECKS = ("poiseuille/in.poiseuille", "couette/in.couette", "poiseuille3d/in.poiseuille3d")

# Small and short: 6 particles across the channel, a few time steps, so that an
# unmutated deck runs in well under a second and a legitimate run is far below
# the time bound.
DECK_VARIABLES = {"N": 6, "tend": 0.05, "prefix": "case"}

# Added after the `fix ... sphgrid` line of every deck: the compute and the set
# lines are then on the input (and mutated) too; the thermo output shows the
# compute's sums, so a nan in any of its values reaches the nan check.
ADDED_LINES = (
    "set             group all d_h ${h}",
    "set             group fluid d_rho ${rho0}",
    "compute         sphatom all sphgrid/atom rho drho p h neighbors wsum",
    "compute         sphsum all reduce sum c_sphatom[*]",
)
THERMO_ADDITION = " c_sphsum[*]"

# The keywords of the styles at their default values, appended to the decks'
# lines: the runs are the same, and the mutations reach every keyword.
DEFAULT_KEYWORDS = {
    "pair_style": " density continuity viscosity morris eta 0.01 artificial 0.0 0.0 diffusion none shifting none bins paper eps 0.01",
    "pair_coeff": " pb 0.0",
    "fix": " adaptive no cfl 0.25 viscous 0.125 force 0.25 safety 1.0 densitylimit 0.5 check 1",
}

# Commands whose lines are mutated (besides those of the plugin's styles).
DEPENDENCIES = ("mass", "timestep", "atom_style", "dimension", "neighbor", "set")

# Keywords and values of pair_style sphgrid, pair_coeff, fix sphgrid and
# compute sphgrid/atom: put where another style (or another position) expects
# something else.
STYLE_KEYWORDS = ("density", "viscosity", "eta", "artificial", "wall", "accel", "bins", "eps",
                  "diffusion", "molteni", "antuono", "fourtakas", "shifting", "sun", "surface", "max",
                  "transport", "correct",
                  "summation", "adami", "noslip", "freeslip", "paper", "lammps", "morris", "none",
                  "tait", "linear", "pb", "mu",
                  "h", "adaptive", "cfl", "viscous", "force", "safety", "dtmax", "dtmin",
                  "densitylimit", "check",
                  "rho", "drho", "p", "neighbors", "wsum")

# Put in place of a number: values that pass a parser but may break the physics
# (1e-308 is below the normal doubles and LAMMPS refuses it; 1e-300 passes).
EXTREME_VALUES = ("-1", "0", "1e308", "-1e308", "1e-300", "-1e-300", "99999999999")

CORRUPT_TOKENS = ("-1", "0", "1e308", "-1e308", "nan", "inf", "-inf", "1e-308", "foo", "99999999999",
                  "nogroup", "99", "2*1")

# A line of the plugin's styles is this many times as likely to be mutated as a
# line of a command they depend on (most bad core commands only test LAMMPS).
STYLE_LINE_WEIGHT = 3

FAILURES = ("signal", "hang", "nan", "silent failure")
OUTCOMES = ("ran", "error") + FAILURES


def mutable_kind(line):
    """The command of a line the fuzzer mutates, or None: the plugin's styles
    and the commands they depend on."""
    words = line.split("#", 1)[0].split()
    if not words:
        return None
    cmd = words[0]
    if cmd == "pair_style" and len(words) > 1 and words[1] == "sphgrid":
        return cmd
    if cmd == "pair_coeff" or cmd in DEPENDENCIES:
        return cmd
    if cmd == "fix" and len(words) > 3 and words[3] == "sphgrid":
        return cmd
    if cmd == "compute" and len(words) > 3 and words[3] == "sphgrid/atom":
        return cmd
    return None


def mutable_positions(kind, words):
    """Indices of the words of a mutable line that the argument mutations may
    touch: all but the command and the style name of pair_style, fix and
    compute (a mutated style name only tests LAMMPS's "Unrecognized style")."""
    fixed = {"pair_style": (0, 1), "fix": (0, 3), "compute": (0, 3)}.get(kind, (0,))
    return [i for i in range(len(words)) if i not in fixed]


def base_deck(name):
    """The text of example deck `name` with DEFAULT_KEYWORDS appended to the
    lines of the styles, ADDED_LINES after its fix sphgrid line and the
    compute's sums appended to its thermo_style."""
    lines = []
    for line in (repo_root() / "examples" / name).read_text().splitlines():
        kind = mutable_kind(line)
        if line.split()[:1] == ["thermo_style"]:
            line += THERMO_ADDITION
        line += DEFAULT_KEYWORDS.get(kind, "")
        lines.append(line)
        if kind == "fix":
            lines.extend(ADDED_LINES)
    return "\n".join(lines) + "\n"


def header(variables, comment):
    """Lines that set the deck's index variables (the first definition of an
    index variable wins), so a case deck runs on its own with `lmp -in`."""
    lines = [f"# {c}" for c in comment]
    lines += [f"variable {k} index {v}" for k, v in variables.items()]
    return "\n".join(lines) + "\n"


def is_number(word):
    """Whether a word reads as a floating-point number (nan and inf included)."""
    try:
        float(word)
        return True
    except ValueError:
        return False


def is_value(word):
    """Whether a deck word is a number: a literal, or a variable LAMMPS substitutes."""
    return word.startswith("$") or is_number(word)


def mutate_arguments(words, kind, rng):
    """One argument mutation of a line's words (drop, duplicate, swap,
    corrupt any argument, or corrupt a number with an extreme value); returns
    the new words and a description, or None if the line has no argument to
    mutate."""
    positions = mutable_positions(kind, words)
    if not positions:
        return None
    op = rng.choice(("drop", "duplicate", "swap", "corrupt", "corrupt number"))
    values = [p for p in positions if is_value(words[p])]
    i = rng.choice(values if op == "corrupt number" and values else positions)
    new = list(words)
    if op == "drop":
        del new[i]
        return new, f"drop argument {i} '{words[i]}'"
    if op == "duplicate":
        new.insert(i, words[i])
        return new, f"duplicate argument {i} '{words[i]}'"
    if op == "swap" and len(positions) > 1:
        j = rng.choice([p for p in positions if p != i])
        new[i], new[j] = new[j], new[i]
        return new, f"swap arguments {i} '{words[i]}' and {j} '{words[j]}'"
    if op == "corrupt number" and values:
        token = rng.choice(EXTREME_VALUES)
    else:
        token = rng.choice(CORRUPT_TOKENS + (rng.choice(STYLE_KEYWORDS),))
    new[i] = token
    return new, f"replace argument {i} '{words[i]}' by '{token}'"


def mutate(lines, rng):
    """Apply one mutation to the deck's lines in place; returns its description."""
    mutable = [k for k, line in enumerate(lines) if mutable_kind(line)]
    weights = [1 if mutable_kind(lines[k]) in DEPENDENCIES else STYLE_LINE_WEIGHT for k in mutable]
    k = rng.choices(mutable, weights=weights)[0]
    kind = mutable_kind(lines[k])
    op = rng.choices(("argument", "drop line", "swap lines"), weights=(6, 1, 1))[0]
    if op == "drop line":
        line = lines.pop(k)
        return f"drop line '{line.strip()}'"
    if op == "swap lines" and len(mutable) > 1:
        m = rng.choice([j for j in mutable if j != k])
        lines[k], lines[m] = lines[m], lines[k]
        return f"swap lines '{lines[m].strip()}' and '{lines[k].strip()}'"
    words = lines[k].split("#", 1)[0].split()
    changed = mutate_arguments(words, kind, rng)
    if changed is None:
        line = lines.pop(k)
        return f"drop line '{line.strip()}'"
    new, what = changed
    lines[k] = " ".join(new)
    return f"{kind}: {what}"


def random_cases(decks, count, seed):
    """`count` random cases: (deck name, mutated deck text, descriptions of
    its 1-3 mutations); the first n cases of a seed do not depend on `count`."""
    rng = random.Random(seed)
    cases = []
    for _ in range(count):
        name = rng.choice(sorted(decks))
        lines = decks[name].splitlines()
        mutations = [mutate(lines, rng) for _ in range(rng.choices((1, 2, 3), weights=(6, 3, 1))[0])]
        cases.append((name, "\n".join(lines) + "\n", mutations))
    return cases


def sweep_cases(decks):
    """The systematic counterpart of random_cases: every number of every
    mutable line of every deck replaced by each of EXTREME_VALUES, one at a time."""
    cases = []
    for name in sorted(decks):
        lines = decks[name].splitlines()
        for k, line in enumerate(lines):
            kind = mutable_kind(line)
            if not kind:
                continue
            words = line.split("#", 1)[0].split()
            for i in (i for i in mutable_positions(kind, words) if is_value(words[i])):
                for value in EXTREME_VALUES:
                    new = words[:i] + [value] + words[i + 1:]
                    text = "\n".join(lines[:k] + [" ".join(new)] + lines[k + 1:]) + "\n"
                    cases.append((name, text, [f"{kind}: replace argument {i} '{words[i]}' by '{value}'"]))
    return cases


def thermo_has_nan(out):
    """Whether a thermo row (a line of numbers under a thermo header) holds nan or inf."""
    return any(not np.all(np.isfinite(v)) for t in logs.thermo_runs(out) for v in t.values())


def classify(rc, out, timed_out):
    """The outcome of one run (see the module's docstring)."""
    if timed_out:
        return "hang"
    if rc < 0 or rc > 128 or re.search(r"segmentation fault|signal", out, re.I):
        return "signal"
    has_error = bool(logs.messages(out, "ERROR"))
    if rc != 0:
        return "error" if has_error else "silent failure"
    if has_error:
        return "silent failure"
    return "nan" if thermo_has_nan(out) else "ran"


def run_deck(lmp, text, timeout):
    """Run `lmp -in` on a deck in a scratch folder; returns (exit code, output,
    timed out, seconds). A run still going at `timeout` is killed with its
    process group."""
    with tempfile.TemporaryDirectory(prefix="sphgrid-fuzz-") as tmp:
        Path(tmp, "in.case").write_text(text)
        r = runner.execute(runner.command("in.case", lmp=lmp), tmp, timeout=timeout)
        return r.rc, r.output, r.timed_out, r.wall_time


def first_error(out):
    """The first ERROR line of an output, without its source location."""
    errors = logs.messages(out, "ERROR")
    return errors[0] if errors else None


def check_baseline(lmp, decks, variables, timeout):
    """Run every unmutated deck: each must end in "ran", else the fuzzing would
    test nothing. Returns the run time of each."""
    seconds = {}
    for name, text in decks.items():
        rc, out, timed_out, dt = run_deck(lmp, header(variables, [f"unmutated {name}"]) + text, timeout)
        outcome = classify(rc, out, timed_out)
        if outcome != "ran":
            raise RuntimeError(f"sphgrid-fuzz: the unmutated deck {name} ends in '{outcome}' "
                               f"(exit {rc}), not 'ran':\n{out[-3000:]}")
        seconds[name] = round(dt, 3)
    return seconds


def run_fuzz(cases, seed, timeout, out, lmp, plugin, log=print, sweep=False):
    """Run the baseline and `cases` random mutated decks (or, with `sweep`,
    the cases of sweep_cases); writes fuzz.json, fuzz.md and the failing decks
    to `out` and returns the summary (a dict)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    decks = {name: base_deck(name) for name in DECKS}
    variables = {"plugin": plugin, **DECK_VARIABLES}
    baseline = check_baseline(lmp, decks, variables, timeout)
    todo = sweep_cases(decks) if sweep else random_cases(decks, cases, seed)
    command = f"sphgrid-fuzz {'--sweep' if sweep else f'--cases {cases} --seed {seed}'} --timeout {timeout}"
    log(f"sphgrid-fuzz: unmutated decks ran in {', '.join(f'{s:.2f}' for s in baseline.values())} s; "
        f"{len(todo)} cases ({'sweep' if sweep else f'seed {seed}'}), time bound {timeout} s")
    counts = Counter({o: 0 for o in OUTCOMES})
    results, errors = [], Counter()
    t0 = time.time()
    for case, (name, text, mutations) in enumerate(todo, start=1):
        deck = header(variables, [f"{command}, case {case}: examples/{name} with"]
                      + [f"  {m}" for m in mutations]) + text
        rc, output, timed_out, dt = run_deck(lmp, deck, timeout)
        outcome = classify(rc, output, timed_out)
        counts[outcome] += 1
        result = {"case": case, "deck": name, "mutations": mutations, "outcome": outcome,
                  "exit": rc, "seconds": round(dt, 3), "error": first_error(output)}
        if outcome == "error":
            errors[re.sub(r"^ERROR( on proc \d+)?: ", "", result["error"])] += 1
        if outcome in FAILURES:
            folder = out / "failures" / f"case{case:04d}"
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "in.case").write_text(deck)
            (folder / "output.txt").write_text(output)
            result["folder"] = str(folder)
            log(f"  case {case}: {outcome} (exit {rc}) for examples/{name}: {'; '.join(mutations)}")
        results.append(result)
        if case % 25 == 0 or case == len(todo):
            nfail = sum(counts[f] for f in FAILURES)
            log(f"  {case}/{len(todo)} cases in {time.time() - t0:.0f} s, {nfail} failures so far")
    summary = {"command": command, "seed": None if sweep else seed, "cases": len(todo), "timeout": timeout,
               "deck_variables": DECK_VARIABLES,
               "baseline_seconds": baseline, "seconds": round(time.time() - t0, 1),
               "counts": dict(counts), "failures": [r for r in results if r["outcome"] in FAILURES],
               "common_errors": errors.most_common(10), "results": results}
    (out / "fuzz.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "fuzz.md").write_text(markdown(summary))
    return summary


def markdown(summary):
    """The Markdown summary of a fuzzing run: command, counts, failures, common refusals."""
    lines = ["# sphgrid-fuzz", "",
             f"`{summary['command']}`: {summary['cases']} mutated cases of the example decks "
             f"(variables {', '.join(f'{k} {v}' for k, v in summary['deck_variables'].items())}), "
             + (f"seed {summary['seed']}, " if summary["seed"] is not None else "")
             + f"time bound {summary['timeout']} s per case, "
             f"{summary['seconds']:.0f} s in all.", "",
             "| outcome | cases |", "|---|---|"]
    lines += [f"| {o} | {summary['counts'][o]} |" for o in OUTCOMES]
    lines += ["", "## Failures", ""]
    if summary["failures"]:
        for f in summary["failures"]:
            lines.append(f"- case {f['case']}: {f['outcome']} (exit {f['exit']}), examples/{f['deck']}: "
                         f"{'; '.join(f['mutations'])}")
    else:
        lines.append("None: no signal, hang, nan or silent failure.")
    lines += ["", "## Most common refusals", "", "| cases | ERROR |", "|---|---|"]
    lines += [f"| {n} | {msg.replace('|', '/')} |" for msg, n in summary["common_errors"]]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=300, help="number of mutated decks to run")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random generator")
    ap.add_argument("--timeout", type=float, default=20.0, help="time bound of one case (s): a hang")
    ap.add_argument("--out", default="fuzz-output", help="folder of fuzz.json, fuzz.md and failures/")
    ap.add_argument("--sweep", action="store_true",
                    help="instead of random cases: every number of the mutated lines replaced by each "
                         "extreme value (-1, 0, +-1e308, +-1e-300, 99999999999), one at a time")
    a = ap.parse_args(argv)
    env = read_env()
    if not env.get("SPHGRID_LMP") or not env.get("SPHGRID_PLUGIN"):
        ap.error("no lmp/plugin found: run scripts/setup.sh (or make) first, or set SPHGRID_LMP "
                 "and SPHGRID_PLUGIN")
    summary = run_fuzz(a.cases, a.seed, a.timeout, a.out, env["SPHGRID_LMP"],
                       str(Path(env["SPHGRID_PLUGIN"]).resolve()), log=lambda s: print(s, flush=True),
                       sweep=a.sweep)
    print(", ".join(f"{o} {summary['counts'][o]}" for o in OUTCOMES))
    print(f"sphgrid-fuzz: report {Path(a.out) / 'fuzz.md'}")
    return 1 if summary["failures"] else 0


if __name__ == "__main__":
    sys.exit(main())
