"""Check that every pair loop of pair sphgrid is vectorised.

GCC drops vectorisation silently: a pointer select, a short-circuit '&&'
or a masked gather in the loop body turns a pair loop scalar without a
warning (96 of 160 loop variants once, the summation density loop too).
Every pair loop runs through for_neighbors() in sphgrid_loops.cpp, whose
two inner loops (the windows and the gathered blocks) carry the marker
SPHGRID_VECTOR_LOOP. This script compiles sphgrid_loops.cpp with the build's
own command (compile_commands.json) and GCC's vectoriser report, and fails
if any instantiation of a marked loop was not vectorised.

    python check_vectorised.py build/compile_commands.json src/USER-SPHGRID/sphgrid_loops.cpp
"""

import json
import os
import re
import shlex
import subprocess
import sys
import tempfile


def main(commands_json, source):
    source = os.path.realpath(source)
    with open(commands_json) as f:
        entry = next((e for e in json.load(f) if os.path.realpath(e["file"]) == source), None)
    if entry is None:
        sys.exit(f"check_vectorised: {source} is not in {commands_json}")
    with open(source) as f:
        lines = [n for n, text in enumerate(f, 1) if "SPHGRID_VECTOR_LOOP" in text]
    if not lines:
        sys.exit(f"check_vectorised: no SPHGRID_VECTOR_LOOP marker in {source}")

    args = shlex.split(entry["command"]) if "command" in entry else list(entry["arguments"])
    with tempfile.TemporaryDirectory() as tmp:
        kept, skip = [], False
        for a in args:
            if skip:
                skip = False
                continue
            if a in ("-o", "-MF", "-MT"):
                skip = True
                continue
            if a == "-MD":
                continue
            kept.append(a)
        report = os.path.join(tmp, "vec.txt")
        kept += ["-o", os.path.join(tmp, "pair.o"), f"-fopt-info-vec-all={report}"]
        subprocess.run(kept, cwd=entry["directory"], check=True)
        with open(report) as f:
            text = f.read()

    # GCC names the loop by its header line or the first line of its body
    failed = False
    for line in lines:
        here = re.escape(os.path.basename(source)) + rf":(?:{line}|{line + 1}):\d+: "
        done = len(re.findall(here + r"optimized: loop vectorized", text))
        missed = len(re.findall(here + r"missed: couldn't vectorize loop", text))
        print(f"check_vectorised: the loop at {source}:{line}: {done} instantiations vectorised, {missed} not")
        if missed or not done:
            reasons = sorted(set(re.findall(here + r"missed: not vectorized: [^\n]*", text)))
            print("GCC's reasons:\n" + "\n".join(reasons[:20]))
            failed = True
    if failed:
        sys.exit(1)

if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
