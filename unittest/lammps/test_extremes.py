"""Extreme cases of the domain decomposition and of the geometry, as a user
runs them (`lmp`, under mpirun with SPHGRID_NP ranks for the tests marked
`mpi`): the dam break of examples/dambreak stays in its tank; ranks that own
no particle; particles that cross several subdomains in one run; one particle
in total; a periodic box one cell wide, which sees its own images; all
particles inside one cell."""

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import NP, PLUGIN, KERNELS, kernel_w, read_dump, run_lmp

EPS = np.finfo(float).eps
EXAMPLES = Path(os.environ.get("SPHGRID_EXAMPLES", Path(__file__).resolve().parents[2] / "examples"))

DUMP = ("dump d all custom {every} {file} id type x y xu yu vx vy fx fy d_rho d_drho d_p\n"
        "dump_modify d format float %.17g\n")


def thermo_table(out):
    """The thermo rows of the last run in a log, as a dict column -> array."""
    lines = out.splitlines()
    start = max(i for i, l in enumerate(lines) if l.split()[:1] == ["Step"])
    names = lines[start].split()
    rows = []
    for l in lines[start + 1:]:
        if l.startswith("Loop time"):
            break
        rows.append([float(v) for v in l.split()])
    rows = np.array(rows)
    return {n: rows[:, k] for k, n in enumerate(names)}


def nlocal_min(out):
    """Fewest particles a rank owned at the end of the last run ("Nlocal: ave max min")."""
    line = [l for l in out.splitlines() if l.startswith("Nlocal:")][-1]
    return float(line.split()[5])


# --- the dam break -----------------------------------------------------------

@pytest.mark.mpi
def test_dambreak_stays_in_its_tank(tmp_path):
    """examples/dambreak at N = 8 to t sqrt(g/H) = 2 (T = t sqrt(2g/a) = 4): the
    surge has hit the far wall (its front passes 3.95 a at T = 3.3 at N = 10,
    3.1 at N = 24) and runs up it. No particle is lost
    (thermo_modify lost error would stop the run), every fluid particle is
    inside the tank, and the front reached the far wall."""
    deck = (EXAMPLES / "dambreak" / "in.dambreak").read_text()
    deck += ("\nwrite_dump all custom end.dump id type x y vx vy d_rho modify format float %.17g\n"
             'print "END tH $(v_tH:%.9f) dtH $(dt/v_tunit:%.9g)"\n')
    v = {"plugin": PLUGIN, "N": 8, "tend": 2.0, "tankH": 4.0, "prefix": "db"}
    r = run_lmp(deck, tmp_path, np_=NP, variables=v, timeout=600).ok()
    d = read_dump(tmp_path / "end.dump")
    a, N, tankL, tankH = 0.146, 8, 4.0, 4.0
    nwall = int(np.ceil(2.0 * 1.5)) + 1
    nfluid = 2 * N * N
    nwalls = (int(tankL * N) + 2 * nwall) * nwall + 2 * nwall * int(tankH * N)
    assert len(d["id"]) == nfluid + nwalls, "particles lost"
    fl = d["type"] == 1
    assert fl.sum() == nfluid
    x, y = d["x"][fl], d["y"][fl]
    assert np.isfinite(x).all() and np.isfinite(y).all()
    # Through a wall means past its first layer of particles, half a spacing
    # behind the wall plane (x = 0, x = tankL a, y = 0). SPH walls are soft on
    # the scale of a spacing: between the plane and the first layer a fluid
    # particle has passed no wall particle. (With the deck's alpha 0.05 no fluid
    # particle of this run passes a wall plane, at N = 16 one gets 0.05 dx below
    # the floor; with alpha 0.1 one gets 0.20 dx past the left wall plane, none
    # at N = 16. The deck's own run, N = 24 to T = 6, has fluid 0.50 dx past the
    # right wall plane, at its first layer, and 0.35 dx below the floor.)
    dx = a / N
    assert x.min() > -0.5 * dx, "a fluid particle went through the left wall"
    assert x.max() < tankL * a + 0.5 * dx, "a fluid particle went through the right wall"
    assert y.min() > -0.5 * dx, "a fluid particle went through the bottom wall"
    assert y.max() < tankH * a, "a fluid particle left the tank over the top"
    end = r.out.split("END tH ")[1].split()
    t_end, dt_end = float(end[0]), float(end[2])
    # fix halt tests every 10 steps: the run ends within 10 steps after tend
    # (10 % for the change of the adaptive step over them)
    assert 2.0 <= t_end < 2.0 + 10 * 1.1 * dt_end, "the run must end at tend (fix halt)"
    # the front (the rightmost particle plus half a spacing, in units of a)
    # every 20 steps, from the deck's file
    front = np.loadtxt(tmp_path / "db.front")
    assert front[:, 2].max() > tankL - 1.0 / N, "the surge must reach the far wall"


# --- ranks that own nothing ----------------------------------------------------

BLOB = """
units si
dimension 2
atom_style atomic
atom_modify map array sort 100 0.0
boundary p p p
processors * 1 1
lattice sq 1.0e-3 origin 0.5 0.5 0.0
region box block 0 40 0 10 -0.5 0.5
create_box 1 box
region blob block 2 10 1 9 INF INF
create_atoms 1 region blob
mass 1 1.0e-3
plugin load PLUGIN
pair_style sphgrid wendland/c2 artificial 0.1 0.0
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0
neighbor 1.3e-4 bin
fix sph all sphgrid h 1.3e-3
fix 2d all enforce2d
# a rigid rotation of the blob, 0.05 c0 at its edge: it spins, its free
# surface expands under the pressure that builds up
variable vx atom -12.5*(y-5.0e-3)
variable vy atom 12.5*(x-6.0e-3)
velocity all set v_vx v_vy 0.0 units box
timestep 2.0e-5
"""


@pytest.mark.mpi
def test_empty_ranks_give_the_serial_result(tmp_path):
    # All particles are in x < 10 of a box 40 long split along x (processors
    # * 1 1): on 2 to 4 ranks all but the first own nothing and hold at most
    # ghosts. Ranks change only the order of the pair sums, eps per operation;
    # the flow is viscous (nu h^-2 dt = 0.012 per step) so differences do not
    # grow exponentially: after n steps with ~20 neighbours they stay below
    # n * 20 * eps * scale, x10 margin (as test_parallel.py's rank invariance).
    nsteps = 200
    deck = BLOB.replace("PLUGIN", PLUGIN) + DUMP.format(every=nsteps, file="blob.dump") + f"run {nsteps}\n"
    serial = run_lmp(deck, tmp_path / "np1", np_=1).ok()
    par = run_lmp(deck, tmp_path / f"np{NP}", np_=NP).ok()
    if NP > 1:
        assert nlocal_min(par.out) == 0.0, "the test needs ranks that own no particle"
    assert nlocal_min(serial.out) == 64.0
    a, b = read_dump(tmp_path / "np1" / "blob.dump"), read_dump(tmp_path / f"np{NP}" / "blob.dump")
    assert len(b["id"]) == 64 and (a["id"] == b["id"]).all(), "particles lost"
    vscale = 12.5 * 5.0e-3
    assert np.abs(a["vx"]).max() > 0.1 * vscale and np.abs(a["d_rho"] - 1000.0).max() > 0.0
    bound_v = 10 * nsteps * 20 * EPS * vscale
    # positions: x += dt v each step, so dt * (the velocity bound) per step,
    # plus the rounding of the sums, eps |x| per step
    bound_x = nsteps * 2.0e-5 * bound_v + 10 * nsteps * EPS * 0.04
    for k in ("vx", "vy"):
        assert np.abs(a[k] - b[k]).max() <= bound_v, k
    for k in ("x", "y"):
        assert np.abs(a[k] - b[k]).max() <= bound_x, k
    np.testing.assert_allclose(a["d_rho"], b["d_rho"], rtol=10 * nsteps * 20 * EPS)


# --- particles that cross several subdomains in one run -------------------------

JET = """
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
lattice sq 1.0e-3 origin 0.5 0.5 0.0
region box block 0 20 0 20 -0.5 0.5
create_box 1 box
region jet block 1 5 2 5 INF INF
create_atoms 1 region jet
mass 1 1.0e-3
plugin load PLUGIN
pair_style sphgrid wendland/c2 artificial 0.1 0.1
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid h 1.3e-3 adaptive yes
fix 2d all enforce2d
velocity all set 50.0 35.0 0.0 units box
thermo 50
thermo_style custom step time atoms f_sph[4]
thermo_modify format float %.17g
"""


@pytest.mark.mpi
def test_jet_crosses_subdomains_ballistically(tmp_path):
    # A 4 x 3 block at 5 c0 (50, 35 m/s) travels 2.3 box lengths diagonally
    # through the periodic box, through every rank's subdomain and across the
    # periodic boundaries, migrating every few steps. Uniform velocity and
    # rho = rho0 make every pair term exactly zero (p(rho0) = 0, v_ij = 0), so
    # the motion is exactly ballistic if the ghosts carry the right velocities
    # and no particle is lost: velocities and densities stay bit for bit,
    # positions are x0 + v t up to the rounding of n additions, n eps |x| each.
    nsteps = 200
    deck = JET.replace("PLUGIN", PLUGIN) + DUMP.format(every=nsteps, file="jet.dump")
    deck = deck.replace("dump d", "write_dump all custom start.dump id x y modify format float %.17g\ndump d", 1)
    r = run_lmp(deck + f"run {nsteps}\n", tmp_path, np_=NP).ok()
    d, d0 = read_dump(tmp_path / "jet.dump"), read_dump(tmp_path / "start.dump")
    assert len(d["id"]) == 12, "particles lost"
    t = thermo_table(r.out)["Time"][-1]
    L = 0.02
    assert 50.0 * t > 1.5 * L, "the jet must cross the box more than once"
    assert (d["vx"] == 50.0).all() and (d["vy"] == 35.0).all()
    assert (d["fx"] == 0.0).all() and (d["fy"] == 0.0).all() and (d["d_rho"] == 1000.0).all()
    bound = 10 * nsteps * EPS * (L + 50.0 * t)
    assert np.abs(d["xu"] - (d0["x"] + 50.0 * t)).max() <= bound
    assert np.abs(d["yu"] - (d0["y"] + 35.0 * t)).max() <= bound


# --- one particle in total ------------------------------------------------------

ONE = """
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p f p
region box block 0 0.02 0 0.02 -5e-4 5e-4 units box
create_box 1 box
create_atoms 1 single 0.002 0.003 0.0 units box
mass 1 1.0e-3
plugin load PLUGIN
pair_style sphgrid wendland/c2 artificial 0.1 0.1 DENSITY
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid h 1.3e-3 adaptive yes densitylimit 0.9
fix 2d all enforce2d
velocity all set 30.0 20.0 0.0 units box
thermo 100
thermo_style custom step time atoms
thermo_modify format float %.17g
"""


@pytest.mark.mpi
@pytest.mark.parametrize("density", ["continuity", "summation"])
def test_one_particle(density, tmp_path):
    # Alone, a particle has no neighbour: zero force, zero density rate, and
    # with summation its density is the self term m W(0, h). It moves
    # ballistically across the box (and the subdomains: the others are
    # empty), with no NaN.
    nsteps = 60
    deck = ONE.replace("PLUGIN", PLUGIN).replace("DENSITY", f"density {density}")
    deck += DUMP.format(every=nsteps, file="one.dump") + f"run {nsteps}\n"
    r = run_lmp(deck, tmp_path, np_=NP).ok()
    d = read_dump(tmp_path / "one.dump")
    assert len(d["id"]) == 1
    assert d["fx"][0] == 0.0 and d["fy"][0] == 0.0 and d["d_drho"][0] == 0.0
    assert d["vx"][0] == 30.0 and d["vy"][0] == 20.0
    rho = 1000.0 if density == "continuity" else 1.0e-3 * kernel_w("wendland/c2", 2, 0.0, 1.3e-3)
    assert d["d_rho"][0] == pytest.approx(rho, rel=1e-14)
    assert np.isfinite(d["d_p"][0])
    t = thermo_table(r.out)["Time"][-1]
    assert 30.0 * t > 0.01, "the particle must cross half the box"
    np.testing.assert_allclose([d["xu"][0], d["yu"][0]], [0.002 + 30.0 * t, 0.003 + 20.0 * t],
                               rtol=0, atol=10 * nsteps * EPS * 0.02)


# --- a periodic box one cell wide ---------------------------------------------

def thin_deck(ny, copies, seed=7):
    """10 x ny perturbed lattice (spacing 1e-3) with random velocities and
    densities, repeated `copies` times along y in a periodic box: the same
    periodic system for every `copies`."""
    rng = np.random.default_rng(seed)
    dx = 1.0e-3
    gx, gy = np.meshgrid(np.arange(10) + 0.5, np.arange(ny) + 0.5, indexing="ij")
    x = (gx.ravel() + rng.uniform(-0.2, 0.2, gx.size)) * dx
    y = (gy.ravel() + rng.uniform(-0.2, 0.2, gy.size)) * dx
    v = rng.normal(0.0, 1.0, (gx.size, 2))
    rho = 1000.0 * (1.0 + 0.01 * rng.normal(0.0, 1.0, gx.size))
    lines = [f"""
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
region box block 0 {10 * dx} 0 {copies * ny * dx} -5e-4 5e-4 units box
create_box 1 box
mass 1 1.0e-3
plugin load {PLUGIN}
pair_style sphgrid wendland/c2 artificial 0.1 0.1
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid h 1.3e-3
fix 2d all enforce2d"""]
    n = gx.size
    for k in range(copies):
        for i in range(n):
            lines.append(f"create_atoms 1 single {x[i]:.17g} {y[i] + k * ny * dx:.17g} 0.0 units box")
    for k in range(copies):
        for i in range(n):
            lines.append(f"set atom {k * n + i + 1} vx {v[i, 0]:.17g} vy {v[i, 1]:.17g} d_rho {rho[i]:.17g}")
    lines.append("""compute nb all sphgrid/atom neighbors
dump d all custom 1 thin.dump id x y vx vy fx fy d_rho d_drho d_p c_nb
dump_modify d format float %.17g
run 0
""")
    return "\n".join(lines)


def dW_bounds(kernel, h):
    """max |dW/dr| and max |dW/dr| / r of the 2D kernel (finite differences on a fine grid)."""
    kappa = KERNELS[kernel][0]
    r = np.linspace(1e-6, kappa, 200001) * h
    dw = np.abs(np.gradient(kernel_w(kernel, 2, r, h), r))
    return dw.max(), (dw / r).max()


@pytest.mark.mpi
@pytest.mark.parametrize("ny", [3, 2])
def test_box_one_cell_wide_sees_its_images(ny, tmp_path):
    # Along y the box is ny = 3 spacings, barely more than the list cut-off
    # 2.6 + 0.13 spacings (one bin across), or ny = 2, less than the support:
    # every particle then interacts with its own periodic image and with two
    # images of some neighbours. The same particles repeated 4 times along y
    # are the same periodic system, so forces and density rates per particle
    # must be equal, up to the order of the pair sums.
    run_lmp(thin_deck(ny, 1), tmp_path / "small", np_=NP).ok()
    run_lmp(thin_deck(ny, 4), tmp_path / "big", np_=NP).ok()
    a, b = read_dump(tmp_path / "small" / "thin.dump"), read_dump(tmp_path / "big" / "thin.dump")
    n = len(a["id"])
    assert n == 10 * ny and len(b["id"]) == 4 * n
    # A sum of K terms in another order differs by at most K eps sum|term|
    # <= K^2 eps max|term|, x10 margin. Per unit mass, with mu_ij <= 5 |v_ij|
    # (the max of h r / (r^2 + 0.01 h^2)):
    #   pressure + artificial: m (2 |p|max / rho_min^2 + (alpha c 5 v + beta 25 v^2) / rho_min) |W'|max
    #   Morris viscosity:      m 2 mu / rho_min^2 max(|W'| / r) v
    #   density rate:          m v |W'|max,       v = the largest |v_ij|
    m, mu, h, alpha, beta = 1.0e-3, 1.0e-3, 1.3e-3, 0.1, 0.1
    K = a["c_nb"].max()
    assert a["c_nb"].min() > 4 * ny, "periodic images must be neighbours"
    dwmax, dwr = dW_bounds("wendland/c2", h)
    rho_min, pmax = a["d_rho"].min(), np.abs(a["d_p"]).max()
    c = 10.0 * (a["d_rho"].max() / 1000.0) ** 3
    vij = 2.0 * np.hypot(a["vx"], a["vy"]).max()
    term_a = (m * (2 * pmax / rho_min**2 + (alpha * c * 5 * vij + beta * 25 * vij**2) / rho_min) * dwmax
              + m * 2 * mu / rho_min**2 * dwr * vij)
    bound_f = 10 * K**2 * EPS * term_a * m          # force = mass x acceleration
    bound_rho = 10 * K**2 * EPS * m * vij * dwmax
    assert np.abs(a["fx"]).max() > 1e6 * bound_f, "the test needs forces"
    for k in range(4):
        sl = slice(k * n, (k + 1) * n)      # copy k: ids k n + 1 ... (k + 1) n
        assert (b["c_nb"][sl] == a["c_nb"]).all()
        for col in ("fx", "fy"):
            assert np.abs(b[col][sl] - a[col]).max() <= bound_f, col
        assert np.abs(b["d_drho"][sl] - a["d_drho"]).max() <= bound_rho


# --- all particles inside one cell ----------------------------------------------

CLUSTER = """
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
region box block 0 0.02 0 0.02 -5e-4 5e-4 units box
create_box 1 box
ATOMS
mass 1 4.0e-5
plugin load PLUGIN
pair_style sphgrid wendland/c2 artificial 0.1 0.1
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid h 1.3e-3 adaptive yes
fix 2d all enforce2d
velocity all create 1.0e15 9 dist gaussian mom yes loop geom
variable px equal mass(all)*vcm(all,x)
variable py equal mass(all)*vcm(all,y)
thermo 20
thermo_style custom step time atoms v_px v_py f_sph[4]
thermo_modify format float %.17g
"""


def cluster_atoms(coincident):
    """8 x 8 particles 0.2 spacings apart around the box centre, and with
    `coincident` one more exactly on top of the first."""
    pts = [(0.0093 + 2.0e-4 * i, 0.0093 + 2.0e-4 * j) for i in range(8) for j in range(8)]
    if coincident:
        pts.append(pts[0])
    return "\n".join(f"create_atoms 1 single {x!r} {y!r} 0.0 units box" for x, y in pts)


@pytest.mark.mpi
@pytest.mark.parametrize("coincident", [False, True])
def test_all_particles_inside_one_cell(coincident, tmp_path):
    # 8 x 8 particles 0.2 spacings apart (or with one more particle exactly
    # on top of another): all within 0.8 of the support of each other, in the
    # middle of the box, where the subdomains of 2 x 2 ranks meet. They start
    # at rho0 (the mass is rho0 (0.2 dx)^2), at 0.002 c0, so the pressure
    # builds up as the cluster moves; the run must
    # stay finite and conserve momentum: |P(t) - P(0)| <= n eps (sum|m v| +
    # dt sum|f|) x 100 (test_physics.py's argument), here with the sums taken
    # at the end.
    nsteps = 200
    deck = CLUSTER.replace("PLUGIN", PLUGIN).replace("ATOMS", cluster_atoms(coincident))
    deck += DUMP.format(every=nsteps, file="c.dump") + f"run {nsteps}\n"
    r = run_lmp(deck, tmp_path, np_=NP).ok()
    d = read_dump(tmp_path / "c.dump")
    assert len(d["id"]) == 64 + coincident
    for k in ("x", "y", "vx", "vy", "fx", "fy", "d_rho", "d_p"):
        assert np.isfinite(d[k]).all(), k
    th = thermo_table(r.out)
    m = 4.0e-5
    dt = th["f_sph[4]"].max()
    scale = m * (np.abs(d["vx"]).sum() + np.abs(d["vy"]).sum()) + dt * (np.abs(d["fx"]).sum() + np.abs(d["fy"]).sum())
    assert np.abs(d["fx"]).sum() > 0.0, "the test needs forces"
    for k in ("v_px", "v_py"):
        assert np.abs(th[k] - th[k][0]).max() <= 100 * nsteps * EPS * scale, k
