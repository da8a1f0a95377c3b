"""The smoothing kernels of pair sphgrid in NumPy, for the linear stability
analysis (:mod:`sphgrid.stability.analysis`) and as the tests' oracle
(unittest/lammps/conftest.py).

W(r, h) = sigma_d / h^d f(q), q = r / h, zero for q >= kappa. The functions
and constants are those of doc/src/pair_sphgrid.rst ("Kernels"): the cubic
spline M4 (Monaghan & Lattanzio 1985), the quintic spline M6 (Morris, Fox &
Zhu 1997), Wendland C2 and C4 (Wendland 1995; the normalisations of Dehnen &
Aly 2012, Table 1, for the support radius kappa h = 2 h).
unittest/lammps/test_kernels.py checks them against the plugin: the kernel
sum ``wsum`` of compute sphgrid/atom on lattices in 2D and 3D.
"""

import numpy as np


def _pos(t, n):
    return np.where(t > 0.0, t, 0.0) ** n


# name: (kappa, {dimension: sigma_d}, f(q))
KERNELS = {
    "cubic": (2.0, {2: 10.0 / (7.0 * np.pi), 3: 1.0 / np.pi},
              lambda q: np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, 0.25 * _pos(2.0 - q, 3))),
    "quintic": (3.0, {2: 7.0 / (478.0 * np.pi), 3: 1.0 / (120.0 * np.pi)},
                lambda q: _pos(3.0 - q, 5) - 6.0 * _pos(2.0 - q, 5) + 15.0 * _pos(1.0 - q, 5)),
    "wendland/c2": (2.0, {2: 7.0 / (4.0 * np.pi), 3: 21.0 / (16.0 * np.pi)},
                    lambda q: _pos(1.0 - q / 2.0, 4) * (2.0 * q + 1.0)),
    "wendland/c4": (2.0, {2: 9.0 / (4.0 * np.pi), 3: 495.0 / (256.0 * np.pi)},
                    lambda q: _pos(1.0 - q / 2.0, 6) * (35.0 / 12.0 * q**2 + 3.0 * q + 1.0)),
}


def kernel_w(name, dim, r, h):
    """W(r, h) of kernel name in dim dimensions (arrays broadcast)."""
    kappa, sigma, f = KERNELS[name]
    q = r / h
    return np.where(q < kappa, sigma[dim] / h**dim * f(q), 0.0)
