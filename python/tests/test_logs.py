"""sphgrid.logs: the reader of LAMMPS's logs, on a real log (data/log.speed_np2.lammps:
`mpirun -np 2 lmp -in bench/in.speed.sphgrid -var n 24 -var steps 40 -var vel 10 -var count yes
-var skin 0.1` on commit 1721501, two runs: 40 steps, then `run 0` counting the pairs) and on
synthetic ones (a WARNING inside a thermo table, an ERROR, nan rows, no run)."""

from pathlib import Path

import numpy as np
import pytest

from sphgrid import logs

REAL = (Path(__file__).parent / "data" / "log.speed_np2.lammps").read_text()


def test_thermo_of_every_run():
    runs = logs.thermo_runs(REAL)
    assert [list(t) for t in runs] == [["Step", "Temp", "E_pair", "E_mol", "TotEng", "Press"], ["Step", "c_pairs"]]
    np.testing.assert_array_equal(runs[0]["Step"], [0, 40])
    assert runs[0]["Press"][1] == 1454.7894 and runs[1]["c_pairs"][0] == 15672
    rows = logs.thermo_rows(REAL)
    assert len(rows) == 3 and rows[-1] == {"Step": 40.0, "c_pairs": 15672.0}


def test_loop_times_and_the_last_run():
    assert logs.loop_times(REAL) == [{"loop_time": 0.0111326, "ranks": 2, "steps": 40, "atoms": 576},
                                     {"loop_time": 2.6e-06, "ranks": 2, "steps": 0, "atoms": 576}]
    assert logs.last_summary(REAL).startswith("Loop time of 2.6e-06")
    assert logs.last_summary("ERROR: no run\n") == ""


def test_timer_memory_neighbours_nlocal_of_the_first_run():
    first = REAL[REAL.index("Loop time of"):]
    timer = logs.timer_breakdown(first)
    assert timer["pair"] == {"min": 0.0039954, "avg": 0.0040235, "max": 0.0040516}
    assert timer["output"]["avg"] == 4.6657e-05
    assert timer["other"] == {"min": None, "avg": 0.0001802, "max": None}
    assert set(timer) == {"pair", "neigh", "comm", "output", "modify", "other"}
    assert logs.memory_mb(REAL) == [(6.849, 6.849, 6.849)] * 2
    assert logs.neighbor_totals(first) == {"neighbors": 8420, "ave_neighs": 14.618056, "builds": 14, "dangerous": 0}
    assert logs.nlocal(first) == {"ave": 288.0, "max": 289.0, "min": 287.0}
    # the count run prints no statistics: nothing is taken from another run
    assert logs.timer_breakdown(logs.last_summary(REAL)) == {} and logs.nlocal(logs.last_summary(REAL)) is None


def test_pair_statistics():
    assert logs.pair_statistics(REAL) == {
        "candidates": 14.0, "in_windows": 0.69, "windows": 2.72, "lanes": 4, "blocks": 1.31,
        "prune_margin": 2.5e-05, "pruned_candidates": 14.0, "pruned_windows": 2.72, "pruned_blocks": 1.31,
        "pruned_lanes": 16, "unpruned_lanes": 16, "prunes": 2.0, "list_builds": 15.0, "prune_steps": 40}
    assert logs.pair_statistics("Loop time of 1 on 1 procs for 1 steps with 1 atoms\n") == {}


def test_timesteps_and_printed_values():
    assert logs.timesteps(REAL) == [2.0e-5]
    text = "stability-params: deck=channel N=20 umax=1e-06 start=rest\nother: a=1\n"
    assert logs.printed_values(text, "stability-params:") == {"deck": "channel", "N": 20.0, "umax": 1e-6,
                                                              "start": "rest"}


SYNTHETIC = """WARNING: fix sphgrid: time step 0.005 exceeds the viscous limit (src/USER-SPHGRID/fix_sphgrid.cpp:291)
   Step          Time          v_kef
         0   0      1.0
WARNING: something in the middle of a run (src/thermo.cpp:12)
        10   0.1    -nan
        20   0.2    inf
Loop time of 0.5 on 1 procs for 20 steps with 9 atoms
WARNING: fix sphgrid: time step 0.005 exceeds the viscous limit (src/USER-SPHGRID/fix_sphgrid.cpp:291)
   Step          Time          v_kef
         0   0      1.0
ERROR on proc 0: fix sphgrid: at step 5 the density (src/USER-SPHGRID/fix_sphgrid.cpp:541)
Last command: run 100
"""


def test_synthetic_log_with_messages_and_nan():
    runs = logs.thermo_runs(SYNTHETIC)
    assert len(runs) == 2
    np.testing.assert_array_equal(runs[0]["Step"], [0, 10, 20])        # the WARNING row is skipped
    assert np.isnan(runs[0]["v_kef"][1]) and np.isinf(runs[0]["v_kef"][2])
    np.testing.assert_array_equal(runs[1]["Step"], [0])               # a run stopped by an ERROR
    assert logs.messages(SYNTHETIC, "WARNING") == [
        "WARNING: fix sphgrid: time step 0.005 exceeds the viscous limit",
        "WARNING: something in the middle of a run"]
    assert logs.messages(SYNTHETIC, "ERROR") == ["ERROR on proc 0: fix sphgrid: at step 5 the density"]
    assert logs.loop_times(SYNTHETIC) == [{"loop_time": 0.5, "ranks": 1, "steps": 20, "atoms": 9}]


def test_header_without_rows_and_no_log():
    runs = logs.thermo_runs("   Step  Temp\nERROR: x\n")
    assert len(runs) == 1 and len(runs[0]["Step"]) == 0 and runs[0]["Temp"].shape == (0,)
    assert logs.thermo_runs("") == [] and logs.loop_times("") == [] and logs.memory_mb("") == []
    assert logs.neighbor_totals("") == {} and logs.timesteps("") == []


@pytest.mark.parametrize("line,stripped", [
    ("ERROR: Illegal pair_style command (src/USER-SPHGRID/pair_sphgrid.cpp:123)", "ERROR: Illegal pair_style command"),
    ("ERROR: Lost atoms: original 240 current 230 (src/thermo.cpp:512)  ", "ERROR: Lost atoms: original 240 current 230"),
    ("WARNING: no location here (really)", "WARNING: no location here (really)"),
])
def test_strip_location(line, stripped):
    assert logs.strip_location(line) == stripped
