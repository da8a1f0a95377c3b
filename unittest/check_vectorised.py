"""Check that every pair loop of pair sphgrid is vectorised.

GCC drops vectorisation silently: a pointer select, a short-circuit '&&'
or a masked gather in the loop body turns a pair loop scalar without a
warning (96 of 160 loop variants once, the summation density loop too).
Every pair loop runs through for_neighbors() in sphgrid_loops.cpp, whose
two inner loops (the windows and the gathered blocks) carry the marker
SPHGRID_VECTOR_LOOP. This script compiles sphgrid_loops.cpp with the build's
own command (compile_commands.json) and GCC's vectoriser report, and fails
if any instantiation of a marked loop was not vectorised.

GCC can also vectorise a loop at half width without a word: one 32-bit value
in a loop of 4 doubles (AVX2) made it pick vectors of 4 ints, 16 bytes, and run
the doubles two at a time. --min-bytes B fails any marked loop vectorised with
vectors narrower than B bytes. --march M compiles for the instruction set M in
place of the build's -march (the portable AVX2 build: x86-64-v3). A marker
SPHGRID_VECTOR_LOOP(scatter) is a loop whose j-sums need scatter stores, which
only AVX-512 has: for a target without AVX-512 it is not checked.

    python check_vectorised.py build/compile_commands.json src/USER-SPHGRID/sphgrid_loops.cpp
    python check_vectorised.py --march x86-64-v3 --min-bytes 32 build/compile_commands.json \
        src/USER-SPHGRID/sphgrid_loops.cpp
"""

import argparse
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile


def has_avx512(args, cwd):
    """Whether the compile command args target AVX-512 F (GCC's predefined macros)."""
    cmd = [args[0]] + [a for a in args[1:] if a.startswith(("-m", "-f", "-O", "-D", "-std"))] + ["-dM", "-E", "-x",
                                                                                              "c++", "/dev/null"]
    out = subprocess.run(cmd, cwd=cwd, check=True, capture_output=True, text=True).stdout
    return "__AVX512F__" in out


def main(commands_json, source, march=None, min_bytes=0):
    source = os.path.realpath(source)
    with open(commands_json) as f:
        entry = next((e for e in json.load(f) if os.path.realpath(e["file"]) == source), None)
    if entry is None:
        sys.exit(f"check_vectorised: {source} is not in {commands_json}")
    with open(source) as f:
        marked = [(n, "SPHGRID_VECTOR_LOOP(scatter)" in text) for n, text in enumerate(f, 1)
                  if "SPHGRID_VECTOR_LOOP" in text]
    if not marked:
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
            if a == "-MD" or (march and a.startswith("-march=")):
                continue
            kept.append(a)
        if march:
            kept.insert(1, f"-march={march}")
        scatter = has_avx512(kept, entry["directory"])
        report = os.path.join(tmp, "vec.txt")
        kept += ["-o", os.path.join(tmp, "pair.o"), f"-fopt-info-vec-all={report}"]
        subprocess.run(kept, cwd=entry["directory"], check=True)
        with open(report) as f:
            text = f.read()

    # GCC names the loop by its header line or the first line of its body
    failed = False
    target = f"-march={march}" if march else "the build's flags"
    for line, needs_scatter in marked:
        if needs_scatter and not scatter:
            print(f"check_vectorised: the loop at {source}:{line}: not checked for {target}: its j-sums need "
                  "AVX-512's scatter stores")
            continue
        here = re.escape(os.path.basename(source)) + rf":(?:{line}|{line + 1}):\d+: "
        widths = [int(b) for b in re.findall(here + r"optimized: loop vectorized using (\d+) byte vectors", text)]
        done = len(re.findall(here + r"optimized: loop vectorized", text))
        missed = len(re.findall(here + r"missed: couldn't vectorize loop", text))
        narrow = sum(1 for b in widths if b < min_bytes)
        print(f"check_vectorised: the loop at {source}:{line} ({target}): {done} instantiations vectorised, "
              f"{missed} not; vector bytes {sorted(set(widths))}" + (f", {narrow} narrower than {min_bytes}"
                                                                   if min_bytes else ""))
        if missed or not done:
            reasons = sorted(set(re.findall(here + r"missed: not vectorized: [^\n]*", text)))
            print("GCC's reasons:\n" + "\n".join(reasons[:20]))
            failed = True
        if narrow:
            failed = True
    if failed:
        sys.exit(1)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("commands_json")
    ap.add_argument("source")
    ap.add_argument("--march", default=None, help="compile for this -march instead of the build's")
    ap.add_argument("--min-bytes", type=int, default=0, help="the narrowest vectors a marked loop may use")
    a = ap.parse_args()
    main(a.commands_json, a.source, a.march, a.min_bytes)
