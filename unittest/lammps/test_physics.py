"""Physics of the SPH core against exact results: a lattice at rest stays at
rest, total momentum is conserved to round-off, summation density equals the
lattice sum, kick-drift-kick is exact in a non-SI units style, the time-step
limits and the checks that stop an unphysical run."""

import numpy as np
import pytest

from conftest import KERNELS, PLUGIN, gather, kernel_w, lattice_deck, new_lammps, run_lmp

EPS = np.finfo(float).eps
ALL_KERNELS = sorted(KERNELS)


def commands(inst, text):
    for line in text.strip().splitlines():
        if line.strip():
            inst.command(line)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ALL_KERNELS)
def test_lattice_at_rest_stays_at_rest(lmp, kernel, dim):
    # A periodic lattice under a background pressure pb: every pair force is
    # of size a1 = 2 (pb/rho0^2) m |grad W| and they cancel by symmetry; what is
    # left is round-off, at most N_neigh * eps * a1 per step. Over n steps the
    # velocity stays below n dt N_neigh eps a1 (bound x 10 for margin).
    n = 6 if dim == 3 else 10
    commands(lmp, lattice_deck(dim=dim, n=n, kernel=kernel, load=False,
                               eos="tait 1000.0 10.0 7.0 pb 5000.0 mu 1.0e-3"))
    lmp.command("timestep 1.0e-5")
    lmp.command("run 100")
    v = gather(lmp, "v", 3)
    dx, h, pb, rho0 = 1.0e-3, 1.3e-3, 5000.0, 1000.0
    a1 = 2.0 * pb / rho0**2 * rho0 * dx**dim * kernel_w(kernel, dim, 0.5 * h, h) / h * 10
    nneigh = 60 if dim == 2 else 400
    bound = 10.0 * 100 * 1.0e-5 * nneigh * EPS * a1
    assert np.abs(v).max() <= bound
    rho = gather(lmp, "d_rho")
    np.testing.assert_allclose(rho, 1000.0, rtol=100 * EPS)


@pytest.mark.parametrize("options", ["", "density summation", "artificial 0.1 0.1", "viscosity none"])
@pytest.mark.parametrize("dim,kernel", [(2, "wendland/c2"), (3, "cubic"), (2, "quintic")])
def test_momentum_conserved(lmp, dim, kernel, options):
    # Pair forces are applied as +f to i and -f to j from the same numbers, so
    # sum f vanishes up to the rounding of the sums, ~eps sum|f| per step, and
    # each velocity update rounds at eps |m v|: |P(t) - P(0)| <= n eps
    # (sum|m v| + dt sum|f|) with a margin of 100.
    n = 10 if dim == 2 else 6
    commands(lmp, lattice_deck(dim=dim, n=n, kernel=kernel, extra_pair=options, perturb=0.2, load=False))
    rng = np.random.default_rng(7)
    natoms = lmp.get_natoms()
    v = rng.normal(0.0, 0.05, (natoms, 3))
    if dim == 2:
        v[:, 2] = 0.0
    lmp.scatter("v", 1, 3, np.ascontiguousarray(v.ravel()).ctypes.data_as(__import__("ctypes").POINTER(__import__("ctypes").c_double)))
    h = 1.3e-3 * (1.0 + rng.random(natoms))  # h varies by up to 2x
    lmp.scatter("d_h", 1, 1, np.ascontiguousarray(h).ctypes.data_as(__import__("ctypes").POINTER(__import__("ctypes").c_double)))
    mass = 1000.0 * 1.0e-3**dim
    p0 = mass * gather(lmp, "v", 3).sum(axis=0)
    nsteps = 50
    lmp.command("timestep 2.0e-5")
    lmp.command(f"run {nsteps}")
    vv = gather(lmp, "v", 3)
    f = gather(lmp, "f", 3)
    p1 = mass * vv.sum(axis=0)
    scale = mass * np.abs(vv).sum() + 2.0e-5 * np.abs(f).sum()
    assert np.abs(f).sum() > 0.0, "the test needs forces"
    assert np.abs(p1 - p0).max() <= 100 * nsteps * EPS * scale


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("kernel", ALL_KERNELS)
def test_summation_density_equals_lattice_sum(lmp, kernel, dim):
    n = 10 if dim == 2 else 8
    commands(lmp, lattice_deck(dim=dim, n=n, kernel=kernel, extra_pair="density summation", load=False))
    lmp.command("run 0")
    rho = gather(lmp, "d_rho")
    dx, h = 1.0e-3, 1.3e-3
    kappa = KERNELS[kernel][0]
    k = int(np.ceil(kappa * h / dx)) + 1
    g = np.arange(-k, k + 1) * dx
    pts = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    lattice_sum = 1000.0 * dx**dim * kernel_w(kernel, dim, np.sqrt((pts**2).sum(axis=1)), h).sum()
    # the same terms summed in another order: round-off, ~1e-16 per term
    np.testing.assert_allclose(rho, lattice_sum, rtol=1e-13)
    assert abs(lattice_sum / 1000.0 - 1.0) < 0.05   # a sensible Shepard sum, not a vacuous test


def test_kick_drift_kick_is_exact_in_real_units(lmp):
    # In units real force->ftm2v != 1, so a density update by dtf (which carries
    # ftm2v, as in the SPH package's fix sph) would be off by ~2000x.
    # KDK for v, v(t+dt) = v(t) + dt/2 ftm2v (f(t) + f(t+dt)) / m, and the
    # leapfrog for rho, rho(t+dt) = rho(t) + dt drho, with the rate drho of the
    # step (at its midpoint, dumped with the step's state): exact up to round-off.
    commands(lmp, """
units real
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
lattice sq 2.0
region box block 0 8 0 8 -0.5 0.5
create_box 1 box
create_atoms 1 box
mass 1 4.0
displace_atoms all random 0.3 0.3 0.0 99 units box
pair_style sphgrid wendland/c2
pair_coeff * * tait 1.0 0.05 7.0 mu 0.01
neighbor 0.3 bin
fix sph all sphgrid h 2.6
fix 2d all enforce2d
timestep 1.0
velocity all create 300.0 4928 dist gaussian
run 0
""")
    ftm2v = 1.0 / 48.88821291 / 48.88821291
    rho0, drho0 = gather(lmp, "d_rho"), gather(lmp, "d_drho")
    v0, f0 = gather(lmp, "v", 3), gather(lmp, "f", 3)
    assert np.abs(drho0).max() > 0.0 and np.abs(f0).max() > 0.0
    lmp.command("run 1 pre no post no")
    rho1, drho1 = gather(lmp, "d_rho"), gather(lmp, "d_drho")
    v1, f1 = gather(lmp, "v", 3), gather(lmp, "f", 3)
    np.testing.assert_allclose(rho1, rho0 + 1.0 * drho1, rtol=1e-14)
    dv = 0.5 * 1.0 * ftm2v * (f0 + f1) / 4.0
    np.testing.assert_allclose(v1, v0 + dv, rtol=1e-12, atol=1e-12 * np.abs(v0).max())


def test_2d_runs_without_enforce2d(tmp_path):
    # In 2d fix sphgrid moves only x and y and keeps v_z = 0 itself, so fix
    # enforce2d changes nothing: with and without it the trajectories agree
    # bit for bit, even under a force along z (fix addforce) that enforce2d
    # zeroes, and z stays where the lattice put it.
    def state(enforce2d):
        with new_lammps(load=False) as inst:
            commands(inst, lattice_deck(dim=2, n=10, perturb=0.2, enforce2d=False))
            inst.command("velocity all create 1.0e17 4928 dist gaussian")
            inst.command("fix push all addforce 1.0e-3 0.0 5.0e-3")
            if enforce2d:
                inst.command("fix 2d all enforce2d")
            inst.command("timestep 1.0e-5")
            inst.command("run 50")
            return gather(inst, "x", 3), gather(inst, "v", 3)

    x1, v1 = state(True)
    x0, v0 = state(False)
    assert np.abs(v1[:, :2]).max() > 0.0
    np.testing.assert_array_equal(x0, x1)
    np.testing.assert_array_equal(v0, v1)
    assert np.all(x0[:, 2] == 0.0) and np.all(v0[:, 2] == 0.0)


def test_adaptive_time_step_follows_the_limits(lmp):
    commands(lmp, lattice_deck(n=10, perturb=0.1, fix_args="adaptive yes", load=False))
    lmp.command("timestep 1.0")  # far too large: the fix sets the step
    lmp.command("run 20")
    cfl, visc, force, dt = (lmp.extract_fix("sph", 0, 1, k) for k in range(4))
    assert dt == pytest.approx(min(cfl, visc, force), rel=1e-12)
    assert dt < 1.0e-3
    # CFL: 0.25 h / (c + |v|) with c0 = 10 and h = 1.3e-3
    assert cfl <= 0.25 * 1.3e-3 / 10.0 * (1 + 1e-6)
    assert lmp.get_thermo("dt") == pytest.approx(dt)


def test_fixed_step_above_limit_warns(tmp_path):
    r = run_lmp(lattice_deck(n=8) + "timestep 1.0e-3\nrun 1\n", tmp_path)
    assert "WARNING: fix sphgrid: time step 0.001 exceeds the CFL limit" in r.out, r.out[-3000:]


def test_unstable_run_stops_with_error_not_nan(tmp_path):
    # 40x over the CFL limit with moving particles: must stop with a clear ERROR
    deck = lattice_deck(n=10, perturb=0.2) + "velocity all create 1e20 1 dist gaussian\ntimestep 1.3e-3\nrun 2000\n"
    r = run_lmp(deck, tmp_path, timeout=120)
    assert r.rc != 0
    assert "ERROR: fix sphgrid: at step" in r.out, r.out[-3000:]
    assert "nan" not in r.out.split("ERROR")[0].lower().split("step")[-1]


def test_h_grown_during_run_is_an_error(lmp):
    commands(lmp, lattice_deck(n=8, load=False))
    lmp.command("timestep 1.0e-5")
    lmp.command("run 2")
    h = lmp.numpy.extract_atom("d_h")
    h[0] *= 3.0     # changed behind LAMMPS's back, e.g. by a Python callback
    with pytest.raises(Exception, match="smoothing length of atom"):
        lmp.command("run 2 pre no")
    # a new run re-sizes the lists from the new h_max: fine again
    lmp.command("run 2")
