"""The main job, short: the channel-flow examples to t nu/L^2 = 0.1 on
SPHGRID_NP ranks, against the analytic series (python/sphgrid/analytic.py).
Bounds: the package's accuracy target for Wendland C2 with Adami walls, a
relative L2 error under 3 % at 20 particles across at every sampled time
(measured 0.15 % to 0.6 %), and 5 % at 10 across (measured up to ~2 %): a
broken viscous term, wall condition or time step gives tens of per cent."""

import numpy as np
import pytest

from conftest import NP
from sphgrid import validate


@pytest.mark.mpi
@pytest.mark.parametrize("flow,N,bound", [("poiseuille", 10, 0.05), ("poiseuille", 20, 0.03),
                                          ("couette", 20, 0.03), ("poiseuille3d", 10, 0.05)])
def test_channel_flow_error_bound(tmp_path, flow, N, bound):
    info, profile = validate.run_case(tmp_path, flow=flow, N=N, tend=0.1, np_=NP, timeout=600)
    errors = validate.profile_errors(profile, info["timestep"], flow)
    sampled = {round(e["t"], 6) for e in errors}
    assert {0.01, 0.02, 0.05, 0.1} <= sampled, sampled
    for e in errors:
        assert e["L2"] < bound, (e["t"], e["L2"])
    assert info["ranks"] == NP


def test_in_process_run_gathers_by_atom_id(tmp_path):
    """The deck run through LAMMPS's Python module in this process: the
    particles gathered by atom ID and binned across the channel give the same
    error as the deck's own fix ave/chunk profile (the same particles in the
    same bins, compared at the same bin centres). The file holds 6 significant
    digits (%g), so each bin velocity is rounded by at most 5e-6 u_max, and so
    is the L2 error (normalised by u_max)."""
    info, profile, particles = validate.run_in_process(tmp_path, N=10, tend=0.05)
    assert (np.diff(particles["id"]) > 0).all()
    errors = validate.profile_errors(profile, info["timestep"])
    end = [e for e in errors if e["label"] == "end"][0]
    t = info["steps"] * info["timestep"] * validate.PHYSICS["nu"] / validate.PHYSICS["L"] ** 2
    pe = validate.particle_errors(particles, t)
    assert abs(pe["L2"] - end["L2"]) <= 5e-6
    assert end["L2"] < 0.05


@pytest.mark.mpi
def test_in_process_run_under_mpirun(tmp_path):
    import subprocess, sys
    from conftest import MPIEXEC, child_env
    cmd = [sys.executable, "-m", "sphgrid.validate", "--engine", "python", "--N", "10", "--tend", "0.05",
           "--out", str(tmp_path)]
    if NP > 1:
        cmd = [MPIEXEC, "-np", str(NP), "--oversubscribe", "--allow-run-as-root"] + cmd
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300,
                       env=child_env())
    assert p.returncode == 0, p.stdout[-3000:]
    assert "particles gathered by atom ID at the end" in p.stdout
    assert f"on {NP} ranks" in p.stdout
