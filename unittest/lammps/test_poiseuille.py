"""The main job, short: the channel-flow examples to t nu/L^2 = 0.1 on
SPHGRID_NP ranks, against the analytic series (python/sphgrid/analytic.py).
Bounds: the package's accuracy target for Wendland C2 with Adami walls, a
relative L2 error under 3 % at 20 particles across at every sampled time
(measured 0.15 % to 0.6 %), and 5 % at 10 across (measured up to ~2 %): a
broken viscous term, wall condition or time step gives tens of per cent."""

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
