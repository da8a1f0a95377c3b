"""The sub-models against exact results: per-atom mass, the equations of
state per type, free-slip Adami walls (plug flow), frozen walls."""

import numpy as np
import pytest

from conftest import PLUGIN, gather, kernel_w, lattice_deck, new_lammps, read_dump, run_lmp


def commands(inst, text):
    for line in text.strip().splitlines():
        if line.strip():
            inst.command(line)


def test_per_atom_mass_is_used(lmp):
    # atom_style sphere has per-atom mass (rmass): summation density
    # rho_i = sum_j m_j W_ij must use each particle's own mass
    deck = lattice_deck(n=10, extra_pair="density summation", load=False).replace(
        "atom_style atomic", "atom_style sphere").replace("mass 1 0.001", "set group all mass 0.001")
    commands(lmp, deck)
    lmp.command("set atom 1*50 mass 0.002")
    lmp.command("run 0")
    rho = gather(lmp, "d_rho")
    x = gather(lmp, "x", 3)[:, :2]
    m = np.where(np.arange(1, 101) <= 50, 0.002, 0.001)
    d = x[:, None, :] - x[None, :, :]
    d -= 0.01 * np.round(d / 0.01)                     # periodic box of side 10 dx
    r = np.sqrt((d**2).sum(axis=2))
    expect = (m[None, :] * kernel_w("wendland/c2", 2, r, 1.3e-3)).sum(axis=1)
    np.testing.assert_allclose(rho, expect, rtol=1e-12)


@pytest.mark.parametrize("dim,options", [(2, ""), (3, ""), (2, "artificial 0.1 0.1")])
def test_one_mass_loop_equals_per_atom_masses(dim, options):
    # One mass for all particles takes the pair loops without m_j per pair
    # (the mass multiplies the sums once); per-atom masses (atom_style
    # sphere, rmass) take the general loops. Equal masses make the same
    # physics, so the two must agree to the rounding of the reassociated
    # products: a few eps per force term, grown over the steps; 1e-11 of the
    # velocity scale is 1e4 times that and far below any real difference (a
    # mass 1e-6 off moves v by ~1e-7 of its scale here).
    def state(per_atom):
        with new_lammps(load=False) as inst:
            n = 8 if dim == 2 else 5
            deck = lattice_deck(dim=dim, n=n, perturb=0.2, extra_pair=options)
            mass = 1000.0 * 1.0e-3**dim
            if per_atom:
                deck = deck.replace("atom_style atomic", "atom_style sphere").replace(
                    f"mass 1 {mass}", f"set group all mass {mass}")
            commands(inst, deck)
            inst.command("velocity all create 1.0e17 4928 dist gaussian")
            inst.command("timestep 1.0e-5")
            inst.command("run 50")
            return gather(inst, "v", 3), gather(inst, "d_rho")

    v1, r1 = state(False)
    v0, r0 = state(True)
    scale = np.abs(v0).max()
    assert scale > 0.0
    np.testing.assert_allclose(v1, v0, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(r1, r0, rtol=1e-13)


@pytest.mark.parametrize("eos,rho0,c0,extra,p_of", [
    ("tait", 1000.0, 10.0, "7.0 pb 30.0", lambda r: 10.0**2 * 1000.0 / 7.0 * ((r / 1000.0) ** 7 - 1) + 30.0),
    ("linear", 900.0, 5.0, "pb -2.0", lambda r: 25.0 * (r - 900.0) - 2.0),
])
def test_equation_of_state_per_type(lmp, eos, rho0, c0, extra, p_of):
    # two types with different materials: each particle's pressure follows its own type's law
    deck = lattice_deck(n=6, load=False).replace("create_box 1 box", "create_box 2 box")
    deck = deck.replace("mass 1 0.001", "mass * 0.001")
    deck = deck.replace("pair_coeff * * tait 1000.0 10.0 7.0 pb 50.0 mu 1.0e-3",
                        f"pair_coeff 1 1 {eos} {rho0} {c0} {extra}\npair_coeff 2 2 linear 1000.0 1.0")
    commands(lmp, deck)
    lmp.command("set atom 1*18 type 2")
    lmp.command("set atom 19*27 d_rho 1010.0")
    lmp.command("run 0")
    rho, p, t = gather(lmp, "d_rho"), gather(lmp, "d_p"), gather(lmp, "type")
    one = t == 1
    np.testing.assert_allclose(p[one], p_of(rho[one]), rtol=1e-13)
    np.testing.assert_allclose(p[~one], 1.0 * (rho[~one] - 1000.0), rtol=1e-13, atol=1e-12)
    assert np.ptp(rho[one]) > 0


@pytest.mark.parametrize("gamma", [7.0, 3.0, 1.0, 7.5])
@pytest.mark.parametrize("ntypes", [1, 2])
def test_tait_pressure_of_one_material(lmp, gamma, ntypes):
    # One Tait material for all particles (with two types of the same
    # coefficients too): the pressure loop then runs as one vector loop, with
    # x^gamma by repeated squaring for a whole gamma. It must follow
    # p = B ((rho/rho0)^gamma - 1) + pb, B = c0^2 rho0 / gamma: x^gamma has
    # at most ~4 roundings of eps against NumPy's pow, so |dp| <= 8 eps B x^gamma
    # (+ the rounding of pb).
    rho0, c0, pb = 1000.0, 10.0, 30.0
    deck = lattice_deck(n=6, load=False, eos=f"tait {rho0} {c0} {gamma} pb {pb} mu 1.0e-3")
    if ntypes == 2:
        deck = deck.replace("create_box 1 box", "create_box 2 box").replace("mass 1 0.001", "mass * 0.001")
    commands(lmp, deck)
    if ntypes == 2:
        lmp.command("set atom 1*18 type 2")
    rng = np.random.default_rng(3)
    for i in range(1, 37):
        lmp.command(f"set atom {i} d_rho {rho0 * (1.0 + 0.02 * (rng.random() - 0.5))}")
    lmp.command("run 0")
    rho, p = gather(lmp, "d_rho"), gather(lmp, "d_p")
    B, x = c0**2 * rho0 / gamma, rho / rho0
    expect = B * (x**gamma - 1.0) + pb
    eps = np.finfo(float).eps
    np.testing.assert_allclose(p, expect, rtol=0, atol=8 * eps * B * (x**gamma).max() + 2 * eps * pb)
    assert np.ptp(p) > 100 * 8 * eps * B   # pressures that differ, well above the tolerance


def channel(layers, h, tail):
    """A 2D channel of 10 fluid rows (dx = 1e-4) between `layers` rows of
    wall particles below and above, 8 columns, periodic along x."""
    return f"""
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p f p
lattice sq 1.0e-4 origin 0.5 0.5 0
region box block 0 8 -{layers} {10 + layers} -0.5 0.5
create_box 2 box
region fl block INF INF 0 10 INF INF
create_atoms 1 region fl
region wl block INF INF -{layers} 0 INF INF
create_atoms 2 region wl
region wh block INF INF 10 {10 + layers} INF INF
create_atoms 2 region wh
group fluid type 1
group walls type 2
mass * 1.0e-5
plugin load {PLUGIN}
neighbor 2.0e-5 bin
fix sph fluid sphgrid h {h}
fix drive fluid gravity 1.0e-4 vector 1 0 0
fix 2d all enforce2d
""" + tail


FREESLIP = channel(6, 2.0e-4, """
pair_style sphgrid wendland/c2 wall walls adami freeslip
pair_coeff * * tait 1000.0 0.0316 7.0 mu 1.0e-3
timestep 1.0e-3
dump d all custom 500 fs.dump id type y vx vy d_rho
dump_modify d format float %.17g
run 500
""")


def test_freeslip_walls_give_plug_flow(tmp_path):
    # Free-slip walls exert no shear: under a uniform body force F the whole
    # fluid accelerates as a plug, u = F t (the viscous term sees no velocity
    # difference). What remains is not shear: by the continuity equation,
    # drho_i/dt = sum_j m_j v_ij . grad W_ij = d/dt sum_walls m W_ij, so as the
    # fluid lattice slides over the wall lattice a fluid particle's density
    # changes by exactly the change of its wall kernel sum. Bound: the largest
    # such change over any shift s in [0, dx], computed here from the lattices
    # (x1.5 for the small transverse motion it drives); its pressure drives
    # acoustic transverse velocities below c0 times that bound.
    run_lmp(FREESLIP, tmp_path).ok()
    d = read_dump(tmp_path / "fs.dump")
    fluid = d["type"] == 1
    t = 500 * 1.0e-3
    np.testing.assert_allclose(d["vx"][fluid], 1.0e-4 * t, rtol=1e-5)
    dx, h, V = 1.0e-4, 2.0e-4, 1.0e-8
    wx, wy = np.meshgrid((np.arange(-8, 16) + 0.5) * dx, np.concatenate(
        [(np.arange(-6, 0) + 0.5) * dx, (np.arange(10, 16) + 0.5) * dx]))
    bound = 0.0
    for k in range(10):
        y0 = (k + 0.5) * dx
        sums = [V * kernel_w("wendland/c2", 2, np.hypot(wx - (0.5 * dx + s_), wy - y0), h).sum()
                for s_ in np.linspace(0.0, dx, 41)]
        bound = max(bound, np.ptp(sums))
    assert bound > 0.0
    assert np.abs(d["d_rho"][fluid] / 1000.0 - 1.0).max() <= 1.5 * bound
    assert np.abs(d["vy"][fluid]).max() <= 0.0316 * 1.5 * bound
    assert np.abs(d["vx"][~fluid]).max() == 0.0   # walls stay at rest


def test_noslip_walls_shear_the_same_channel(tmp_path):
    # the same channel with no-slip walls: the wall layer is slowed down
    # (the difference to the free-slip test is the wall condition alone)
    run_lmp(FREESLIP.replace("freeslip", "noslip"), tmp_path).ok()
    d = read_dump(tmp_path / "fs.dump")
    fluid = d["type"] == 1
    y, u = d["y"][fluid], d["vx"][fluid]
    assert u[y < 1e-4].mean() < 0.5 * u[np.abs(y - 5e-4) < 1e-4].mean()


# plain frozen walls: no wall keyword, the wall particles are simply not integrated
FROZEN = channel(5, 1.5e-4, """
pair_style sphgrid wendland/c2
pair_coeff * * tait 1000.0 0.0316 7.0 mu 1.0e-3
timestep 1.0e-3
dump d all custom 1400 fz.dump id type x y vx d_rho
dump_modify d format float %.17g
run 1400
""")


def test_frozen_walls(tmp_path):
    # Plain frozen wall particles (outside the fix group, no wall keyword):
    # they do not move, keep rho0, and the steady flow is the parabola of a
    # channel whose no-slip planes lie a fraction of dx inside the walls
    # (a known first-order wall error of frozen particles): fitted offset in (0, dx).
    run_lmp(FROZEN, tmp_path).ok()
    d = read_dump(tmp_path / "fz.dump")
    wall, fluid = d["type"] == 2, d["type"] == 1
    assert np.abs(d["vx"][wall]).max() == 0.0 and (d["d_rho"][wall] == 1000.0).all()
    y, u = d["y"][fluid], d["vx"][fluid]
    # t = 1.4 L^2/nu: steady (transient below 1e-5 u_max). u = F/(2 nu) (y + a)(L + a - y) for offset a
    F, nu, L, dx = 1.0e-4, 1.0e-6, 1.0e-3, 1.0e-4
    best = min(np.linspace(0.0, 2 * dx, 401),
               key=lambda a: ((F / (2 * nu) * (y + a) * (L + a - y) - u) ** 2).sum())
    assert 0.0 < best < dx, best
    assert y.min() > 0.0 and y.max() < L


def test_freeslip_walls_let_the_fluid_shear_decay(tmp_path):
    # Free-slip walls take no shear from the fluid, but the fluid shears
    # itself: u = U cos(pi y / L) between free-slip walls at y = 0 and L is a
    # mode of the channel (du/dy = 0 at both walls) and decays as
    # exp(-nu pi^2 t / L^2). Run to nu pi^2 t / L^2 = 0.5 (decay to 0.61).
    # The SPH viscous operator of Morris et al. (1997) underestimates k^2 by
    # O((k h)^2) (k h = 0.63 here, h = 2 dx) and the wall rows see part of
    # a kernel, so the decay is checked to 15 % of its exponent; a fluid that
    # did not shear itself (no viscous term between fluid particles) would
    # not decay at all.
    L, U, nu = 1.0e-3, 1.0e-4, 1.0e-6
    steps = 51
    deck = FREESLIP.replace("fix drive fluid gravity 1.0e-4 vector 1 0 0", "").replace(
        "run 500", f"run {steps}").replace("dump d all custom 500", f"dump d all custom {steps}")
    deck = deck.replace("timestep 1.0e-3", f"variable u atom {U}*cos(PI*y/{L})\nvelocity fluid set v_u 0 0\n"
                        "timestep 1.0e-3")
    run_lmp(deck, tmp_path).ok()
    d = read_dump(tmp_path / "fs.dump")
    fluid = d["type"] == 1
    assert np.unique(d["y"][fluid]).size >= 10
    c = np.cos(np.pi * d["y"][fluid] / L)
    amp = (d["vx"][fluid] * c).sum() / (c * c).sum()
    exponent = nu * np.pi ** 2 * steps * 1.0e-3 / L ** 2
    measured = -np.log(amp / U)
    assert abs(measured - exponent) <= 0.15 * exponent, (measured, exponent)
