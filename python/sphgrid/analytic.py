"""Analytic solutions of the two SPH channel-flow benchmarks, and a finite-difference reference.

Both flows are unidirectional, ``u = u(y, t)`` along x between plates at ``y = 0`` and ``y = L``,
and solve the diffusion equation ``u_t = nu u_yy + F`` with ``u(y, 0) = 0``:

* :func:`poiseuille` -- body-force driven (acceleration ``F`` along x) flow from rest, both plates
  fixed. Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214, eq. (21). The series as printed
  in that paper has the sign of ``u`` flipped; the form used here is the one that satisfies
  ``u(y, 0) = 0`` and tends to the steady parabola.
* :func:`couette` -- start-up Couette flow, the top plate moving at ``V0`` from ``t = 0``,
  the bottom plate fixed (Morris et al. 1997, Sec. 4; Batchelor, *An Introduction to Fluid
  Dynamics*, 1967, Sec. 4.3).
* :func:`diffusion_fd` -- Crank-Nicolson solution of the same initial-boundary value problem,
  an independent check of the series.

Both series are Fourier sine series in ``y`` whose modes decay like ``exp(-k^2 pi^2 nu t / L^2)``.
The number of terms is chosen per time from the requested accuracy ``tol`` with a rigorous bound
of the truncated tail (see :func:`poiseuille_tail_bound` and :func:`couette_tail_bound`): the
absolute truncation error is at most ``tol * u_max`` (Poiseuille) or ``tol * |V0|`` (Couette),
on top of floating-point round-off (about 1e-16 relative per term). At large times only a few
terms (or none) are summed; as ``t -> 0`` the count grows like ``tol**-0.5`` (Poiseuille) or
``sqrt(ln(1/tol) L^2 / (nu t))`` (Couette).

Dimensionless variables used throughout: ``x = y / L`` and ``s = pi^2 nu t / L^2``.
"""

import math

import numpy as np

__all__ = [
    "viscous_time",
    "poiseuille_umax",
    "poiseuille_steady",
    "poiseuille",
    "poiseuille_terms",
    "poiseuille_tail_bound",
    "couette_steady",
    "couette",
    "couette_terms",
    "couette_tail_bound",
    "solve_tridiagonal",
    "diffusion_fd",
]

#: Refuse to sum more terms than this for one (y, t) point (the Couette series as t -> 0+).
MAX_TERMS = 10_000_000

# Work-array size (elements) of one block of terms in the series evaluation.
_BLOCK = 1 << 20


# --------------------------------------------------------------------------- helpers


def viscous_time(L, nu):
    """Viscous diffusion time ``L**2 / nu`` across the channel.

    The slowest mode of both flows decays with the time constant ``viscous_time / pi**2``.
    """
    _check_positive(L=L, nu=nu)
    return L * L / nu


def poiseuille_umax(L, nu, F):
    """Steady centre-line velocity ``F L**2 / (8 nu)`` of body-force Poiseuille flow."""
    _check_positive(L=L, nu=nu)
    return F * L * L / (8.0 * nu)


def poiseuille_steady(y, L, nu, F):
    """Steady body-force Poiseuille profile ``F / (2 nu) y (L - y)``."""
    _check_positive(L=L, nu=nu)
    y = np.asarray(y, dtype=float)
    return F / (2.0 * nu) * y * (L - y)


def couette_steady(y, L, V0):
    """Steady Couette profile ``V0 y / L`` (bottom plate fixed, top plate at ``V0``)."""
    _check_positive(L=L)
    return V0 * np.asarray(y, dtype=float) / L


def _check_positive(**kw):
    for name, value in kw.items():
        if not value > 0:
            raise ValueError(f"{name} must be > 0, got {value!r}")


def _times(t, L, nu):
    """``s = pi^2 nu t / L^2`` as a float array; rejects negative or non-finite times."""
    _check_positive(L=L, nu=nu)
    t = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError("t must be finite and >= 0")
    return math.pi ** 2 * nu / (L * L) * t


def _positions(y, L):
    y = np.asarray(y, dtype=float)
    if not np.all(np.isfinite(y)) or np.any(y < 0) or np.any(y > L):
        raise ValueError("y must lie in [0, L]")
    return y


def _smallest_passing(log_bound, log_tol, s):
    """Smallest integer N >= 0 with ``log_bound(N, s) <= log_tol``, elementwise in ``s``.

    ``log_bound`` must be non-increasing in N. The upper end is found by doubling, then the
    answer by bisection; each step is vectorised over the distinct values of ``s``.
    """
    s = np.asarray(s, dtype=float)
    su, inverse = np.unique(s.ravel(), return_inverse=True)
    hi = np.ones(su.shape, dtype=np.int64)
    while True:
        fail = log_bound(hi, su) > log_tol
        if not fail.any():
            break
        if hi.max() > 64 * MAX_TERMS:
            raise ValueError("the requested tol needs an unbounded number of terms")
        hi = np.where(fail, 2 * hi, hi)
    answer_zero = log_bound(np.zeros_like(hi), su) <= log_tol
    lo = np.zeros_like(hi)
    while True:
        open_ = (hi - lo > 1) & ~answer_zero
        if not open_.any():
            break
        mid = (lo + hi) // 2
        ok = log_bound(mid, su) <= log_tol
        hi = np.where(open_ & ok, mid, hi)
        lo = np.where(open_ & ~ok, mid, lo)
    n = np.where(answer_zero, 0, hi)
    return n[inverse].reshape(s.shape)


def _sine_series(xe, s, nterms, coef, wavenumber, alternate):
    """``sum_{j < nterms} sign_j coef(k_j) sin(k_j pi xe) exp(-k_j^2 s)`` elementwise.

    ``k_j = wavenumber(j)``; ``sign_j = (-1)**k_j`` where ``alternate`` is true, else 1.
    All of ``xe``, ``s``, ``nterms`` and ``alternate`` are 1-D arrays of the same length.
    Terms are evaluated in blocks; points whose term count is reached drop out, so points at
    large times (few terms) cost almost nothing.
    """
    total = np.zeros(xe.shape)
    if nterms.size == 0:
        return total
    nmax = int(nterms.max())
    if nmax > MAX_TERMS:
        raise ValueError(
            f"{nmax} series terms needed (limit MAX_TERMS = {MAX_TERMS}); "
            "use a larger t or a looser tol"
        )
    j0 = 0
    while j0 < nmax:
        idx = np.nonzero(nterms > j0)[0]
        width = max(1, min(nmax - j0, _BLOCK // idx.size))
        j = np.arange(j0, j0 + width)
        k = wavenumber(j).astype(float)
        term = np.sin(np.pi * xe[idx, None] * k) * np.exp(-(k * k) * s[idx, None])
        term *= coef(k)
        alt = alternate[idx]
        if alt.any():
            term[alt] *= np.where(wavenumber(j) % 2 == 0, 1.0, -1.0)  # (-1)**k_j
        term[j[None, :] >= nterms[idx, None]] = 0.0
        total[idx] += term.sum(axis=1)
        j0 += width
    return total


# --------------------------------------------------------------------------- Poiseuille

_P_COEF = 32.0 / math.pi ** 3  # |term_n| / u_max = _P_COEF / (2n+1)^3 * |sin| * exp(...)


def poiseuille_tail_bound(nterms, t, L, nu):
    """Rigorous bound, relative to ``u_max``, of the Poiseuille series truncated after ``nterms``.

    With ``u_max = F L^2 / (8 nu)`` the n-th term is ``u_max * 32 / (pi^3 (2n+1)^3)`` times
    ``sin((2n+1) pi y / L) exp(-(2n+1)^2 s)``, ``s = pi^2 nu t / L^2``. For the tail
    ``n >= N`` use ``|sin| <= 1`` and ``exp(-(2n+1)^2 s) <= exp(-(2N+1)^2 s)``, and, since
    ``f(k) = (2k+1)^-3`` is convex, ``f(n) <= integral of f over [n - 1/2, n + 1/2]``, so

        sum_{n>=N} f(n) <= integral_{N-1/2}^inf (2k+1)^-3 dk = 1 / (16 N^2)      (N >= 1)

    and ``f(0) + integral_0^inf f = 5/4`` for ``N = 0``. Hence

        |tail(N)| / u_max <= 2 / (pi^3 N^2) * exp(-(2N+1)^2 s)      (N >= 1),
                             (40 / pi^3) * exp(-s)                   (N = 0).

    The bound holds at ``t = 0`` too, where only the algebraic factor helps.
    """
    n = np.asarray(nterms)
    s = _times(t, L, nu)
    return np.exp(_poiseuille_log_bound(n, s))


def _poiseuille_log_bound(n, s):
    n = np.asarray(n, dtype=float)
    with np.errstate(divide="ignore"):
        log_sum = np.where(n >= 1, -np.log(16.0 * np.maximum(n, 1.0) ** 2), math.log(1.25))
    return math.log(_P_COEF) + log_sum - (2.0 * n + 1.0) ** 2 * s


def poiseuille_terms(t, L, nu, tol=1e-10):
    """Number of series terms :func:`poiseuille` sums at time ``t`` for the accuracy ``tol``.

    For ``t > 0`` the smallest ``N >= 0`` with ``poiseuille_tail_bound(N, t, L, nu) <= tol``.
    It rises to ``ceil(sqrt(2 / (pi^3 tol)))`` as ``t -> 0+`` (25 398 for ``tol = 1e-10``),
    is one term once ``exp(-9 s)`` is small enough and zero beyond ``t ~ 2.4 L^2 / nu``
    (``tol = 1e-10``). At ``t = 0`` nothing is summed (the exact ``u = 0`` is returned): 0.
    Returns an integer array shaped like ``t`` (a Python int for scalar ``t``).
    """
    _check_positive(tol=tol)
    s = _times(t, L, nu)
    n = _poiseuille_nterms(s.ravel(), tol).reshape(s.shape)
    return int(n) if n.ndim == 0 else n


def _poiseuille_nterms(s, tol):
    n = np.zeros(s.shape, dtype=np.int64)
    pos = s > 0
    if pos.any():
        n[pos] = _smallest_passing(_poiseuille_log_bound, math.log(tol), s[pos])
    return n


def poiseuille(y, t, L, nu, F, tol=1e-10):
    """Transient body-force Poiseuille flow from rest between fixed plates at 0 and ``L``.

    Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214, eq. (21), with the sign of the
    printed formula corrected (so that ``u(y, 0) = 0`` and ``u -> u_steady``)::

        u = F/(2 nu) y (L - y)
            - sum_{n>=0} 4 F L^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / L)
                         * exp(-(2n+1)^2 pi^2 nu t / L^2)

    Parameters
    ----------
    y, t : array_like
        Positions in ``[0, L]`` and times ``>= 0``; broadcast against each other.
    L, nu, F : float
        Channel width, kinematic viscosity, body force per unit mass (acceleration) along x.
    tol : float
        Allowed absolute truncation error relative to ``u_max = F L^2 / (8 nu)``; the number
        of terms per time is :func:`poiseuille_terms`, from the bound
        :func:`poiseuille_tail_bound`. As ``t -> 0+`` the series must cancel the parabola,
        which takes up to ``sqrt(2 / (pi^3 tol))`` terms; at ``t = 0`` itself the exact
        ``u = 0`` is returned without summing, and at ``t >~ 2.4 L^2/nu`` the steady profile
        (no term is needed for the default ``tol``).

    Returns
    -------
    ndarray
        ``u`` with the broadcast shape of ``y`` and ``t`` (0-d for scalar inputs).

    Notes
    -----
    The profile is symmetric about ``L/2``; it is evaluated at ``min(y, L - y)`` so the
    symmetry holds to round-off and ``sin`` is never called with arguments near ``k pi``.
    """
    _check_positive(tol=tol)
    y = _positions(y, L)
    s = _times(t, L, nu)
    y, s = np.broadcast_arrays(y, s)
    shape = y.shape
    x = y.ravel() / L
    xe = np.minimum(x, (L - y.ravel()) / L)
    s = s.ravel()
    umax = poiseuille_umax(L, nu, F)
    nterms = _poiseuille_nterms(s, tol)
    series = _sine_series(
        xe, s, nterms,
        coef=lambda k: _P_COEF / k ** 3,
        wavenumber=lambda j: 2 * j + 1,
        alternate=np.zeros(x.shape, dtype=bool),
    )
    u = umax * (4.0 * xe * (1.0 - xe) - series)
    u[s == 0] = 0.0  # the full series equals the parabola: exact initial condition
    return u.reshape(shape)


# --------------------------------------------------------------------------- Couette


def couette_tail_bound(nterms, t, L, nu):
    """Rigorous bound, relative to ``|V0|``, of the Couette series truncated after ``nterms``.

    The n-th term (n >= 1) is ``V0 * 2 / (n pi) * (-1)^n sin(n pi y / L) exp(-n^2 s)``,
    ``s = pi^2 nu t / L^2``. For ``n >= M = N + 1`` use ``|sin| <= 1``, ``1/n <= 1/M`` and
    ``n^2 >= M^2 + 2 M (n - M)``, which turns the tail into a geometric series:

        |tail(N)| / |V0| <= 2 / (pi M) * exp(-M^2 s) / (1 - exp(-2 M s)),    M = N + 1.

    It is finite for ``t > 0`` only: at ``t = 0`` the series converges like ``1/n`` and not
    uniformly near ``y = L`` (Gibbs), so :func:`couette` returns the exact initial condition
    there instead (the bound is reported as ``inf``).
    """
    s = _times(t, L, nu)
    with np.errstate(divide="ignore"):
        return np.exp(_couette_log_bound(np.asarray(nterms), s))


def _couette_log_bound(n, s):
    m = np.asarray(n, dtype=float) + 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        geometric = -np.log(-np.expm1(-2.0 * m * s))  # +inf at s = 0
    return math.log(2.0 / math.pi) - np.log(m) - m * m * s + geometric


def couette_terms(t, L, nu, tol=1e-10):
    """Number of series terms :func:`couette` sums at time ``t`` for the accuracy ``tol``.

    The smallest ``N >= 0`` with ``couette_tail_bound(N, t, L, nu) <= tol`` for ``t > 0``;
    it grows like ``sqrt(ln(1/tol) / s)`` as ``t -> 0+``. At ``t = 0`` no term is summed (the
    exact initial condition is returned), reported as 0.
    """
    _check_positive(tol=tol)
    s = _times(t, L, nu)
    n = _couette_nterms(s.ravel(), tol).reshape(s.shape)
    return int(n) if n.ndim == 0 else n


def _couette_nterms(s, tol):
    n = np.zeros(s.shape, dtype=np.int64)
    pos = s > 0
    if pos.any():
        n[pos] = _smallest_passing(_couette_log_bound, math.log(tol), s[pos])
    return n


def couette(y, t, L, nu, V0, tol=1e-10):
    """Start-up Couette flow: bottom plate fixed, top plate moving at ``V0`` from ``t = 0``.

    Morris, Fox & Zhu, J. Comput. Phys. 136 (1997) 214, Sec. 4; Batchelor (1967), Sec. 4.3::

        u = V0 y / L + sum_{n>=1} 2 V0 / (n pi) (-1)^n sin(n pi y / L) exp(-nu n^2 pi^2 t / L^2)

    Parameters
    ----------
    y, t : array_like
        Positions in ``[0, L]`` and times ``>= 0``; broadcast against each other.
    L, nu, V0 : float
        Channel width, kinematic viscosity, top-plate speed.
    tol : float
        Allowed absolute truncation error relative to ``|V0|`` for ``t > 0``; the number of
        terms is :func:`couette_terms`, from the geometric bound :func:`couette_tail_bound`.

    Returns
    -------
    ndarray
        ``u`` with the broadcast shape of ``y`` and ``t`` (0-d for scalar inputs).
        At ``t == 0`` the exact initial condition: 0 for ``y < L`` and ``V0`` at ``y = L``.

    Notes
    -----
    For ``y > L/2`` the identity ``(-1)^n sin(n pi y/L) = -sin(n pi (L - y)/L)`` is used, so
    ``u(L, t) = V0`` and ``u(0, t) = 0`` hold exactly and ``sin`` is never called with
    arguments near ``n pi``.
    """
    _check_positive(tol=tol)
    y = _positions(y, L)
    s = _times(t, L, nu)
    y, s = np.broadcast_arrays(y, s)
    shape = y.shape
    yf = y.ravel()
    s = s.ravel()
    x = yf / L
    eta = (L - yf) / L
    upper = x > 0.5
    xe = np.where(upper, eta, x)
    nterms = _couette_nterms(s, tol)
    series = _sine_series(
        xe, s, nterms,
        coef=lambda k: 2.0 / (math.pi * k),
        wavenumber=lambda j: j + 1,
        alternate=~upper,
    )
    # Upper half: u/V0 = 1 - eta - sum 2/(n pi) sin(n pi eta) e^{-n^2 s}.
    u = np.where(upper, (1.0 - eta) - series, x + series)
    start = s == 0
    u[start] = np.where(yf[start] == L, 1.0, 0.0)
    return (V0 * u).reshape(shape)


# --------------------------------------------------------------------------- finite differences


def solve_tridiagonal(lower, diag, upper, rhs):
    """Solve a tridiagonal system by the Thomas algorithm (no pivoting).

    ``lower[i]`` multiplies ``x[i-1]`` in row ``i`` (``lower[0]`` is ignored), ``upper[i]``
    multiplies ``x[i+1]`` (``upper[-1]`` is ignored). ``rhs`` has shape ``(n,)`` or
    ``(n, k)`` for ``k`` right-hand sides. Stable for diagonally dominant matrices, such as
    the Crank-Nicolson matrix of :func:`diffusion_fd`.
    """
    a, cp, denom = _thomas_factor(lower, diag, upper)
    return _thomas_solve(a, cp, denom, np.asarray(rhs, dtype=float))


def _thomas_factor(lower, diag, upper):
    a = np.asarray(lower, dtype=float)
    b = np.asarray(diag, dtype=float)
    c = np.asarray(upper, dtype=float)
    n = b.size
    cp = np.zeros(n)
    denom = np.zeros(n)
    denom[0] = b[0]
    for i in range(1, n):
        cp[i - 1] = c[i - 1] / denom[i - 1]
        denom[i] = b[i] - a[i] * cp[i - 1]
    return a, cp, denom


def _thomas_solve(a, cp, denom, d):
    n = denom.size
    x = np.empty_like(d)
    x[0] = d[0] / denom[0]
    for i in range(1, n):  # forward elimination
        x[i] = (d[i] - a[i] * x[i - 1]) / denom[i]
    for i in range(n - 2, -1, -1):  # back substitution
        x[i] -= cp[i] * x[i + 1]
    return x


def diffusion_fd(L, nu, T, ny, forcing, top_velocity, nt=None, startup_steps=2):
    """Crank-Nicolson reference solution of ``u_t = nu u_yy + forcing`` on ``[0, L]``.

    Boundary conditions ``u(0, t) = 0`` and ``u(L, t) = top_velocity`` for ``t > 0``, initial
    condition ``u(y, 0) = 0`` (a step at ``y = L`` when ``top_velocity != 0``: start-up
    Couette flow; ``forcing = F, top_velocity = 0`` is body-force Poiseuille flow).

    Second-order central differences on ``ny`` uniform intervals, Crank-Nicolson in time with
    ``nt`` equal steps: the error is ``O(dy^2 + dt^2)``. Each step solves the constant
    tridiagonal system ``(I - r/2 D) u^{k+1} = (I + r/2 D) u^k + ...`` (``r = nu dt / dy^2``)
    with the Thomas algorithm, factorised once.

    Crank-Nicolson damps the highest grid modes only weakly (amplification ``-> -1`` for
    large ``r``), so a non-smooth start rings. As in Rannacher (Numer. Math. 43 (1984) 309)
    the first ``startup_steps`` steps are each replaced by two backward-Euler half steps,
    which damp those modes strongly; a fixed number of them keeps the scheme second order.
    The half-step matrix ``I - (nu dt/2) D / dy^2`` is the Crank-Nicolson matrix itself.

    Parameters
    ----------
    L, nu, T : float
        Channel width, kinematic viscosity, final time.
    ny : int
        Number of grid intervals (``ny + 1`` nodes including the walls).
    forcing : float, array_like or callable
        Body force per unit mass: a constant, an array over the ``ny + 1`` nodes, or
        ``forcing(y, t)`` (evaluated at the middle of each Crank-Nicolson step and at the end
        of each backward-Euler half step).
    top_velocity : float
        Velocity of the wall at ``y = L`` for ``t > 0``.
    nt : int, optional
        Number of time steps; default ``ceil(ny * max(1, nu T / L^2))`` so that
        ``nu dt / L^2 <= dy / L``: halving ``dy`` halves ``dt``.
    startup_steps : int
        Leading steps done as two backward-Euler half steps each (0: pure Crank-Nicolson).

    Returns
    -------
    y, u : ndarray
        The ``ny + 1`` nodes and ``u(y, T)`` on them, wall values included (so at ``T = 0``
        the top node holds ``top_velocity``, like :func:`couette` at ``t = 0``).
    """
    _check_positive(L=L, nu=nu)
    if not T >= 0:
        raise ValueError(f"T must be >= 0, got {T!r}")
    ny = int(ny)
    if ny < 3:
        raise ValueError("ny must be >= 3")
    if nt is None:
        nt = math.ceil(ny * max(1.0, nu * T / (L * L)))
    nt = int(nt)
    if nt < 1:
        raise ValueError("nt must be >= 1")
    startup_steps = min(int(startup_steps), nt)

    y = np.linspace(0.0, L, ny + 1)
    yi = y[1:-1]
    dy = L / ny
    dt = T / nt
    if callable(forcing):
        force = lambda t: np.broadcast_to(np.asarray(forcing(yi, t), dtype=float), yi.shape)
    else:
        f_nodes = np.broadcast_to(np.asarray(forcing, dtype=float), y.shape)[1:-1].copy()
        force = lambda t: f_nodes

    u = np.zeros(ny - 1)  # interior nodes 1 .. ny-1
    ub = float(top_velocity)
    if T == 0:  # the initial condition, with the wall values (as couette(y, 0) does)
        return y, np.concatenate(([0.0], u, [ub]))

    # Half-weighted operator: h = (nu dt / 2) / dy^2; CN LHS = BE(dt/2) LHS = I - h D.
    h = 0.5 * nu * dt / (dy * dy)
    m = ny - 1
    lower = np.full(m, -h)
    upper = np.full(m, -h)
    diag = np.full(m, 1.0 + 2.0 * h)
    factors = _thomas_factor(lower, diag, upper)
    bc = np.zeros(m)  # h * (boundary values), bottom is 0
    bc[-1] = h * ub

    t = 0.0
    for _ in range(startup_steps):  # two backward-Euler half steps
        for _half in range(2):
            t += 0.5 * dt
            u = _thomas_solve(*factors, u + 0.5 * dt * force(t) + bc)
    for k in range(startup_steps, nt):
        t0 = k * dt
        lap = np.empty(m)  # dy^2 * (discrete u_yy at step k), wall values included
        lap[1:-1] = u[:-2] - 2.0 * u[1:-1] + u[2:]
        lap[0] = -2.0 * u[0] + u[1]  # bottom wall value 0
        lap[-1] = u[-2] - 2.0 * u[-1] + ub
        rhs = u + h * lap + dt * force(t0 + 0.5 * dt) + bc
        u = _thomas_solve(*factors, rhs)
    return y, np.concatenate(([0.0], u, [ub]))
