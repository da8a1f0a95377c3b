"""The wave flume deck (examples/flume/in.flume), coarse and short: it runs
on SPHGRID_NP ranks with the piston on fix sphgrid/move and the adaptive step,
the piston follows its ramped path, the water starts at rest in the
hydrostatic state (the gauges read the still-water level, less the column's
compression: d rho0 g d / (2 B gamma') ~ 0.5 % of d here, checked to 1 %),
and sphgrid-flume's analysis reads what it wrote."""

import math
import numpy as np
import pytest

from conftest import NP, PLUGIN, run_lmp
from sphgrid import flume, runner

DECK = runner.repo_root() / "examples" / "flume" / "in.flume"


@pytest.mark.mpi
def test_flume_deck_runs_and_gauges_read(tmp_path):
    r = run_lmp(DECK.read_text(), tmp_path, np_=NP, timeout=300,
                variables={"plugin": PLUGIN, "Nd": 8, "tend": 0.6, "lengths": 2.5, "sponge": 1.0})
    r.ok()
    t, xp, eta = flume.read_gauges(tmp_path / "flume.gauges")
    assert eta.shape[1] == 5 and len(t) > 20
    # the piston: x = A r(t) sin(w t), r = t / (2 T) on the ramp (A = S/2 = 1.075 cm, T = 1 s),
    # integrated by the trapezoidal rule: second order in dt, a few 1e-7 m here
    A, w = 0.5 * 0.0215, 2 * math.pi
    want = A * (t / 2.0) * np.sin(w * t)
    assert np.max(np.abs(xp - want)) < 1e-5
    # still water at the start; the first waves are small at 0.6 T
    d = 0.25
    assert abs(eta[0]).max() < 0.01 * d
    assert np.isfinite(eta).all()
