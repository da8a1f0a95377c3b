"""The RHEO deck of the dam break (examples/dambreak/in.dambreak.rheo, LAMMPS's RHEO
package on the scene of in.dambreak), coarse and short (N = 8 particles across the
column, to t sqrt(g/H) = 1, T = t sqrt(2 g / a) = 2, a few seconds): it runs without a
lost atom and writes in.dambreak's front file, which sphgrid-dambreak reads, and what
that file says obeys the physics of the collapse:

- the front starts at Z = x_front / a = 1 and never runs ahead of Ritter's shallow-water
  front, Z = 1 + 2T (the dam-break wave on a dry bed moves at 2 sqrt(g H), which in
  Martin & Moyce's variables is dZ/dT = 2 for H = 2a), plus the half spacing by which
  the deck's front leads the outermost particle's centre;
- kinetic plus gravitational energy never exceeds its start value: the RHEO deck starts
  from rho0 everywhere, uncompressed, so the compression under gravity can only take
  energy from it (and viscosity too); the bound allows the round-off of the sums;
- by T = 2 the front has moved by at least a column width (Martin & Moyce: Z = 2.29 at
  T = 2.00), and the study's errors come out finite on the experiment's first points.

The same deck with the RHEO example's summation density (-var rhosum yes -var damp 0)
throws the column apart in this scene (README): its energy rises fivefold at once,
which the energy check catches."""

import numpy as np
import pytest

from conftest import run_lmp
from sphgrid import dambreak as db
from sphgrid import runner

DECK = runner.repo_root() / "examples" / "dambreak" / "in.dambreak.rheo"
N, TEND = 8, 1.0


def run_deck(tmp_path, **variables):
    r = run_lmp(DECK.read_text(), tmp_path, timeout=300, variables={"N": N, "tend": TEND, **variables})
    return r


def test_rheo_deck_collapses_the_column_within_the_physical_bounds(tmp_path):
    run_deck(tmp_path).ok()
    fr = db.read_front(tmp_path / "dambreak-rheo.front")
    half = 0.5 / N    # half a spacing over a
    # (the file has a row every 20 steps: the last is within 20 steps of the end)
    assert fr["Z"][0] == pytest.approx(1.0) and 2.0 * TEND - 0.01 <= fr["T"][-1] <= 2.0 * TEND
    assert np.all(fr["Z"] <= 1.0 + 2.0 * fr["T"] + half)
    assert np.max(fr["E"]) <= 1.0 + 1e-6
    assert fr["Z"][-1] >= 2.0
    res = db.analyse_run(tmp_path, "rheo", db.experiments())
    assert res["martin_moyce"]["points"] == 3 and np.isfinite(res["martin_moyce"]["rms"])
    assert res["steps"] > 0 and res["atoms"] > 2 * N * N    # the column's 2 N^2 and the walls


def test_rheo_summation_density_fails_the_energy_bound_here(tmp_path):
    r = run_deck(tmp_path, rhosum="yes", damp=0.0, tend=0.1)
    r.ok()
    fr = db.read_front(tmp_path / "dambreak-rheo.front")
    assert np.max(fr["E"]) > 2.0
