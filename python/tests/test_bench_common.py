"""bench/common.py without LAMMPS: what a benchmark takes from an lmp output
(on the real log of test_logs.py), the vector ISA it reads from compile
flags, the provenance every result records, and bench/summary.py's
"machine" column."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "bench"
REAL = (Path(__file__).parent / "data" / "log.speed_np2.lammps").read_text()


def load(name):
    sys.path.insert(0, str(BENCH))    # the benchmarks import common by name
    try:
        spec = importlib.util.spec_from_file_location(f"bench_{name}", BENCH / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod
    finally:
        sys.path.remove(str(BENCH))


common = load("common")


def test_parse_takes_the_last_run_and_the_first_set_up():
    r = common.parse(REAL)
    assert (r["loop"], r["procs"], r["steps"], r["atoms"]) == (2.6e-06, 2, 0, 576)    # the count run
    assert "pair" not in r and r["other"] == 0.0            # `run 0 post no` prints no timer table
    assert r["mem_mb_max"] == 6.849
    assert (r["windows"], r["in_windows"], r["lanes"], r["blocks"]) == (2.72, 0.69, 4, 1.31)
    assert r["pruned_lanes"] == 16 and "prunes" not in r    # the prunes of the last run only
    timed = common.parse(REAL[:REAL.index("Loop time of", REAL.index("Loop time of") + 1)])
    assert (timed["loop"], timed["steps"]) == (0.0111326, 40)
    assert (timed["pair"], timed["neigh"], timed["comm"], timed["modify"], timed["output"], timed["other"]) == (
        0.0040235, 0.0016049, 0.0050695, 0.00020796, 4.6657e-05, 0.0001802)
    assert (timed["neighbors"], timed["builds"], timed["prunes"], timed["list_builds"]) == (8420, 14, 2.0, 15.0)
    assert timed["imbalance"] == pytest.approx(289 / 288)
    assert common.thermo(REAL)[-1] == {"Step": 40.0, "c_pairs": 15672.0}
    with pytest.raises(RuntimeError, match="did not finish"):
        common.parse("ERROR: x\n")


@pytest.mark.parametrize("flags,cpu,isa", [
    (["-O3", "-march=native"], ["sse4_2", "avx", "avx2", "avx512f"], "avx512"),
    (["-O3", "-march=native"], ["sse4_2", "avx", "avx2"], "avx2"),
    (["-march=x86-64-v3"], ["avx512f"], "avx2"),
    (["-march=x86-64-v4"], [], "avx512"),
    (["-march=skylake-avx512"], [], "avx512"),
    (["-O2", "-mavx2"], [], "avx2"),
    (["-march=x86-64-v2"], [], "sse4.2"),
    (["-march=bonnell"], [], "unknown (-march=bonnell)"),
])
def test_isa_of_the_flags(flags, cpu, isa):
    assert common.isa_of(flags, cpu) == isa


def test_provenance_from_a_build(tmp_path):
    (tmp_path / "compile_commands.json").write_text(json.dumps([
        {"file": "/w/src/other.cpp", "command": "c++ -O0 -c /w/src/other.cpp"},
        {"file": "/w/src/USER-SPHGRID/pair_sphgrid.cpp",
         "command": "/usr/bin/c++ -DLAMMPS_SMALLBIG -I/x -O3 -DNDEBUG -fPIC -Wall -fno-math-errno -march=x86-64-v3 "
                    "-std=gnu++17 -o pair.o -c /w/src/USER-SPHGRID/pair_sphgrid.cpp"}]))
    p = common.provenance(tmp_path)
    assert set(p) == {"commit", "uncommitted_changes", "cpu_model", "cores", "isa", "compiler", "compiler_flags"}
    assert p["isa"] == "avx2"
    assert p["compiler_flags"] == "-O3 -DNDEBUG -fPIC -fno-math-errno -march=x86-64-v3 -std=gnu++17"
    assert p["cpu_model"] and p["cores"] >= 1
    assert p["commit"] is None or len(p["commit"]) == 40
    empty = common.provenance(tmp_path / "nothing")
    assert empty["isa"] is None and empty["compiler_flags"] is None


def test_summary_says_which_machine(monkeypatch, tmp_path):
    summary = load("summary")
    monkeypatch.setattr(summary.common, "RESULTS", tmp_path)
    (tmp_path / "old.json").write_text(json.dumps({"date": "2026-01-01"}))
    (tmp_path / "new.json").write_text(json.dumps({"date": "2026-01-02", "provenance": {
        "commit": "0123456789abcdef" * 2 + "01234567", "uncommitted_changes": False, "cpu_model": "Some CPU",
        "cores": 2, "isa": "avx2", "compiler": "c++ 12", "compiler_flags": "-O3 -march=native"}}))
    assert summary.machine("old") == summary.NOT_RECORDED == "not recorded"
    assert summary.machine("new") == "Some CPU, 2 cores, avx2, 0123456"
    assert summary.builds(["old", "new"]) == ["- new: c++ 12, `-O3 -march=native`"]
