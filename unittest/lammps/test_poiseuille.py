"""The main job, short: the Poiseuille example to t nu/L^2 = 0.1 on
SPHGRID_NP ranks, against the analytic series (python/sphgrid/analytic.py).
Bound: the package's stated accuracy target for Wendland C2 with Adami walls,
relative L2 error under 3 % at 20 particles across at every sampled time
(measured about 0.4 %, see the closing notes); 10 across must stay under 5 %
(measured ~1.5 %): a broken viscous term, wall or time step lands at tens of
per cent."""

import pytest

from conftest import NP
from sphgrid import validate


@pytest.mark.mpi
@pytest.mark.parametrize("N,bound", [(10, 0.05), (20, 0.03)])
def test_poiseuille_error_bound(tmp_path, N, bound):
    info, profile = validate.run_poiseuille(tmp_path, N=N, tend=0.1, np_=NP, timeout=600)
    errors = validate.profile_errors(profile, info["timestep"], **validate.DEFAULTS)
    sampled = {round(e["t"], 6) for e in errors}
    assert {0.01, 0.02, 0.05, 0.1} <= sampled, sampled
    for e in errors:
        assert e["L2"] < bound, (e["t"], e["L2"])
    assert info["ranks"] == NP
