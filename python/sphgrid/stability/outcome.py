"""Running one deck of the stability suite and telling its outcome: stable,
stopped with an ERROR of the package, or a FAILURE of the package (NaN in
the output, lost atoms, fluid outside the walls, a crash or a hang)."""

from pathlib import Path

import numpy as np

from .. import logs, runner

EXAMPLES = runner.repo_root() / "examples" / "stability"
PARAMS_TAG = "stability-params:"     # the line of derived values each deck prints


def run_deck(outdir, deck, prefix, variables, np_=1, timeout=600.0):
    """Run examples/stability/in.DECK with lmp (under mpirun for np_ > 1) in outdir;
    never raises for a failed run: returns rc, the log text, stdout, wall-clock, timeout flag."""
    lmp, plugin = runner.tools()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    dump = outdir / f"{prefix}.dump"
    if dump.exists():
        dump.unlink()
    r = runner.run(EXAMPLES / f"in.{deck}", {"plugin": plugin, "prefix": prefix, **variables}, outdir,
                   timeout=timeout, lmp=lmp, log=f"{prefix}.log", screen="none", np_=np_, nice=10)
    shown = " ".join(f"-var {k} {v}" for k, v in variables.items())
    return {"rc": None if r.timed_out else r.rc, "log": r.log, "stdout": r.output, "wall_time": r.wall_time,
            "timeout": r.timed_out, "command": f"lmp -in in.{deck} {shown}".strip(), "dump": dump}


def thermo_table(text):
    """The thermo block of the last run in a log: dict column -> array ({} without rows)."""
    runs = logs.thermo_runs(text)
    return runs[-1] if runs and len(runs[-1]["Step"]) else {}


def deck_params(text):
    """key=value pairs of the 'stability-params:' lines the decks print."""
    return logs.printed_values(text, PARAMS_TAG)


messages = logs.messages


def classify(run, thermo, fluid_outside=0):
    """stable / error / FAILURE: ... from a run."""
    text = run["log"] + "\n" + run["stdout"]
    errors = messages(text, "ERROR")
    finite = all(np.all(np.isfinite(v)) for v in thermo.values()) if thermo else True
    if run["timeout"]:
        return "failure", "hang: no end within the time limit"
    if errors:
        e = errors[0]
        if "Lost atoms" in e:
            return "failure", f"lost atoms ({e})"
        if not finite:
            return "failure", f"NaN in the output before the error ({e})"
        return "error", e
    if run["rc"] != 0:
        return "failure", f"crash: exit code {run['rc']} without an ERROR message"
    if not finite:
        return "failure", "NaN or inf in the thermo output without an error"
    if fluid_outside > 0:
        return "failure", f"{int(fluid_outside)} fluid particles outside the walls without an error"
    if not thermo:
        return "failure", "no thermo output"
    return "stable", ""
