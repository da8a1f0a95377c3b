"""sphgrid.runner and sphgrid.logs on real lmp runs: the command line they
build runs (on SPHGRID_NP ranks), the log they read says what the run did,
a run past its time bound is killed, and an ERROR is read back without its
source location."""

import numpy as np
import pytest

from conftest import LMP, MPIEXEC, NP, PLUGIN, lattice_deck
from sphgrid import logs, runner


@pytest.mark.mpi
def test_run_and_read_its_log(tmp_path):
    (tmp_path / "in.deck").write_text(lattice_deck(n=8) + "timestep 1.0e-5\nthermo 10\nrun ${steps}\n")
    r = runner.run("in.deck", {"steps": 20}, tmp_path, lmp=LMP, mpiexec=MPIEXEC, np_=NP, log="log.lammps",
                   screen="none", timeout=300)
    assert r.rc == 0 and not r.timed_out, r.output[-3000:]
    assert "-var" in r.command and "steps" in r.command and r.log.startswith("LAMMPS")
    assert r.wall_time > 0 and r.max_rss > 0
    runs = logs.thermo_runs(r.log)
    assert len(runs) == 1
    np.testing.assert_array_equal(runs[0]["Step"], [0, 10, 20])
    (loop,) = logs.loop_times(r.log)
    assert (loop["ranks"], loop["steps"], loop["atoms"]) == (NP, 20, 64) and loop["loop_time"] > 0
    tail = logs.last_summary(r.log)
    timer = logs.timer_breakdown(tail)
    assert {"pair", "neigh", "comm", "modify", "output", "other"} <= set(timer)
    assert timer["pair"]["min"] <= timer["pair"]["avg"] <= timer["pair"]["max"]
    assert len(logs.memory_mb(r.log)) == 1
    nb = logs.neighbor_totals(tail)
    assert nb["neighbors"] > 0 and nb["builds"] >= 0 and nb["dangerous"] == 0
    # (LAMMPS prints the Nlocal average with 6 significant digits: 21.3333 on 3 ranks)
    assert logs.nlocal(tail)["ave"] * NP == pytest.approx(64, rel=1e-5)
    st = logs.pair_statistics(r.log)
    assert st["lanes"] in (2, 4, 8, 16) and st["windows"] > 0 and 0 < st["in_windows"] <= 1
    assert st["prune_steps"] == 20 and st["list_builds"] >= 1
    assert logs.timesteps(r.log) == [1.0e-5]
    assert logs.messages(r.log, "WARNING") == [] and logs.messages(r.log, "ERROR") == []


def test_error_read_without_its_location(tmp_path):
    (tmp_path / "in.deck").write_text(f"plugin load {PLUGIN}\npair_style sphgrid nokernel\n")
    r = runner.run("in.deck", None, tmp_path, lmp=LMP, timeout=60)
    assert r.rc != 0 and not r.timed_out
    errors = logs.messages(r.output, "ERROR")
    assert len(errors) == 1 and "sphgrid" in errors[0], r.output[-2000:]
    assert not errors[0].endswith(")") and ".cpp:" not in errors[0]


def test_time_bound_kills_the_run_and_its_children(tmp_path):
    (tmp_path / "in.deck").write_text("shell sleep 60\n")
    r = runner.run("in.deck", None, tmp_path, lmp=LMP, timeout=1.0)
    assert r.timed_out and r.rc < 0 and r.wall_time < 30
