"""Stability suite: stiff and extreme cases of USER-SPHGRID, each run through
``lmp`` with its expected outcome, and a report of what happened.

The cases (``examples/stability/``, decks ``in.channel``, ``in.column`` and
``in.lattice``; ``--list`` prints them) cover the regimes a weakly
compressible SPH run meets: low and high Reynolds number, a very high sound
speed, a very high viscosity, a gravity-dominated column; a fixed time step
under and over each limit of fix sphgrid (CFL, viscous, force: Morris, Fox &
Zhu 1997, eq. 25-27); 4 particles across a channel and 10^6 particles;
h/dx from 1.0 to 2.5, h varying 10x, one particle with 20x h; the pairing
instability (Dehnen & Aly 2012), the tensile instability (Swegle et al. 1995;
Monaghan 2000) and the background pressure; the time integration of the
continuity density on inviscid sound waves. The catalogue is data:
``cases.json`` beside this module (:mod:`sphgrid.stability.cases`).

For each case the tool records the outcome (stable; stopped with an ERROR of
the package; a WARNING; or a FAILURE of the package: NaN in the output, lost
atoms, fluid particles outside the walls, a crash or a hang), the largest
|rho/rho0 - 1|, the kinetic energy against the expected one (the analytic
channel flow; the total energy for the inviscid cases), the time step and
the limits of fix sphgrid (its vector f_ID[1..4]), the wall-clock time, and
whether all of this met the case's expectation. It writes ``report.json`` and
``report.md`` into the output folder (default examples/stability).

Command line: ``sphgrid-stability`` (all cases), ``--cases NAME ...``,
``--np 2``, ``--quick`` (shorter runs, 10^5 instead of 10^6 particles),
``--out DIR``, ``--list``. The exit status is 1 when a run ended in a package
failure, 0 otherwise (an expectation that was not met is reported, not an exit).
"""

import argparse
import sys
import time
from pathlib import Path

from .. import runner
from .cases import CASES
from .checks import check_case
from .measure import compare_forces, measure
from .outcome import classify, messages, run_deck, thermo_table
from .report import write_report


def run_one(case, outdir, np_, quick):
    variables = dict(case.variables)
    if quick:
        variables.update(case.quick)
    prefix = case.name.replace("<", "lt").replace(".", "p")
    run = run_deck(outdir, case.deck, prefix, variables, np_, case.timeout)
    m = measure(case, run)
    outcome, detail = classify(run, thermo_table(run["log"]), m.get("fluid_outside", 0))
    warnings = messages(run["log"] + "\n" + run["stdout"], "WARNING")
    other = None
    if case.compare:
        run2 = run_deck(outdir, case.deck, prefix + "-compare", {**variables, **case.compare}, np_, case.timeout)
        m2 = measure(case, run2)
        out2, det2 = classify(run2, thermo_table(run2["log"]))
        other = {"variables": case.compare, "outcome": out2, "detail": det2, "wall_time": run2["wall_time"],
                 "warnings": messages(run2["log"] + "\n" + run2["stdout"], "WARNING"),
                 "time_per_step": m2.get("time_per_step")}
        if out2 == "stable" and outcome == "stable" and run["dump"].exists() and run2["dump"].exists():
            other["same_forces"], other["forces_detail"] = compare_forces(run["dump"], run2["dump"])
        else:
            other["same_forces"], other["forces_detail"] = False, f"second run: {out2} {det2}"
        m["compare"] = other
    checks = check_case(case, outcome, detail, m, warnings, other)
    return {"name": case.name, "family": case.family, "deck": f"examples/stability/in.{case.deck}",
            "what": case.what, "variables": variables, "expect": case.expect, "outcome": outcome,
            "detail": detail, "warnings": warnings, "metrics": m, "checks": checks,
            "met": all(c[1] for c in checks), "package_failure": outcome == "failure",
            "wall_time": run["wall_time"] + (other["wall_time"] if other else 0.0),
            "command": run["command"]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=None, help="names of the cases to run (default: all; "
                    "a name ending in * selects by prefix)")
    ap.add_argument("--np", dest="np_", type=int, default=1, help="MPI ranks per run (1)")
    ap.add_argument("--out", default=None, help="output folder (examples/stability)")
    ap.add_argument("--quick", action="store_true", help="shorter runs, 10^5 particles for N1e6")
    ap.add_argument("--list", action="store_true", help="print the cases and exit")
    a = ap.parse_args(argv)
    if a.list:
        for c in CASES:
            print(f"{c.name:34s} {c.family:17s} in.{c.deck:8s} {c.what}")
        return 0
    selected = CASES
    if a.cases:
        names = {c.name for c in CASES}
        for n in a.cases:
            if not n.endswith("*") and n not in names:
                ap.error(f"unknown case '{n}': --list shows them")
        selected = [c for c in CASES if any(c.name == n or (n.endswith("*") and c.name.startswith(n[:-1]))
                                            for n in a.cases)]
    out = Path(a.out) if a.out else runner.repo_root() / "examples" / "stability"
    runs = out / "runs"
    t0 = time.time()
    results = []
    for k, c in enumerate(selected):
        print(f"sphgrid-stability: [{k + 1}/{len(selected)}] {c.name} ...", end=" ", flush=True)
        r = run_one(c, runs, a.np_, a.quick)
        results.append(r)
        print(f"{r['outcome']}{' (' + r['detail'][:70] + ')' if r['detail'] else ''}; "
              f"{'met' if r['met'] else 'NOT MET'}; {r['wall_time']:.1f} s", flush=True)
    meta = {"np": a.np_, "quick": a.quick, "wall_time": time.time() - t0,
            "date": time.strftime("%Y-%m-%d"), "cases": [c.name for c in selected]}
    md = write_report(out, results, meta)
    failures = sum(r["package_failure"] for r in results)
    print(f"sphgrid-stability: {sum(r['met'] for r in results)} of {len(results)} met their expectation; "
          f"{failures} package failures; report {md}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
