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
    assert timed["cpu_use"] == 81.8 and "cpu_use" not in r     # `run 0 post no` prints no CPU use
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
    assert set(p) == {"commit", "uncommitted_changes", "cpu_model", "cpu_isa", "cores", "load_average", "isa",
                      "compiler", "compiler_flags"}
    assert p["isa"] == "avx2" and p["cpu_isa"] == common.cpu_isa()
    assert len(p["load_average"]) == 3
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


BUILDS = {"AVX2": {"plugin": "/b/v3/sphgridplugin.so", "march": "x86-64-v3", "isa": "avx2",
                   "compiler_flags": "-march=x86-64-v3 -O3"},
          "AVX-512": common.NOT_AVAILABLE,
          "native": {"plugin": "/b/sphgridplugin.so", "march": None, "isa": "avx2", "compiler_flags": "-O3 -march=native"}}


def comparison_row(n, sph, avx2, native):
    """A row of common.against_sph(): loop times per step (Pair: 0.9 of them)."""
    def ours(t):
        return {"loop_per_step": t, "pair_per_step": 0.9 * t, "ratio_loop": sph / t, "ratio_pair": sph / t}
    row = {"case": n, "N": n, "atoms": 10 * n, "sph": {"loop_per_step": sph, "pair_per_step": 0.9 * sph},
           "ours": {"AVX2": ours(avx2), "AVX-512": common.NOT_AVAILABLE, "native": ours(native)}}
    row["sphgrid"] = row["ours"]["native"]
    row["ratio_loop"] = row["sphgrid"]["ratio_loop"]
    return row


def test_the_tables_of_a_comparison_name_every_build():
    md = "\n".join(common.against_sph_tables([comparison_row(4, 2e-3, 1e-3, 0.8e-3)], BUILDS))
    assert ("| particles | ours, AVX2 (x86-64-v3) | ours, AVX-512 | ours, native (avx2) | SPH package | "
            "speed-up AVX2 | speed-up AVX-512 | speed-up native |") in md
    assert "| 40 | 1.000 | not available | 0.800 | 2.000 | 2.00 | not available | 2.50 |" in md
    assert md.count("| 40 |") == 2        # the loop and the Pair table
    lines = common.machine_lines(BUILDS, (1.5, 1.0, 1.0))
    assert any("AVX-512: not available" in line for line in lines)
    assert any("load average 1.50 at the start" in line for line in lines)


def test_the_cpu_time_is_the_loop_time_times_the_cpu_use():
    row = comparison_row(4, 2e-3, 1e-3, 0.8e-3)
    row["steps"] = 10
    row["sph"].update(samples=[0.02, 0.04, 0.03], cpu_use=[100.0, 50.0, 50.0])
    row["ours"]["AVX2"].update(samples=[0.01, 0.02, 0.02], cpu_use=[100.0, 50.0, 60.0])
    row["ours"]["native"].update(samples=[0.01], cpu_use=[None])      # a run without the CPU use line
    common.cpu_time(row)
    assert row["sph"]["cpu_per_step"] == pytest.approx(0.002)         # median of 0.02, 0.02, 0.015 over 10 steps
    assert row["ours"]["AVX2"]["cpu_per_step"] == pytest.approx(0.001)
    assert row["ours"]["AVX2"]["ratio_cpu"] == pytest.approx(2.0)
    assert "cpu_per_step" not in row["ours"]["native"]
    md = "\n".join(common.against_sph_tables([row], BUILDS))
    assert "The CPU time of the loop" in md
    assert "| 40 | 1.000 | not available | n/a | 2.000 | 2.00 | not available | n/a |" in md


def test_a_rebuilt_plugin_is_noticed(tmp_path):
    so = tmp_path / "sphgridplugin.so"
    so.write_bytes(b"one")
    builds = {"native": common.build_record(so), "AVX-512": common.NOT_AVAILABLE}
    assert common.builds_changed(builds) == []
    so.write_bytes(b"two")
    assert common.builds_changed(builds) == ["native"]


def test_summary_gives_the_speed_up_of_every_build(monkeypatch, tmp_path):
    summary = load("summary")
    rows = [comparison_row(40, 2e-3, 1e-3, 0.8e-3), comparison_row(80, 3e-3, 2e-3, 2e-3)]
    assert summary.per_build({"rows": rows}) == (
        " (native build; per build, loop time: AVX2 1.50x to 2.00x, AVX-512 not available, native 1.50x to 2.50x)")
    for r in rows:
        for o in (r["ours"]["AVX2"], r["ours"]["native"]):
            o["ratio_cpu"] = 1.25
    assert "AVX2 1.50x to 2.00x (CPU time 1.25x to 1.25x)" in summary.per_build({"rows": rows})
    assert summary.per_build({"rows": [{"ratio_loop": 2.0}]}) == ""     # a result of one build
    monkeypatch.setattr(summary.common, "RESULTS", tmp_path)
    (tmp_path / "new.json").write_text(json.dumps({"date": "2026-01-02", "provenance": {
        "compiler": "c++ 12", "compiler_flags": "-O3 -march=native", "builds": BUILDS}}))
    assert summary.builds(["new"]) == ["- new (AVX2): compiler not recorded, `-march=x86-64-v3 -O3`",
                                       "- new (native): compiler not recorded, `-O3 -march=native`"]


def test_a_baseline_build_is_a_column_but_not_a_target(tmp_path):
    so = tmp_path / "old.so"
    so.write_bytes(b"old build")
    builds = common.add_baselines(dict(BUILDS), [f"AVX2 at abc1234={so}"])
    assert list(builds)[-1] == "AVX2 at abc1234" and builds["AVX2 at abc1234"]["baseline"]
    assert builds["AVX2 at abc1234"]["sha256"] == common._sha256(so)
    with pytest.raises(SystemExit, match="give LABEL=PATH"):
        common.add_baselines({}, [str(so)])
    with pytest.raises(SystemExit, match="give LABEL=PATH"):
        common.add_baselines({}, [f"old={tmp_path / 'missing.so'}"])
    # the old build is the slowest here, and neither the target nor the per-build line counts it
    row = comparison_row(40, 2e-3, 1e-3, 0.8e-3)
    row["ours"]["AVX2 at abc1234"] = {"loop_per_step": 1.6e-3, "pair_per_step": 1.6e-3, "ratio_loop": 1.25,
                                      "ratio_pair": 1.25}
    md = "\n".join(common.against_sph_tables([row], builds))
    assert "| ours, AVX2 at abc1234 |" in md and "speed-up AVX2 at abc1234" in md
    assert any("AVX2 at abc1234: `" in line and "its ISA and flags not recorded" in line
               for line in common.machine_lines(builds, (1.0, 1.0, 1.0)))
    summary = load("summary")
    result = {"rows": [row], "provenance": {"builds": builds}}
    assert summary.slowest_build(result) == (2.0, "AVX2")
    assert "abc1234" not in summary.per_build(result)
