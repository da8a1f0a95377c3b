"""The flume's theory and analysis (sphgrid.flume) against exact results:
the dispersion relation's root, the wave-maker transfer function's shallow and
deep-water limits (Dean & Dalrymple 1991: H/S -> kd and -> 2), and the fit
recovering a synthetic wave train exactly."""

import math

import numpy as np
import pytest

from sphgrid import flume


@pytest.mark.parametrize("T,d", [(1.0, 0.25), (2.0, 0.5), (0.5, 1.0), (8.0, 0.1)])
def test_wavenumber_solves_the_dispersion_relation(T, d):
    w = 2 * math.pi / T
    k = flume.wavenumber(w, d)
    assert w ** 2 == pytest.approx(9.81 * k * math.tanh(k * d), rel=1e-13)


def test_wavenumber_limits():
    # deep water: w^2 = g k; shallow water: w = k sqrt(g d) (to O((kd)^2))
    assert flume.wavenumber(2 * math.pi / 0.5, 10.0) == pytest.approx((2 * math.pi / 0.5) ** 2 / 9.81, rel=1e-12)
    w, d = 2 * math.pi / 60.0, 0.5
    k = flume.wavenumber(w, d)
    assert k == pytest.approx(w / math.sqrt(9.81 * d), rel=(k * d) ** 2)


def test_biesel_limits():
    assert flume.biesel(20.0) == pytest.approx(2.0, rel=1e-12)
    kd = 1e-3
    assert flume.biesel(kd) == pytest.approx(kd, rel=1e-5)
    # the deck's case: kd = 1.2047, H/S = 1.16 (hand evaluation of the formula)
    kd = 1.2047432
    assert flume.biesel(kd) == pytest.approx(2 * (math.cosh(2 * kd) - 1) / (math.sinh(2 * kd) + 2 * kd))
    assert 1.15 < flume.biesel(kd) < 1.17


def test_analyse_recovers_a_synthetic_wave_train(tmp_path):
    d, T, S = 0.25, 1.0, 0.02
    w = 2 * math.pi / T
    k = flume.wavenumber(w, d)
    L = 2 * math.pi / k
    H = flume.biesel(k * d) * S
    xg = [(0.25 + 0.25 * q) * L for q in range(1, 6)]
    t = np.linspace(0, 10, 2001)
    cols = [t, 0.5 * S * np.sin(w * t)]
    # a second harmonic and an offset as the SPH gauges have: the fit must ignore both
    cols += [0.5 * H * np.cos(w * t - k * x) + 0.1 * H * np.cos(2 * (w * t - k * x)) - 1e-3 for x in xg]
    np.savetxt(tmp_path / "g.txt", np.column_stack(cols), header="t x eta")
    log = (f"flume-params: d={d} T={T} S={S} kd={k * d} L={L} Lf=4 xs=2 dx=0.01 c0=15 "
           f"gauges={','.join(f'{x:.12g}' for x in xg)}\n")
    r = flume.analyse(log, tmp_path / "g.txt")
    assert r["S_measured"] == pytest.approx(S, rel=1e-9)
    for g in r["gauges"]:
        assert abs(g["H_error"]) < 1e-9
    assert abs(r["L_error"]) < 1e-9


def test_analyse_separates_the_generated_height_from_the_loss(tmp_path):
    # a wave train whose height falls as H0 exp(-mu x) along the gauges: the
    # fit of ln H recovers H0 (the transfer function's height) and mu exactly,
    # while the gauges' own errors grow with x
    d, T, S, mu = 0.25, 1.0, 0.02, 0.02
    w = 2 * math.pi / T
    k = flume.wavenumber(w, d)
    L = 2 * math.pi / k
    H0 = flume.biesel(k * d) * S * 0.99
    xg = [(0.25 + 0.25 * q) * L for q in range(1, 6)]
    t = np.linspace(0, 10, 2001)
    cols = [t, 0.5 * S * np.sin(w * t)]
    cols += [0.5 * H0 * math.exp(-mu * x) * np.cos(w * t - k * x) for x in xg]
    np.savetxt(tmp_path / "g.txt", np.column_stack(cols), header="t x eta")
    log = (f"flume-params: d={d} T={T} S={S} kd={k * d} L={L} Lf=4 xs=2 dx=0.01 c0=15 "
           f"gauges={','.join(f'{x:.12g}' for x in xg)}\n")
    r = flume.analyse(log, tmp_path / "g.txt")
    assert r["H0_error"] == pytest.approx(-0.01, abs=1e-9)
    assert r["mu"] == pytest.approx(mu, rel=1e-7)
    assert r["loss_per_wavelength"] == pytest.approx(1 - math.exp(-mu * L), rel=1e-7)
    errors = [g["H_error"] for g in r["gauges"]]
    assert all(b < a for a, b in zip(errors, errors[1:]))
