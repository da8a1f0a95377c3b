"""Tests of sphgrid.analytic: limits, symmetry, boundary values, the term-count rule, and
agreement with independent solutions (method of images at short times, Crank-Nicolson).

Every tolerance is derived next to its assertion. EPS is the double-precision unit round-off.
"""

import math

import numpy as np
import pytest

from sphgrid import analytic as an

EPS = np.finfo(float).eps

# A deliberately non-unit channel so that the scalings L^2/nu, F L^2/nu are exercised.
L, NU, F, V0 = 2.0, 0.5, 3.0, 1.5
TV = an.viscous_time(L, NU)  # L^2 / nu = 8
UMAX = an.poiseuille_umax(L, NU, F)  # F L^2 / (8 nu) = 3
TOL = 1e-10
Y = np.linspace(0.0, L, 201)  # contains y = 0, L/2 and L exactly


def roundoff(flow, nterms):
    """Round-off allowance of a summed series, in units of its scale (u_max or V0).

    Term k is c_k sin(k pi x) e^{-k^2 s}. Rounding the argument k pi x costs up to
    ~k pi EPS in it, so ~|c_k| k pi EPS in the term; sin, exp, the products and the addition
    cost a few ulp of |c_k| more. Summed over the k used, with a factor 4 for "a few":
    4 EPS (1 + sum_k |c_k| (1 + pi k)), the 1 for the steady part. Poiseuille (c_k ~ k^-3)
    gives ~20 EPS whatever N; Couette (c_k = 2/(pi k)) grows like 8 N EPS.
    """
    n = int(np.max(nterms))
    if flow == "poiseuille":
        k = 2.0 * np.arange(n) + 1.0
        c = 32.0 / (math.pi ** 3 * k ** 3)
    else:
        k = np.arange(1, n + 1, dtype=float)
        c = 2.0 / (math.pi * k)
    return 4.0 * EPS * (1.0 + np.sum(c * (1.0 + math.pi * k)))


# ----------------------------------------------------------------------------- helpers


def test_helpers():
    assert TV == pytest.approx(L * L / NU, rel=EPS)
    assert UMAX == pytest.approx(F * L * L / (8 * NU), rel=EPS)
    ss = an.poiseuille_steady(Y, L, NU, F)
    # the parabola peaks at u_max at L/2 (exact up to a few ulp of the products)
    assert ss[100] == pytest.approx(UMAX, rel=4 * EPS)
    assert ss[0] == 0.0 and ss[-1] == 0.0
    assert np.array_equal(an.couette_steady(Y, L, V0), V0 * Y / L)


def test_input_validation():
    with pytest.raises(ValueError):
        an.poiseuille(-0.1, 1.0, L, NU, F)
    with pytest.raises(ValueError):
        an.couette(L * 1.01, 1.0, L, NU, V0)
    with pytest.raises(ValueError):
        an.poiseuille(0.5, -1.0, L, NU, F)
    with pytest.raises(ValueError):
        an.couette(0.5, 1.0, L, NU, V0, tol=0.0)
    with pytest.raises(ValueError):
        an.viscous_time(0.0, NU)


def test_broadcasting_matches_scalar_calls():
    y = np.array([0.0, 0.3, 1.0, 1.7, 2.0])[:, None]
    t = np.array([0.0, 0.01, 0.3, 5.0]) * TV
    up = an.poiseuille(y, t, L, NU, F)
    uc = an.couette(y, t, L, NU, V0)
    assert up.shape == uc.shape == (5, 4)
    for i in range(5):
        for j in range(4):
            # identical arithmetic per point, so identical results
            assert up[i, j] == an.poiseuille(y[i, 0], t[j], L, NU, F)
            assert uc[i, j] == an.couette(y[i, 0], t[j], L, NU, V0)
    assert np.ndim(an.poiseuille(0.5, 1.0, L, NU, F)) == 0


# ----------------------------------------------------------------------------- t = 0 limits


def test_poiseuille_t0_is_rest():
    # t = 0 returns the exact initial condition.
    assert np.array_equal(an.poiseuille(Y, 0.0, L, NU, F), np.zeros_like(Y))
    # Just after the start the series must cancel the parabola: the most terms are summed
    # here (sqrt(2/(pi^3 tol)) ~ 25 400). The exact u is then at most F t (u_t = F at t = 0,
    # and u <= F t by the maximum principle), so |u| <= F t + tol u_max + round-off.
    t = 1e-12 * TV  # exp(-(2N+1)^2 pi^2 1e-12) ~ 0.97 at N = 25 000: hardly any decay yet
    n = an.poiseuille_terms(t, L, NU, TOL)
    assert n > 20000
    u = an.poiseuille(Y, t, L, NU, F, tol=TOL)
    assert np.max(np.abs(u)) <= F * t + (TOL + roundoff("poiseuille", n)) * UMAX


def test_couette_t0_is_exact_initial_condition():
    u = an.couette(Y, 0.0, L, NU, V0)
    expected = np.where(Y == L, V0, 0.0)
    assert np.array_equal(u, expected)  # returned as such, not summed
    assert an.couette_terms(0.0, L, NU) == 0


# ----------------------------------------------------------------------------- steady limits


def test_steady_limits():
    t = 10.0 * TV
    # Transient bounded by the N = 0 tail bound: Poiseuille (40/pi^3) exp(-pi^2 10) u_max,
    # Couette (2/pi) exp(-s)/(1 - exp(-2 s)) V0 with s = 10 pi^2: ~1e-43, i.e. below
    # round-off. Allowance: tol (truncation) + that transient + a few ulp for the different
    # arithmetic of the steady formulas (4 x (1 - x) u_max against F/(2 nu) y (L - y)).
    p_transient = an.poiseuille_tail_bound(0, t, L, NU)
    c_transient = an.couette_tail_bound(0, t, L, NU)
    assert p_transient < 1e-40 and c_transient < 1e-40
    up = an.poiseuille(Y, t, L, NU, F, tol=TOL)
    uc = an.couette(Y, t, L, NU, V0, tol=TOL)
    assert np.max(np.abs(up - an.poiseuille_steady(Y, L, NU, F))) <= (
        TOL + p_transient + 8 * EPS) * UMAX
    assert np.max(np.abs(uc - an.couette_steady(Y, L, V0))) <= (
        TOL + c_transient + 8 * EPS) * V0
    # ... and it costs nothing: no term is summed.
    assert an.poiseuille_terms(t, L, NU, TOL) == 0 and an.couette_terms(t, L, NU, TOL) == 0


def test_poiseuille_slowest_mode():
    # At t = L^2/nu only the n = 0 mode is left: u(L/2) = u_max (1 - 32/pi^3 e^{-pi^2}).
    # The next mode is 32/(27 pi^3) e^{-9 pi^2} ~ 3e-40, below round-off; allowance tol +
    # a few ulp. The sign of this check is what the misprinted paper formula gets wrong.
    u = an.poiseuille(L / 2, TV, L, NU, F, tol=TOL)
    expected = UMAX * (1.0 - 32.0 / math.pi ** 3 * math.exp(-math.pi ** 2))
    assert abs(u - expected) <= (TOL + 8 * EPS) * UMAX


# ----------------------------------------------------------------------------- symmetry, walls


@pytest.mark.parametrize("tau", [1e-4, 0.003, 0.02, 0.1, 0.4, 1.5])
def test_poiseuille_symmetry_walls_and_bounds(tau):
    t = tau * TV
    u = an.poiseuille(Y, t, L, NU, F, tol=TOL)
    # Y is symmetric about L/2 up to the rounding of linspace, and the series is evaluated at
    # min(y, L - y): mirror points agree to a few ulp of u_max.
    assert np.max(np.abs(u - u[::-1])) <= 8 * EPS * UMAX
    assert u[0] == 0.0 and u[-1] == 0.0  # sin(0) = 0 and the parabola vanishes: exact
    # Maximum principle: 0 <= u <= u_steady (the transient decays monotonically from the
    # parabola), up to the truncation tol and round-off.
    n = an.poiseuille_terms(t, L, NU, TOL)
    slack = (TOL + roundoff("poiseuille", n)) * UMAX
    assert np.all(u >= -slack)
    assert np.all(u <= an.poiseuille_steady(Y, L, NU, F) + slack)


@pytest.mark.parametrize("tau", [1e-6, 1e-3, 0.05, 0.5, 3.0])
def test_couette_walls_and_bounds(tau):
    t = tau * TV
    u = an.couette(Y, t, L, NU, V0, tol=TOL)
    # At y = L the series is evaluated at L - y = 0 and at y = 0 at y = 0: sin(0) = 0, exact.
    assert u[-1] == V0 and u[0] == 0.0
    # Maximum principle: 0 <= u <= V0 y / L, up to truncation and round-off.
    n = an.couette_terms(t, L, NU, TOL)
    slack = (TOL + roundoff("couette", n)) * V0
    assert np.all(u >= -slack)
    assert np.all(u <= an.couette_steady(Y, L, V0) + slack)


# ----------------------------------------------------------------------------- transient time


def test_poiseuille_transient_below_1e3_after_070():
    """sph-facts.md: the transient is below 1e-3 u_max after t ~ 0.70 L^2/nu. Check it."""

    def transient(tau):
        u = an.poiseuille(Y, tau * TV, L, NU, F, tol=1e-14)
        return np.max(np.abs(u - an.poiseuille_steady(Y, L, NU, F))) / UMAX

    lo, hi = 0.5, 1.0
    assert transient(lo) > 1e-3 > transient(hi)
    for _ in range(40):  # bisection to 0.5 * 2^-40 ~ 5e-13 in tau
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if transient(mid) > 1e-3 else (lo, mid)
    crossing = 0.5 * (lo + hi)
    # Leading mode only (the max is at L/2, next mode ~e^{-9 pi^2 0.7} ~ 1e-27 smaller):
    # 32/pi^3 e^{-pi^2 tau} = 1e-3  ->  tau = ln(32e3/pi^3)/pi^2 = 0.70313...
    closed_form = math.log(32e3 / math.pi ** 3) / math.pi ** 2
    # The transient changes by d/dtau = pi^2 * 1e-3 per unit tau at the crossing, so an
    # error of (tol + round-off) ~ 1e-14 in u shifts the crossing by ~1e-12; plus bisection.
    assert abs(crossing - closed_form) <= 1e-10
    # "t ~ 0.70" is the two-digit rounding of 0.7031: within half a unit of the last digit.
    assert abs(crossing - 0.70) <= 0.005
    assert transient(0.69) > 1e-3 > transient(0.71)


# ----------------------------------------------------------------------------- number of terms


def test_number_of_terms_grows_as_tol_and_t_fall():
    taus = np.array([0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.01, 0.1, 0.3, 1.0, 3.0, 30.0])
    ts = taus * TV
    for terms in (an.poiseuille_terms, an.couette_terms):
        prev = None
        for tol in (1e-4, 1e-7, 1e-10, 1e-13):
            n = terms(ts, L, NU, tol)
            assert n.shape == ts.shape and n.dtype.kind == "i"
            assert n[0] == 0  # t = 0: the exact initial condition, nothing summed
            assert np.all(np.diff(n[1:]) <= 0)  # fewer terms at later times
            assert n[1] > n[5] > n[-2]  # ... strictly over decades of t
            assert n[-1] == 0  # steady: no term at all
            if prev is not None:
                assert np.all(n >= prev) and np.any(n[1:] > prev[1:])  # more for smaller tol
            prev = n
    # Poiseuille as t -> 0+: exactly the algebraic bound 2/(pi^3 N^2) <= tol.
    assert an.poiseuille_terms(1e-15 * TV, L, NU, 1e-10) == math.ceil(
        math.sqrt(2.0 / (math.pi ** 3 * 1e-10)))


@pytest.mark.parametrize("tau", [1e-9, 1e-6, 1e-3, 0.02, 0.2, 0.9])
@pytest.mark.parametrize("tol", [1e-4, 1e-8, 1e-11])
def test_term_count_is_minimal_and_bound_holds(tau, tol):
    t = tau * TV
    y = np.linspace(0.0, L, 21)
    ref_tol = tol / 100
    for flow, terms, bound, func, scale, arg in (
        ("poiseuille", an.poiseuille_terms, an.poiseuille_tail_bound, an.poiseuille, UMAX, F),
        ("couette", an.couette_terms, an.couette_tail_bound, an.couette, V0, V0),
    ):
        n = terms(t, L, NU, tol)
        assert bound(n, t, L, NU) <= tol
        if n > 0:
            assert bound(n - 1, t, L, NU) > tol  # the smallest count passing the bound
        # The real truncation error, measured against an evaluation with tol/100, is within
        # the bound, plus the reference's own tol/100 and the round-off of both sums.
        ref_n = terms(t, L, NU, ref_tol)
        err = np.max(np.abs(func(y, t, L, NU, arg, tol=tol) - func(y, t, L, NU, arg, tol=ref_tol)))
        assert err <= (tol + ref_tol + 2 * roundoff(flow, ref_n)) * scale


# ----------------------------------------------------------------------------- method of images


def _i2erfc(z):
    """Second repeated integral of erfc: ((1 + 2 z^2) erfc z - 2 z e^{-z^2}/sqrt(pi)) / 4."""
    return ((1 + 2 * z * z) * math.erfc(z) - 2 * z * math.exp(-z * z) / math.sqrt(math.pi)) / 4


def _images(y, t, single_wall, signs):
    """Sum of single-wall (semi-infinite) solutions over the images of both walls, K = 30."""
    out = np.zeros_like(y)
    for m in range(30):
        for dist, sign in signs(m, y):
            out += sign * np.array([single_wall(d / (2 * math.sqrt(NU * t))) for d in dist])
    return out


@pytest.mark.parametrize("tau", [1e-7, 1e-4, 1e-3, 0.01, 0.05])
def test_short_times_against_method_of_images(tau):
    """Independent exact solutions built from the semi-infinite (Stokes) problems.

    Couette: u/V0 = sum_m [erfc((2mL + L - y)/2 sqrt(nu t)) - erfc(((2m+2)L - (L - y))/...)].
    Poiseuille: u = F t - v, v solving the heat equation with v = F t on both walls:
    v/(F t) = sum_m (-1)^m 4 [i2erfc((mL + y)/...) + i2erfc(((m+1)L - y)/...)].
    With m < 30 the first omitted image is erfc(>= 60 L / (2 sqrt(0.05) L)) = 0 in floating
    point. math.erfc is accurate to a few ulp.
    """
    t = tau * TV
    eta = L - Y
    uc = V0 * _images(Y, t, math.erfc,
                      lambda m, y: ((2 * m * L + eta, 1.0), ((2 * m + 2) * L - eta, -1.0)))
    v = _images(Y, t, lambda z: 4 * _i2erfc(z),
                lambda m, y: ((m * L + y, (-1.0) ** m), ((m + 1) * L - y, (-1.0) ** m)))
    up = F * t * (1.0 - v)
    # Allowance: truncation tol + series round-off + ~60 image terms of O(1) at a few ulp.
    nc = an.couette_terms(t, L, NU, TOL)
    npo = an.poiseuille_terms(t, L, NU, TOL)
    assert np.max(np.abs(an.couette(Y, t, L, NU, V0, tol=TOL) - uc)) <= (
        TOL + roundoff("couette", nc) + 240 * EPS) * V0
    assert np.max(np.abs(an.poiseuille(Y, t, L, NU, F, tol=TOL) - up)) <= (
        TOL + roundoff("poiseuille", npo)) * UMAX + 240 * EPS * F * t


# ----------------------------------------------------------------------------- tridiagonal solver


def test_solve_tridiagonal_against_dense():
    rng = np.random.default_rng(1)
    n = 50
    lower, upper = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    diag = 2.5 + rng.uniform(0, 1, n)  # strictly diagonally dominant: no pivoting needed
    a = np.diag(diag) + np.diag(lower[1:], -1) + np.diag(upper[:-1], 1)
    rhs = rng.uniform(-1, 1, (n, 3))
    x = an.solve_tridiagonal(lower, diag, upper, rhs)
    # Both solvers are backward stable; cond(a) <= (max|d| + 2)/(min|d| - 2) ~ 11 for this
    # dominance, so the solutions agree to ~cond * n * EPS.
    assert np.max(np.abs(x - np.linalg.solve(a, rhs))) <= 11 * n * EPS * np.max(np.abs(x))
    assert np.allclose(an.solve_tridiagonal(lower, diag, upper, rhs[:, 0]), x[:, 0],
                       rtol=0, atol=4 * EPS * np.max(np.abs(x)))


# ----------------------------------------------------------------------------- Crank-Nicolson

NY = 40  # coarse grid; the fine grid has 2 NY intervals. Default nt = ny (dt = dy in L^2/nu)


def _cn_errors(flow, tau, startup_steps=2):
    """Crank-Nicolson errors (max norm, relative to the flow's scale u_max or V0).

    Returns e1 and e2 on NY and 2 NY intervals (all nodes), and at the coarse nodes shared by
    both grids: e2c (fine error), est (the a posteriori Richardson estimate |u_2h - u_h|/3 of
    the fine error, from the two CN runs alone) and e_rich (error of the Richardson-
    extrapolated CN value (4 u_h - u_2h)/3, which is fourth order).
    """
    t = tau * TV
    if flow == "poiseuille":
        exact = lambda y: an.poiseuille(y, t, L, NU, F, tol=1e-14)
        args, scale = (F, 0.0), UMAX
    else:
        exact = lambda y: an.couette(y, t, L, NU, V0, tol=1e-14)
        args, scale = (0.0, V0), V0
    y1, u1 = an.diffusion_fd(L, NU, t, NY, *args, startup_steps=startup_steps)
    y2, u2 = an.diffusion_fd(L, NU, t, 2 * NY, *args, startup_steps=startup_steps)
    assert np.allclose(y2[::2], y1, rtol=0, atol=4 * EPS * L)
    ex1 = exact(y1)
    e1 = np.max(np.abs(u1 - ex1)) / scale
    e2 = np.max(np.abs(u2 - exact(y2))) / scale
    e2c = np.max(np.abs(u2[::2] - ex1)) / scale
    est = np.max(np.abs(u2[::2] - u1)) / 3 / scale
    e_rich = np.max(np.abs((4 * u2[::2] - u1) / 3 - ex1)) / scale
    return e1, e2, e2c, est, e_rich


@pytest.mark.parametrize("flow", ["poiseuille", "couette"])
@pytest.mark.parametrize("tau", [0.01, 0.05, 0.2])
def test_against_crank_nicolson(flow, tau):
    e1, e2, e2c, est, e_rich = _cn_errors(flow, tau)
    # The error expansion is e = C h^2 (1 + O(h^2)) in h = dy/delta, delta the thinnest length
    # of the solution: the wall layer sqrt(nu t) at early times, at most L/pi (slowest mode).
    # The nt default keeps nu dt/L^2 = dy/L, so the dt^2 terms scale like the dy^2 ones.
    # Coarse grid: h1 = 0.25 at tau = 0.01, 0.11 at 0.05, 0.08 at 0.2.
    delta = min(math.sqrt(NU * tau * TV), L / math.pi)
    h1 = (L / NY) / delta
    # 1) Falls by 4 when dy and dt halve: e1/e2 = 4 (1 + O(h1^2)); allow the O(h1^2) term
    #    with a unit coefficient (6 % at tau = 0.01, under 2 % later).
    assert abs(e1 / e2 - 4.0) <= 4.0 * h1 ** 2
    # 2) Small: the series agrees with the extrapolated, fourth-order CN value to within
    #    O(h^2) of the fine-grid error (bound h1^2 e2c; e_rich is 1e-6 .. 1e-9 here). Since
    #    |e2c - est| <= e_rich, the analytic error also equals the a posteriori CN estimate,
    #    which uses no analytic input, to within that margin.
    assert e_rich <= h1 ** 2 * e2c
    assert abs(e2c - est) <= h1 ** 2 * e2c
    # ... and the fine reference resolves these flows ten times better than the SPH
    # acceptance level it is meant for (Chrono::FSI test in sph-facts.md: 5e-3 of max v).
    assert e2 <= 5e-4


def test_crank_nicolson_without_startup_rings_for_couette():
    """Why diffusion_fd starts with backward-Euler half steps (Rannacher smoothing).

    With nt = ny the mesh ratio r = nu dt/dy^2 = tau ny grows with ny, and the top grid mode
    (excited by the step at y = L) has the CN amplification (1 - 2r)/(1 + 2r) ~ -(1 - 1/r):
    after nt steps it keeps exp(-nt/r) = exp(-1/tau) of its amplitude, independently of ny, so
    pure CN stops converging (error ratio ~1 instead of 4) at tau = 0.2 (exp(-5) ~ 7e-3).
    """
    e1, e2, *_ = _cn_errors("couette", 0.2, startup_steps=0)
    assert e1 / e2 < 2.0  # observed order below 1 (second order would give 4)
    _, s2, *_ = _cn_errors("couette", 0.2, startup_steps=2)
    assert s2 < e2 / 4  # smoothing gains more than one grid halving would


def test_diffusion_fd_steady_state_is_exact():
    # The steady parabola and the linear profile are exact for the three-point Laplacian, and
    # the iteration converges to the discrete steady state geometrically: the slowest mode
    # is multiplied by (1 - a)/(1 + a), a = lambda dt/2 ~ pi^2 nu dt/(2 L^2) = 0.12, per step,
    # 0.78^400 ~ 1e-43 overall. What is left is round-off: at most a few ulp per step and
    # node, 400 * 20 EPS bounds it (the contraction keeps it far smaller).
    y, u = an.diffusion_fd(L, NU, 10 * TV, 20, F, 0.0, nt=400)
    assert np.max(np.abs(u - an.poiseuille_steady(y, L, NU, F))) <= 400 * 20 * EPS * UMAX
    y, u = an.diffusion_fd(L, NU, 10 * TV, 20, 0.0, V0, nt=400)
    assert np.max(np.abs(u - an.couette_steady(y, L, V0))) <= 400 * 20 * EPS * V0
    # callable and per-node forcing give the same as a constant
    _, ua = an.diffusion_fd(L, NU, 0.1 * TV, 20, F, 0.0)
    _, ub = an.diffusion_fd(L, NU, 0.1 * TV, 20, lambda yy, tt: np.full_like(yy, F), 0.0)
    _, uc = an.diffusion_fd(L, NU, 0.1 * TV, 20, np.full(21, F), 0.0)
    assert np.array_equal(ua, ub) and np.array_equal(ua, uc)
