"""The kernels of sphgrid.kernels (the NumPy kernels of the stability analysis
and of these tests' oracle) against the plugin's own: compute sphgrid/atom's
kernel sum wsum = sum_j W(r_ij, h_ij) + W(0, h_i) on perturbed periodic
lattices in 2D and 3D, after a run of 0 steps, with every kernel."""

import numpy as np
import pytest

from conftest import brute_force_pairs, gather, lattice_deck, new_lammps
from sphgrid import kernels


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", sorted(kernels.KERNELS))
def test_python_kernel_sums_equal_the_plugins(dim, kernel):
    # 10 dx per side: more than twice the largest support (quintic, 3 h = 3.9 dx), so the
    # minimum image of the oracle finds every pair; the perturbation keeps pairs off the support edge
    with new_lammps() as lmp:
        lmp.commands_string(lattice_deck(dim=dim, n=10, kernel=kernel, hdx=1.3, perturb=0.1, load=False))
        lmp.commands_string("compute s all sphgrid/atom wsum neighbors\nrun 0")
        x, s, h = gather(lmp, "x", 3), gather(lmp, "c_s", 2), gather(lmp, "d_h")
        lo, hi = lmp.extract_box()[:2]
    count, wsum = brute_force_pairs(x, h, np.array(hi) - np.array(lo), [True] * 3, kernel, dim)
    np.testing.assert_array_equal(s[:, 1], count)
    np.testing.assert_allclose(s[:, 0], wsum, rtol=1e-12)
    # and W(0, h) itself: the self term of kernel_w is sigma_d / h^d f(0)
    kappa, sigma, f = kernels.KERNELS[kernel]
    assert kernels.kernel_w(kernel, dim, 0.0, h[0]) == pytest.approx(sigma[dim] / h[0] ** dim * f(0.0))
    assert kernels.kernel_w(kernel, dim, kappa * h[0], h[0]) == 0.0
