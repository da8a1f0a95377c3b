"""The hydrostatic tank deck (examples/hydrostatic), short and coarse: 10
particles over the depth, to t = 2 sqrt(H/g) (a second of CPU), the averages
over the last sqrt(H/g) (the deck's window dump, 21 snapshots), analysed by
sphgrid-hydrostatic's own functions against p_exact, the weight of the water
above each particle (python/sphgrid/hydrostatic.py derives it).

- The start is the hydrostatic state: each particle has the Tait density of
  p_exact = rho0 g s (s its depth on the square lattice: with m = rho0 dx^2
  the mass coordinate), and with the default start compressed its row sits at
  y(s) = int_s^H rho0 / rho ds'. pair sphgrid's pressure of the first dump must
  equal the tool's p_exact of the dump's positions to round-off (1e-9 rho0 g H:
  the inversion's floating point error is ~1e-15 relative), the rows their
  y(s) to 1e-9 H.
- The water stays at rest: the only energy the start holds beyond the
  hydrostatic state's is the elastic energy of its compression,
  int p^2 / (2 rho0 c0^2) dV = (g H / (3 c0^2)) rho0 g W H^2 / 2, 1/300 of the
  potential energy at c0 = 10 sqrt(g H); with the walls holding, the kinetic
  energy can only take part of it (measured: 1e-7 to 2e-5 of the potential
  energy). The bound is a tenth of it, 3.3e-4: a floor that lets the water
  through, or pushes it off, releases potential energy at once and exceeds it
  within the run. Particles move by a small fraction of a spacing (measured
  0.08 dx at most, 0.13 dx with molteni): bound 0.25 dx; the free surface (the
  start's top row) by 0.01 dx: bound 0.25 dx.
- The pressure. What is left of the start's acoustic oscillation bounds the
  error at an instant: its elastic energy, at most twice the largest kinetic
  energy E_k (over rho0 g W H^2 / 2), gives an RMS pressure of at most
  cfac sqrt(2 E_k) rho0 g H (cfac = c0 / sqrt(g H)); averaged over tavg, a mode
  of period T = 4 H / c0 (the slowest) keeps at most T / (pi tavg) of its
  amplitude, sqrt(2) times its RMS: B_ac = 2 cfac sqrt(E_k) T / (pi tavg)
  (with the window's E_k: 0.2 to 0.4 % of rho0 g H here). On top of it the
  systematic offset the discrete column settles at:
  p = p_exact (rho / rho_n)^2 / (1 - eps) (the tool's docstring), eps the
  square lattice's error of the kernel gradient's moment, computed here for
  the run's h (:func:`lattice_eps`, Wendland C2: 0.0008 at the deck's
  h = 2 dx, 0.0026 at h = 1.5 dx); rho_n = rho with the compressed start, so
  the offset is eps s / H, at most 0.08 % (0.26 %); rho_n = rho0 with start
  lattice, so it is 2 (g H / c0^2) (s / H)^2 + eps s / H, 2.1 % at the floor. The tests check the
  deep particles' window mean against the mean of that offset within B_ac, and
  their window RMS against the offset's RMS plus B_ac (measured: the mean
  0.2 to 0.6 B_ac off, the RMS at 0.55 to 0.9 of its bound; the lattice
  start's mean offset, 1.1 %, is 2.7 B_ac).
- h = 1.5 dx (BASE) for all but the last test: the bounds and figures above
  are those of h = 1.5 dx, the deck's default until it became 2 dx (the
  README, "Where the error sits"). At N = 10, h = 2 dx has a support of
  4 dx = 0.4 H: the kinetic energy is ten times larger (1.1e-5 against
  1.7e-6), B_ac 0.0075, and the lattice start's offset only 1.4 B_ac; the two
  particles of the top row next to the side walls settle into the corners
  by 0.245 dx (molteni 0.29 dx), at the 0.25 dx bound of every particle.
  test_the_deck_default_h_2dx runs the deck's default h with the bounds that
  hold there (the displacements of the deep particles).
"""

import math

import numpy as np
import pytest

from conftest import NP, PLUGIN, run_lmp
from sphgrid import hydrostatic, runner
from sphgrid.particles import read_dumps

DECK = runner.repo_root() / "examples" / "hydrostatic" / "in.hydrostatic"
BASE = {"N": 10, "hdx": 1.5, "tend": 2.0, "dumpdt": 1.0, "tavg": 1.0, "windt": 0.05}   # hdx None: the deck's


def lattice_eps(hdx, n=12):
    """eps = 1 - sum_j (y_j - y_i) dW_ij/dy_i dx^2 over the square lattice of spacing dx (j != i)
    for Wendland C2 in 2D, W = 7 / (4 pi h^2) (1 - q/2)^4 (2 q + 1), q = r / h, support 2 h (the
    integral's moment is 1): 0.0026 at h = 1.5 dx, 0.0008 at h = 2 dx."""
    k = np.arange(-n, n + 1, dtype=float)
    x, y = (a.ravel() for a in np.meshgrid(k, k))
    r = np.hypot(x, y)
    x, y, r = x[r > 0], y[r > 0], r[r > 0]
    q = r / hdx
    dwdq = np.where(q < 2.0, 7.0 / (4.0 * math.pi * hdx ** 2) * (-5.0 * q) * (1.0 - q / 2.0) ** 3, 0.0)
    return 1.0 - np.sum(y * dwdq / hdx * (-y) / r)   # y = y_j - y_i, dW_ij/dy_i = W'(q) / h (y_i - y_j) / r


def run(tmp_path, np_=1, **variables):
    variables = {k: v for k, v in {**BASE, **variables}.items() if v is not None}
    r = run_lmp(DECK.read_text(), tmp_path, np_=np_, timeout=300, variables={"plugin": PLUGIN, **variables})
    r.ok()
    text = (tmp_path / "log.lammps").read_text()
    return text, hydrostatic.analyse(text, tmp_path / "hydrostatic.dump", tmp_path / "hydrostatic.ke",
                                     tavg=BASE["tavg"], win_path=tmp_path / "hydrostatic.win.dump")


def predicted_offset(r, start):
    """The offset (p - p_exact) / (rho0 g H) the discrete column settles at, for each deep row's
    depth s / H: eps s (compressed), 2 (g H / c0^2) s^2 + eps s (lattice)."""
    p = r["params"]
    s = np.array([q["depth"] for q in r["row_profile"] if q["depth"] * p["H"] > r["depth_min"]])
    e = p["g"] * p["H"] / p["c0"] ** 2
    assert p["kernel"] == "wendland/c2"
    return lattice_eps(p["hdx"]) * s + (2.0 * e * s * s if start == "lattice" else 0.0)


def acoustic_bound(r):
    p = r["params"]
    cfac = p["c0"] / math.sqrt(p["g"] * p["H"])
    period = 4.0 / cfac                                    # 4 H / c0 in sqrt(H/g)
    return 2.0 * cfac * math.sqrt(r["ke"]["Ek_window_max"]) * period / (math.pi * BASE["tavg"])


def check_pressure(r, start="compressed"):
    """The deep particles' window-averaged error against p_exact: its mean within B_ac of the
    predicted offset's mean, its RMS below the offset's RMS plus B_ac (the module docstring)."""
    pred, bac = predicted_offset(r, start), acoustic_bound(r)
    deep = r["pressure_avg"]["deep"]
    assert abs(deep["mean"] - pred.mean()) < bac, (deep, pred.mean(), bac)
    assert deep["rms"] < math.sqrt(np.mean(pred ** 2)) + bac, (deep, bac)
    return pred, bac


def check_rest(r):
    assert r["ke"]["Ek_max"] < 3.3e-4
    assert r["displacement"]["max"] < 0.25
    assert abs(r["surface"]["change_dx"]) < 0.25
    assert r["t_end"] == pytest.approx(BASE["tend"], abs=0.05)
    assert r["dumps_averaged"] >= 15 and r["window_source"] == "snapshots of the window dump"


@pytest.mark.mpi
def test_tank_starts_hydrostatic_and_stays_at_rest(tmp_path):
    text, r = run(tmp_path, np_=NP)
    p = r["params"]
    assert r["start"] == "compressed"
    start = read_dumps(tmp_path / "hydrostatic.dump")[0]
    assert start["time"] == 0.0
    H, dx, rho0, g = p["H"], p["dx"], p["rho0"], p["g"]
    pw = hydrostatic.weight_pressure(start["y"], p["mass"], p["W"], dx, g)
    assert np.abs(start["d_p"] - pw).max() < 1e-9 * rho0 * g * H
    # the rows at y(s), s = H - (k + 1/2) dx
    a, k = rho0 * g / p["B"], 1.0 - 1.0 / p["gamma"]
    s = H - (np.arange(p["N"]) + 0.5) * dx
    rows = np.unique(np.round(start["y"], 9))
    assert np.abs(rows - np.sort(((1 + a * H) ** k - (1 + a * s) ** k) / (a * k))).max() < 1e-9 * H
    assert r["surface"]["history"][0][1] == pytest.approx(r["surface"]["column_height"], abs=1e-4)
    elastic = g * H / (3.0 * p["c0"] ** 2)                    # over rho0 g W H^2 / 2
    assert elastic == pytest.approx(1.0 / 300.0, rel=1e-6)
    assert r["ke"]["Ek_max"] < 0.1 * elastic
    check_rest(r)
    check_pressure(r)


def test_lattice_start_settles_high(tmp_path):
    """-var start lattice: the densities of the compressed column on the square lattice. The
    start's pressure is p_exact as well, but the column settles 2 (g H / c0^2) (s/H)^2 of
    rho0 g H above it (measured at N = 40 to 20 sqrt(H/g): +0.87 % mean, +2.2 % at the floor)."""
    text, r = run(tmp_path, start="lattice")
    p = r["params"]
    start = read_dumps(tmp_path / "hydrostatic.dump")[0]
    dx = p["dx"]
    assert np.abs((start["y"] / dx - 0.5) - np.round(start["y"] / dx - 0.5)).max() < 1e-9
    pw = hydrostatic.weight_pressure(start["y"], p["mass"], p["W"], dx, p["g"])
    assert np.abs(start["d_p"] - pw).max() < 1e-9 * p["rho0"] * p["g"] * p["H"]
    check_rest(r)
    pred, bac = check_pressure(r, "lattice")
    assert pred.mean() > 2.0 * bac                             # the offset is resolved, not noise


def test_periodic_layer(tmp_path):
    """-var periodic yes: no side walls, the same rest and pressure."""
    text, r = run(tmp_path, periodic="yes")
    assert r["periodic"] and "\nboundary p f p\n" in text
    check_rest(r)
    check_pressure(r)


@pytest.mark.parametrize("terms", [{"diffusion": "fourtakas", "delta": 0.1},
                                   {"diffusion": "antuono", "delta": 0.1, "H": 0.25},
                                   {"shifting": "sun", "A": 1.0},
                                   {"diffusion": "fourtakas", "delta": 0.1, "shifting": "sun", "A": 4.0}])
def test_tank_with_the_optional_terms(tmp_path, terms):
    """The terms of issue #17 on the same tank: it stays at rest within the same bounds, the
    pressure too. antuono's tank is 0.25 m deep (dx = 0.025 m, the spacing of N = 40 in the
    1 m tank; the figures are those of the 1 m tank, the scene has no other length): at
    dx >= 0.07 m its gradient is dropped (test_antuono_is_not_molteni_at_dx_0_1_m)."""
    text, r = run(tmp_path, **terms)
    kw = " ".join(f"{k} {v}" for k, v in terms.items() if k != "H").replace("delta ", "").replace("A ", "")
    line = [l for l in text.splitlines() if l.startswith("pair_style      sphgrid wendland/c2 artificial")][-1]
    assert " ".join(line.split()).find(kw) >= 0, line
    check_rest(r)
    check_pressure(r)


def test_molteni_lowers_the_pressure_at_the_floor(tmp_path):
    """diffusion molteni: G = 0, so where the kernel is cut, at the free surface and at the
    floor (the walls take no part in the diffusion), the term acts on the hydrostatic density
    gradient itself: the row next to the floor loses density (measured -3.1 % of rho0 g H at
    t = 2 here, -10 % at N = 40 by t = 20, examples/hydrostatic/README.md)."""
    text, r = run(tmp_path, diffusion="molteni", delta=0.1)
    check_rest(r)
    assert r["pressure_avg"]["floor"]["mean"] < -0.01


# (was a strict xfail: with one mass for all particles the volume column is
# 1 / rho, and the det L^-1 threshold was tested on sums scaled by 1/m, so
# that at m = rho0 dx^2 > ~5 kg/m every particle fell back to molteni)
def test_antuono_is_not_molteni_at_dx_0_1_m(tmp_path):
    _, r_a = run(tmp_path / "antuono", diffusion="antuono", delta=0.1, tend=0.5, tavg=0.25, dumpdt=0.1)
    _, r_m = run(tmp_path / "molteni", diffusion="molteni", delta=0.1, tend=0.5, tavg=0.25, dumpdt=0.1)
    assert (tmp_path / "antuono" / "hydrostatic.ke").read_text() != (tmp_path / "molteni" / "hydrostatic.ke").read_text()


def test_the_deck_default_h_2dx(tmp_path):
    """The deck's default h = 2 dx (examples/hydrostatic/README.md: at N = 40 the lattice does
    not rearrange, and the largest error is below 0.5 % with the terms on): the start is
    p_exact to round-off, eps is 0.0008, the kinetic energy below a tenth of the start's
    elastic energy and the pressure within the bounds of check_pressure (measured: the mean
    0.33 B_ac off, the RMS at 0.54 of its bound). The particles deeper than the support move
    by a small fraction of a spacing (measured 0.03 dx): bound 0.25 dx; the two top corner
    particles, within the support of the surface, settle into the corners by 0.245 dx here
    (0.21 to 0.31 dx at N = 40 to t = 20 sqrt(H/g), README's table) and are not bounded."""
    text, r = run(tmp_path, hdx=None)
    p = r["params"]
    assert p["hdx"] == 2.0 and lattice_eps(p["hdx"]) == pytest.approx(0.0008, abs=5e-5)
    dumps = read_dumps(tmp_path / "hydrostatic.dump")
    start, last = dumps[0], dumps[-1]
    pw = hydrostatic.weight_pressure(start["y"], p["mass"], p["W"], p["dx"], p["g"])
    assert np.abs(start["d_p"] - pw).max() < 1e-9 * p["rho0"] * p["g"] * p["H"]
    assert r["ke"]["Ek_max"] < 0.1 * p["g"] * p["H"] / (3.0 * p["c0"] ** 2)
    assert abs(r["surface"]["change_dx"]) < 0.25
    deep = pw / (p["rho0"] * p["g"]) > r["depth_min"]
    disp = hydrostatic.displacements(start["x"], start["y"], last["x"], last["y"]) / p["dx"]
    assert deep.sum() == 6 * 20 and disp[deep].max() < 0.25
    check_pressure(r)
