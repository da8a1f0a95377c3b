"""Linear stability of the time integration of fix sphgrid on a square
lattice at rest (2D): how far a fixed time step may exceed each limit of
fix sphgrid before kick-drift-kick becomes unstable. The kernels are those
of :mod:`sphgrid.kernels` (tested against the plugin)."""

import math

import numpy as np

from ..kernels import KERNELS

# name: (kappa, sigma_2, f(q)): the kernels in 2D
KERNELS_2D = {name: (kappa, sigma[2], f) for name, (kappa, sigma, f) in KERNELS.items()}


def lattice_margins(kernel, hdx, eta=0.01, nk=81):
    """How far a fixed time step may exceed the CFL and viscous limits of fix sphgrid (Morris et al.
    1997: 0.25 h/c and 0.125 h^2/nu) before the kick-drift-kick integration of a fluid at rest on a
    square lattice (spacing dx, h = hdx dx) becomes unstable.

    Linearised about rest (p = 0), the pressure term makes each Fourier mode k an oscillator with
    omega(k) = c (m/rho) |S(k)|, S(k) = sum_j grad W(r_j) sin(k.r_j); velocity Verlet is stable for
    omega dt < 2. Morris's viscous term makes each velocity mode decay at
    lambda(k) = -2 nu (m/rho) sum_j F_j r_j^2 / (r_j^2 + eta^2 h^2) (1 - cos k.r_j), grad W = F r;
    the half-step velocity of kick-drift-kick then follows v <- (1 - lambda dt) v, stable for
    lambda dt < 2. Returns {"cfl": dt_crit / (0.25 h/c), "viscous": dt_crit / (0.125 h^2/nu)}
    (the largest omega and lambda over a grid of k in the Brillouin zone)."""
    kappa, sigma, f = KERNELS_2D[kernel]
    h = float(hdx)
    R = int(math.ceil(kappa * h)) + 1
    ij = np.array([(i, j) for i in range(-R, R + 1) for j in range(-R, R + 1) if (i, j) != (0, 0)], float)
    r = np.hypot(ij[:, 0], ij[:, 1])
    ij, r = ij[r < kappa * h], r[r < kappa * h]
    dq = 1.0e-6
    q = r / h
    dfdq = (f(q + dq) - f(np.maximum(q - dq, 0.0))) / (q + dq - np.maximum(q - dq, 0.0))
    F = sigma / h**3 * dfdq / r          # grad W = F r, with dx = 1 and m / rho = dx^2 = 1
    k = np.linspace(-np.pi, np.pi, nk)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    ph = kx.ravel()[:, None] * ij[None, :, 0] + ky.ravel()[:, None] * ij[None, :, 1]
    S = np.stack([(np.sin(ph) * (F * ij[:, a])).sum(axis=1) for a in (0, 1)], axis=1)
    omega = np.hypot(S[:, 0], S[:, 1]).max()                     # times c / dx
    lam = (-(2.0 * F * r**2 / (r**2 + eta**2 * h**2)) * (1.0 - np.cos(ph))).sum(axis=1).max()   # nu / dx^2
    return {"cfl": float((2.0 / omega) / (0.25 * h)), "viscous": float((2.0 / lam) / (0.125 * h * h))}


def expected_for_factor(factor, margin):
    """The outcome the linear analysis predicts for dt = factor x a limit: stable below the critical
    factor (margin), unstable above it (then the package must stop with an ERROR)."""
    return "stable" if factor < margin else "error"


def energy_drift_bound(safety, margin):
    """Velocity Verlet keeps a modified energy: an inviscid run started with kinetic energy KE0 only
    keeps |E(t) - E(0)| below about (omega_max dt)^2 / 4 KE0 = (dt / dt_crit)^2 KE0, with
    dt = safety x the CFL limit and dt_crit = margin x the CFL limit (lattice_margins)."""
    return (safety / margin) ** 2
