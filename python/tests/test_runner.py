"""sphgrid.runner without LAMMPS: the command line it builds, and how it runs
a command (exit code, output, log file, time bound, peak memory) on small
Python children standing in for lmp."""

import resource
import sys
import time

import pytest

from sphgrid import runner


def test_command_line():
    cmd = runner.command("in.deck", {"N": 20, "kernel": "wendland/c2", "tend": 1.0}, lmp="/x/lmp",
                         log="p.log", screen="none")
    assert cmd == ["/x/lmp", "-in", "in.deck", "-log", "p.log", "-screen", "none", "-nocite",
                   "-var", "N", "20", "-var", "kernel", "wendland/c2", "-var", "tend", "1.0"]
    cmd = runner.command("in.deck", {}, lmp="lmp", np_=2, mpiexec="mpiexec", bind="core", nice=10, nocite=False)
    assert cmd == ["nice", "-n", "10", "mpiexec", "-np", "2", "--allow-run-as-root", "--oversubscribe",
                   "--bind-to", "core", "lmp", "-in", "in.deck", "-log", "none"]
    assert runner.command("d", None, lmp="lmp", wrapper=["perf", "stat"])[:3] == ["perf", "stat", "lmp"]
    assert runner.arguments({"a": 1}, log="l") == ["-log", "l", "-nocite", "-var", "a", "1"]


def test_tools_refuse_without_lmp(monkeypatch, tmp_path):
    monkeypatch.setattr(runner, "repo_root", lambda: tmp_path)     # no build/sphgrid.env there
    for k in runner.ENV_KEYS:
        monkeypatch.delenv(k, raising=False)
    with pytest.raises(RuntimeError, match="no lmp/plugin found"):
        runner.tools()
    with pytest.raises(RuntimeError, match="no lmp/plugin found"):
        runner.command("in.deck")
    monkeypatch.setenv("SPHGRID_LMP", "/x/lmp")
    assert runner.tools(plugin=False) == ("/x/lmp", None)
    with pytest.raises(RuntimeError):
        runner.tools()


def test_env_file_and_overrides(monkeypatch, tmp_path):
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "sphgrid.env").write_text("SPHGRID_LMP=/a/lmp\nSPHGRID_PLUGIN=/a/p.so\nOTHER=x=y\n")
    monkeypatch.setattr(runner, "repo_root", lambda: tmp_path)
    for k in runner.ENV_KEYS:
        monkeypatch.delenv(k, raising=False)
    assert runner.read_env() == {"SPHGRID_LMP": "/a/lmp", "SPHGRID_PLUGIN": "/a/p.so", "OTHER": "x=y"}
    monkeypatch.setenv("SPHGRID_PLUGIN", "/b/p.so")
    assert runner.tools() == ("/a/lmp", "/b/p.so")


def test_child_env_drops_mpi_singleton_variables(monkeypatch):
    monkeypatch.setenv("OMPI_COMM_WORLD_SIZE", "1")
    monkeypatch.setenv("PMIX_RANK", "0")
    monkeypatch.setenv("OMPI_ALLOW_RUN_AS_ROOT", "1")
    e = runner.child_env({"OMP_NUM_THREADS": "1"})
    assert "OMPI_COMM_WORLD_SIZE" not in e and "PMIX_RANK" not in e
    assert e["OMPI_ALLOW_RUN_AS_ROOT"] == "1" and e["OMP_NUM_THREADS"] == "1"


def py(code):
    return [sys.executable, "-c", code]


def test_execute_output_exit_code_log_and_env(tmp_path):
    (tmp_path / "run.log").write_text("stale")
    code = ("import os, sys; print('out', os.environ['OMP_NUM_THREADS'], os.environ['X']); "
            "print('err', file=sys.stderr); open('run.log', 'w').write('log text'); sys.exit(3)")
    r = runner.execute(py(code), tmp_path, env={"X": "y"}, log="run.log")
    assert r.rc == 3 and not r.timed_out
    assert "out 1 y" in r.output and "err" in r.output
    assert r.log == "log text" and r.wall_time > 0 and r.max_rss > 0
    with pytest.raises(RuntimeError, match=r"failed \(exit 3\):\nlog text"):
        r.check("the child")
    r = runner.execute(py("pass"), tmp_path, log="run.log")
    assert r.check() is r and r.log == ""        # the stale log of the earlier run is gone


def test_time_bound_kills_the_process_group(tmp_path):
    # the child starts a grandchild that would hold the output open for a minute
    code = "import subprocess, time; subprocess.Popen(['sleep', '60']); print('started', flush=True); time.sleep(60)"
    r = runner.execute(py(code), tmp_path, timeout=1.0)
    assert r.timed_out and r.rc < 0 and r.wall_time < 30 and "started" in r.output
    with pytest.raises(RuntimeError, match="timed out"):
        r.check()


def test_started_runs_go_on_together(tmp_path):
    t0 = time.time()
    runs = [runner.start(py("import time; time.sleep(2); print('done')"), tmp_path) for _ in range(2)]
    results = [r.finish() for r in runs]
    assert all(r.rc == 0 and "done" in r.output and r.wall_time >= 2.0 for r in results)
    assert time.time() - t0 < 3.5      # side by side (one after the other: 4 s)


def test_peak_memory(tmp_path):
    # Linux counts in a child's peak the memory of this process up to the child's exec, so
    # the child allocates well beyond this process's own peak
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0
    size = int(own) + 200 * 2**20
    big = runner.execute(py(f"b = bytearray({size}); b[::4096] = b'x' * len(b[::4096])"), tmp_path).max_rss
    assert big > size
