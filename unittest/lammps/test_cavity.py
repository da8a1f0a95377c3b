"""The lid-driven cavity decks (examples/cavity), short and coarse.

The deck at Re = 100 on 20 x 20 particles to t = 15 L/U (8700 steps, a few
seconds), compared with Ghia, Ghia & Shin (1982) by sphgrid-cavity's own
analysis (the Shepard average on the centrelines, averaged over the dumps of
the last 5 L/U). Measured: RMS error 0.056 U over the 30 points off the walls
(0.011 U at N = 50), the smallest u on x = L/2 -0.186 U against the table's
-0.211 U, the kinetic energy steady from t ~ 8 L/U. Bounds: RMS 0.08 U and
the smallest u within 0.05 U. What they exclude: a lid that does not drive
(u = v = 0) errs by 0.31 U RMS, the flow of Re = 400 or 1000 in place of 100
(a viscosity 4 or 10 times too small) by 0.11 or 0.19 U; the noise of one
dump at N = 20 is 0.037 U RMS, of the mean of six ~0.015 U.
"""

import numpy as np
import pytest

from conftest import NP, PLUGIN, read_dump, run_lmp
from sphgrid import cavity, runner
from sphgrid.particles import read_dumps

DECKS = runner.repo_root() / "examples" / "cavity"


def test_cavity_deck_against_ghia_coarse(tmp_path):
    N = 20
    r = run_lmp((DECKS / "in.cavity").read_text(), tmp_path, np_=NP, timeout=600,
                variables={"plugin": PLUGIN, "N": N, "Re": 100, "tend": 15})
    r.ok()
    s = read_dump(tmp_path / "cavity.final.dump")
    nwall = 4
    lid = s["type"] == 3
    # the lid: the whole top wall, corners included, in place at U (nothing integrates it)
    assert lid.sum() == (N + 2 * nwall) * nwall
    assert np.all(s["vx"][lid] == 1.0) and np.all(s["vy"][lid] == 0.0)
    dx = 1.0 / N
    ix, iy = s["x"][lid] / dx - 0.5, s["y"][lid] / dx - 0.5
    assert np.abs(ix - np.round(ix)).max() < 1e-9 and np.abs(iy - np.round(iy)).max() < 1e-9
    assert np.all(s["y"][lid] > 1.0)
    walls = s["type"] == 2
    assert np.all(s["vx"][walls] == 0.0) and np.all(s["vy"][walls] == 0.0)
    res = cavity.analyse((tmp_path / "log.lammps").read_text(), tmp_path / "cavity.dump", tavg=5.0,
                         ke_path=tmp_path / "cavity.ke")
    assert res["t_end"] == pytest.approx(15.0, abs=0.05) and res["dumps_averaged"] == 6
    assert res["error"]["rms"] < 0.08, res["error"]
    assert abs(res["u_min"]["sph"] - res["u_min"]["ghia"]) < 0.05, res["u_min"]
    assert res["spacing"]["outside"] == 0 and res["spacing"]["particles"] == N * N


def test_cavity_deck_takes_the_optional_terms(tmp_path):
    """'none' (or 0) leaves a keyword out of the pair_style line; a model puts it in with its value."""
    base = {"plugin": PLUGIN, "N": 10, "tend": 0.02, "dumpdt": 0}

    def pair_line(folder, **variables):
        r = run_lmp((DECKS / "in.cavity").read_text(), tmp_path / folder, variables={**base, **variables}).ok()
        lines = [" ".join(l.split()) for l in (tmp_path / folder / "log.lammps").read_text().splitlines()
                 if l.startswith("pair_style      sphgrid wendland/c2 density")]
        return r, lines[-1]

    _, line = pair_line("off")
    assert line.startswith("pair_style sphgrid wendland/c2 density continuity artificial 0.0 0.0 wall"), line
    r, line = pair_line("on", diffusion="antuono", delta=0.1, shifting="sun", A=2.0)
    assert "diffusion antuono 0.1 shifting sun 2.0 surface yes wall walls adami noslip" in line, line
    assert "cavity-params:" in r.out
    _, line = pair_line("transport", transport=10, correct="no", density="summation")
    assert "density summation artificial 0.0 0.0 transport 10 correct no wall walls adami noslip" in line, line


@pytest.mark.parametrize("hdx", [2.0, 2.5, 3.0])
def test_cavity_corner_whose_support_touches_the_walls_passes_the_thickness_check(tmp_path, hdx):
    """The fluid and the walls share a lattice, so with a support kappa h = 2 hdx dx of a whole
    number of spacings the corner particle (L - dx/2, L - dx/2) has two wall particles exactly
    on the edge of its support (W = 0 up to round-off); the direction of those two touches is
    the diagonal, along which they lie only kappa h / sqrt(2) deep. At hdx 2.5 the wall
    thickness check took that for a wall ending short of the support and stopped the run
    (walls of ceil(kappa hdx) + 1 = 6 layers: thick enough). It now skips a particle whose
    wall colour is below 1e-6, and the deck's walls pass at every hdx."""
    r = run_lmp((DECKS / "in.cavity").read_text(), tmp_path, timeout=120,
                variables={"plugin": PLUGIN, "N": 20, "hdx": hdx, "tend": 0.002, "dumpdt": 0})
    r.ok()
    assert "thinner than the support" not in r.out


def test_cavity_sph_package_deck(tmp_path):
    """LAMMPS's SPH package on the same scene, short (its long runs leak fluid through the top
    corners, README): it runs a quarter L/U, its lid moves at U through the periodic x (the
    LAMMPS example's way: 0.25 L in x, to round-off, mod the box), and the lid drives the fluid
    (the kinetic energy grows from 0; the deck at rest would keep it 0)."""
    N = 20
    r = run_lmp((DECKS / "in.cavity.sph").read_text(), tmp_path, timeout=300,
                variables={"N": N, "Re": 100, "tend": 0.25, "dumpdt": 0.25})
    r.ok()
    snaps = read_dumps(tmp_path / "cavity_sph.dump")
    assert len(snaps) == 2
    end = read_dumps(tmp_path / "cavity_sph.final.dump")[-1]
    start = snaps[0]
    lid = end["type"] == 3
    assert np.all(np.abs(end["vx"][lid] - 1.0) < 1e-12)
    # x = x0 + U t, x0 on the lattice (i + 1/2) dx; the periodic box is a whole number of spacings
    dx = 1.0 / N
    f = (end["x"][lid] - end["time"]) / dx - 0.5
    assert np.abs(f - np.round(f)).max() < 1e-6
    assert end["time"] == pytest.approx(0.25, abs=0.01)
    e = np.loadtxt(tmp_path / "cavity_sph.ke", comments="#", ndmin=2)
    assert e[0, 2] == 0.0 and e[-1, 2] > 1e-3
    assert (start["type"] == 1).all()
