"""Are two builds of the plugin bit for bit the same on the reference decks?

Runs each case below with plugin A and plugin B (by default the one this tree
built, build/sphgridplugin.so, against another: --other), with a dump of every
particle's id, x, v, rho, p and f at full precision added before the deck's
run, and compares the dumps byte for byte. For a change that must not change
behaviour (a restructure), every case must be identical.

    .venv/bin/python bench/identical.py --other /path/to/old/sphgridplugin.so

The cases cover 2D and 3D, walls on (Poiseuille, Couette, Poiseuille 3D, the
dam break's free surface) and off (the periodic speed box, the stability
lattice with varying h, summation density, artificial viscosity), 1 and 2 ranks.
Writes bench/results/identical.json and .md.
"""

import argparse
import filecmp
import json
import sys
import tempfile
from pathlib import Path

from common import build_record, provenance, run_lmp, save

TOP = Path(__file__).resolve().parent.parent
EX = TOP / "examples"

# (name, deck, variables, ranks); short runs, a dump every few steps
CASES = [
    ("poiseuille 2D walls", EX / "poiseuille/in.poiseuille", {"N": 10, "tend": 0.5, "dtsample": 0.1}, (1, 2)),
    ("couette 2D walls", EX / "couette/in.couette", {"N": 10, "tend": 0.5, "dtsample": 0.1}, (1, 2)),
    ("poiseuille 3D walls", EX / "poiseuille3d/in.poiseuille3d", {"N": 8, "tend": 0.2, "dtsample": 0.05}, (1, 2)),
    ("dam break, free surface, artificial viscosity", EX / "dambreak/in.dambreak", {"N": 12, "tend": 0.3}, (1, 2)),
    ("periodic box 2D", TOP / "bench/in.speed.sphgrid", {"n": 32, "dim": 2, "steps": 200}, (1, 2)),
    ("periodic box 3D", TOP / "bench/in.speed.sphgrid", {"n": 12, "dim": 3, "steps": 100}, (1, 2)),
    ("hydrostatic column, summation density", EX / "stability/in.column",
     {"density": "summation", "nsteps": 200}, (1, 2)),
    ("lattice, one particle of larger h, sound waves", EX / "stability/in.lattice",
     {"n": 16, "hbig": 1.3, "mach": 0.05, "nsteps": 200, "dumpfile": "no"}, (1, 2)),
]
EVERY = 20
DUMP = ("dump cmp_dump all custom {every} cmp.dump id x y z vx vy vz fx fy fz d_rho d_p\n"
        "dump_modify cmp_dump sort id format float %.17g\n")


def with_dump(deck):
    """The deck with the comparison dump defined before its last run."""
    lines = deck.read_text().splitlines(keepends=True)
    runs = [k for k, line in enumerate(lines) if line.split()[:1] == ["run"]]
    if not runs:
        sys.exit(f"identical: no run command in {deck}")
    return "".join(lines[:runs[-1]] + [DUMP.format(every=EVERY)] + lines[runs[-1]:])


def run_case(deck, variables, np_, plugin, workdir):
    workdir.mkdir(parents=True, exist_ok=True)
    copy = workdir / deck.name
    copy.write_text(with_dump(deck))
    run_lmp(copy, {**variables, "plugin": plugin}, np_=np_, cwd=workdir)
    return workdir / "cmp.dump"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--other", required=True, help="the plugin to compare with (e.g. a build of the old commit)")
    ap.add_argument("--plugin", default=str(TOP / "build/sphgridplugin.so"))
    ap.add_argument("--label", default="restructure", help="what is compared, for the report")
    args = ap.parse_args(argv)
    # (the decks run in folders of their own: a relative path would not be found there)
    args.plugin, args.other = (str(Path(p).resolve()) for p in (args.plugin, args.other))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, deck, variables, ranks in CASES:
            for np_ in ranks:
                a = run_case(deck, variables, np_, args.other, Path(tmp) / f"{len(rows)}a")
                b = run_case(deck, variables, np_, args.plugin, Path(tmp) / f"{len(rows)}b")
                frames = a.read_text().count("ITEM: TIMESTEP")
                same = filecmp.cmp(a, b, shallow=False)
                rows.append({"case": name, "deck": str(deck.relative_to(TOP)), "variables": variables,
                             "ranks": np_, "frames": frames, "identical": same})
                print(f"{'identical' if same else 'DIFFERENT'}: {name}, {np_} rank(s), {frames} frames",
                      flush=True)
    # the two plugins compared (their files, sha256 and, where their folder has its
    # compile_commands.json, ISA and flags), not build/'s, which may be neither
    builds = {"plugin": build_record(args.plugin), "other": build_record(args.other)}
    result = {"label": args.label, "plugin": args.plugin, "other": args.other, "builds": builds, "cases": rows}
    where = provenance()

    def named(b):
        how = f"built for {b['isa']} ({b['compiler_flags']})" if b["isa"] else "its build flags not recorded"
        return f"`{b['plugin']}` (sha256 {b['sha256'][:12]}, {how})"

    lines = [f"# Bit-for-bit comparison: {args.label}", "",
             f"Machine: {where['cpu_model']}; the tree at commit {where['commit']}.",
             f"Plugins: {named(builds['plugin'])} against {named(builds['other'])}.",
             f"Dumps of id, x, v, f, rho and p with %.17g every {EVERY} steps, compared byte for byte.", "",
             "| case | ranks | frames | identical |", "|---|---|---|---|"]
    lines += [f"| {r['case']} | {r['ranks']} | {r['frames']} | {'yes' if r['identical'] else 'NO'} |" for r in rows]
    save("identical", result, "\n".join(lines) + "\n")
    return 0 if all(r["identical"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
