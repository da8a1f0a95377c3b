"""The optional terms of issue #17 against exact results.

Density diffusion (pair_style sphgrid diffusion, sphgrid_diffusion.h):
- antuono leaves any linear field alone exactly (its renormalised gradient
  is exact for a linear field), where molteni does not (at a free boundary
  the kernel is cut and its term is of the size of the gradient);
- fourtakas's rate is its formula with the local hydrostatic gradient
  G_i = rho_i g / c_i^2 (linear and Tait laws), and on the exact hydrostatic
  profile of either law it is the trapezoidal rule's error, s^2/12 of
  molteni's pair terms (s = g.r / c^2);
- every model conserves sum_i V_i drho_i (the pair terms are antisymmetric).
Particle shifting (pair_style sphgrid shifting sun A, sphgrid_shifting.h):
- the shift of one displaced particle in a lattice equals the formula of Sun
  et al. 2017 evaluated here in NumPy; a perfect lattice is not shifted;
- on the free surface of a perfect lattice slab the shift has no normal part.
Each test measures with v = 0 (diffusion: drho is then the diffusion alone)
or a uniform v (shifting: no force acts on a lattice at p = 0).
"""

import ctypes

import numpy as np
import pytest

from conftest import gather, new_lammps

EPS = np.finfo(float).eps
DX = 1.0e-3
RHO0, C0 = 1000.0, 10.0


def commands(inst, text):
    for line in text.strip().splitlines():
        if line.strip():
            inst.command(line)


def scatter(inst, name, values, count=1):
    a = np.ascontiguousarray(np.asarray(values, dtype=float).ravel())
    inst.scatter(name, 1, count, a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))


def slab_deck(dim, n, pair, boundary, hdx=1.3, perturb=0.0, ntypes=1, masses=None, seed=4, eos="linear"):
    """n^dim particles of spacing DX; free boundaries where boundary says f
    (the box then reaches 3 spacings past the particles)."""
    lat = "sq" if dim == 2 else "sc"
    b = boundary.split()
    lo = ["0"] * 3
    hi = [str(n)] * 3
    if dim == 2:
        lo[2], hi[2] = "-0.5", "0.5"
    box = []
    for k in range(3):
        if b[k] == "f" and not (dim == 2 and k == 2):
            box.append(f"-3 {n + 3}")
        else:
            box.append(f"{lo[k]} {hi[k]}")
    masses = masses or [RHO0 * DX**dim] * ntypes
    lines = f"""
units si
dimension {dim}
atom_style atomic
atom_modify map array
boundary {boundary}
lattice {lat} {DX}
region box block {box[0]} {box[1]} {box[2]}
region fill block 0 {n} 0 {n} {"-0.5 0.5" if dim == 2 else f"0 {n}"}
create_box {ntypes} box
create_atoms 1 region fill
"""
    for t, m in enumerate(masses, 1):
        lines += f"mass {t} {m}\n"
    if ntypes > 1:
        lines += f"set type 1 type/fraction 2 0.5 {seed}\n"
    lines += f"""
pair_style sphgrid wendland/c2 {pair}
pair_coeff * * {eos} {RHO0} {C0}{" 7.0" if eos == "tait" else ""}
neighbor {0.1 * hdx * DX} bin
fix sph all sphgrid h {hdx * DX}
"""
    if perturb > 0.0:
        lines += f"displace_atoms all random {perturb * DX} {perturb * DX} {0 if dim == 2 else perturb * DX} {seed} units box\n"
    return lines


def drho_of(lmp, dim, n, pair, boundary, rho_of_x, perturb=0.15, **kw):
    commands(lmp, slab_deck(dim, n, pair, boundary, perturb=perturb, **kw))
    x = gather(lmp, "x", 3)
    scatter(lmp, "d_rho", rho_of_x(x))
    lmp.command("run 0")
    return x, gather(lmp, "d_drho")


@pytest.mark.parametrize("dim", [2, 3])
def test_antuono_keeps_a_linear_density(dim):
    # rho = rho0 (1 + G.x), steep enough that molteni's term at the cut kernel
    # of the free boundary is large. In antuono's bracket
    # (rho_j - rho_i) - G.(x_j - x_i) the two parts cancel exactly but for
    # rounding, ~4 eps rho0 per pair against molteni's |G| r >= |G| dx/2: its
    # drho must be below 8 eps rho0 / (|G| dx) times molteni's largest, times
    # the neighbours (~ (2 kappa hdx)^dim) for the sum's rounding.
    n = 10 if dim == 2 else 7
    G = np.zeros(3)
    G[dim - 1] = -1.0e4                       # kg/m^4: 10 % of rho0 over the slab
    boundary = "p f p" if dim == 2 else "p p f"

    def field(x):
        return RHO0 + x @ G

    res = {}
    for model in ("molteni", "antuono"):
        with new_lammps() as inst:
            res[model] = drho_of(inst, dim, n, f"diffusion {model} 0.1", boundary, field)[1]
    big = np.abs(res["molteni"]).max()
    assert big > 0.0, "molteni must see the cut kernel: the test needs a non-zero reference"
    nneigh = (2 * 2 * 1.3 + 1) ** dim
    bound = 8 * EPS * RHO0 / (np.linalg.norm(G) * DX) * big * nneigh
    assert np.abs(res["antuono"]).max() <= bound
    assert bound < 1e-6 * big     # the bound is far below what molteni gives


def hydrostatic_rho(eos, gx):
    """The exact hydrostatic density of the law for the potential gx = g.x
    (rho0 at gx = 0): dp = rho g.dx with dp = c^2 drho, c^2 = c0^2 for the
    linear law and c0^2 (rho/rho0)^(gamma-1) for Tait (gamma 7)."""
    if eos == "linear":
        return RHO0 * np.exp(gx / C0**2)
    return RHO0 * (1.0 + 6.0 * gx / C0**2) ** (1.0 / 6.0)


def diffusion_pairs(x, rho, dim, h, box, periodic, G=None):
    """Per pair (i < j inside the support of Wendland C2, h one for all, the
    minimum image along the periodic axes): i, j, x_i - x_j, F = dW/dr / r,
    and the bracket of sphgrid_diffusion.h, (rho_j - rho_i) + (G_i + G_j)/2 .
    (x_i - x_j) (molteni's with G None)."""
    n = len(x)
    ii, jj = np.triu_indices(n, 1)
    d = x[ii, :dim] - x[jj, :dim]
    for k in range(dim):
        if periodic[k]:
            d[:, k] -= box[k] * np.round(d[:, k] / box[k])
    r = np.sqrt((d**2).sum(axis=1))
    keep = r < 2.0 * h
    ii, jj, d, r = ii[keep], jj[keep], d[keep], r[keep]
    _, F = wendland_c2(dim, r, h)
    b = rho[jj] - rho[ii]
    if G is not None:
        b = b + 0.5 * ((G[ii, :dim] + G[jj, :dim]) * d).sum(axis=1)
    return ii, jj, F, b


@pytest.mark.parametrize("dim,eos", [(2, "linear"), (2, "tait"), (3, "tait")])
def test_fourtakas_is_its_formula_with_the_local_hydrostatic_gradient(dim, eos):
    # v = 0: drho is the diffusion alone,
    #   drho_i = sum_j -2 delta c0 h b_ij F_ij V_j,  drho_j -= the same with V_i,
    # b the bracket with G_i = rho_i g / c_i^2 (sphgrid_diffusion.h), on a
    # perturbed slab with free top and bottom and a density that is neither
    # uniform nor hydrostatic. The plugin's sum and the one here differ by the
    # rounding of the sums: eps times the sum of |terms| times the neighbours
    # (margin 10). Then, on the exact hydrostatic profile of the law, every
    # pair's bracket is the trapezoidal rule's error of the profile,
    # -(x_j - x_i)^3 G''/12: for rho ~ (1 + b y)^(1/k) (Tait, k = gamma - 1;
    # the exponential of the linear law is k -> 0) G''/G = (k-1)(2k-1) (G/rho)^2,
    # so |b| <= c s^2/12 (1 + s) |rho_j - rho_i|, s = |g.(x_j - x_i)| / c^2 < 0.1,
    # c = (k-1)(2k-1): 1 (linear), 55 (gamma 7). drho_i is below
    # c (s_max^2/12)(1 + s_max) times the sum of molteni's |terms|.
    n = 10 if dim == 2 else 6
    hdx, delta = 1.3, 0.1
    h = hdx * DX
    g = np.zeros(3)
    g[dim - 1] = -1.0e3
    boundary = "p f p" if dim == 2 else "p p f"
    periodic = [True] * 3
    periodic[dim - 1] = False
    box = np.array([n * DX] * 3)
    accel = " ".join(str(v) for v in g)
    rng = np.random.default_rng(11)
    nneigh = (2 * 2 * hdx + 1) ** dim

    def local_G(rho):
        c2 = C0**2 if eos == "linear" else C0**2 * (rho / RHO0) ** 6
        return (rho / c2)[:, None] * g[None, :]

    def predicted(x, rho, G):
        V = RHO0 * DX**dim / rho
        ii, jj, F, b = diffusion_pairs(x, rho, dim, h, box, periodic, G)
        a = -2.0 * delta * C0 * h * b * F
        out = np.zeros(len(x))
        np.add.at(out, ii, V[jj] * a)
        np.add.at(out, jj, -V[ii] * a)
        size = np.zeros(len(x))
        np.add.at(size, ii, np.abs(V[jj] * a))
        np.add.at(size, jj, np.abs(V[ii] * a))
        return out, size

    for profile in ("noisy", "hydrostatic"):
        with new_lammps() as inst:
            def field(x):
                rho = hydrostatic_rho(eos, x @ g)
                if profile == "noisy":
                    rho = rho * (1.0 + 0.01 * rng.standard_normal(len(x)))
                return rho

            commands(inst, slab_deck(dim, n, f"diffusion fourtakas {delta} accel {accel}", boundary,
                                     hdx=hdx, perturb=0.15, eos=eos))
            x = gather(inst, "x", 3)
            rho = field(x)
            scatter(inst, "d_rho", rho)
            inst.command("run 0")
            drho = gather(inst, "d_drho")
        expected, size = predicted(x, rho, local_G(rho))
        if profile == "noisy":
            assert np.abs(expected).max() > 1e-3 * size.max()
            assert np.abs(drho - expected).max() <= 10 * EPS * nneigh * size.max()
        else:
            s_max = np.abs(g).max() * 2.0 * h / C0**2 * (1.0 if eos == "linear" else (rho.min() / RHO0) ** -6)
            assert s_max < 0.1
            _, molteni = predicted(x, rho, None)
            c = 1.0 if eos == "linear" else 5.0 * 11.0
            bound = c * (s_max**2 / 12.0) * (1.0 + s_max) * molteni + 10 * EPS * nneigh * size.max()
            assert np.all(np.abs(drho) <= bound)
            # the constant G = rho0 g / c0^2 of the surface leaves much more
            const = np.tile(RHO0 / C0**2 * g, (len(x), 1))
            old, _ = predicted(x, rho, const)
            assert np.abs(old).max() > 10 * np.abs(drho).max()


@pytest.mark.parametrize("model", ["molteni", "antuono", "fourtakas"])
@pytest.mark.parametrize("dim,varh,ntypes", [(2, False, 1), (2, True, 2), (3, False, 1), (3, True, 2)])
def test_diffusion_conserves_the_volume_weighted_rate(lmp, model, dim, varh, ntypes):
    # Each pair adds V_j a to i and -V_i a to j, so sum_i V_i drho_i is zero
    # but for the rounding of the sums: ~eps sum_i |V_i drho_i| times the
    # neighbours of a particle (margin 10).
    n = 9 if dim == 2 else 6
    masses = [RHO0 * DX**dim, 1.3 * RHO0 * DX**dim][:ntypes]
    extra = f"diffusion {model} 0.1" + (" accel 0 -9.81 0" if model == "fourtakas" else "")
    commands(lmp, slab_deck(dim, n, extra, "p p p", perturb=0.2, ntypes=ntypes, masses=masses))
    rng = np.random.default_rng(3)
    nat = lmp.get_natoms()
    rho = RHO0 * (1.0 + 0.01 * rng.standard_normal(nat))
    scatter(lmp, "d_rho", rho)
    if varh:
        scatter(lmp, "d_h", 1.3 * DX * (1.0 + 0.5 * rng.random(nat)))
    lmp.command("run 0")
    drho = gather(lmp, "d_drho")
    types = gather(lmp, "type").astype(int)
    V = np.array(masses)[types - 1] / rho
    assert np.abs(drho).max() > 0.0
    nneigh = (2 * 2 * 1.95 + 1) ** dim
    assert abs((V * drho).sum()) <= 10 * EPS * nneigh * np.abs(V * drho).sum()


# --- particle shifting ------------------------------------------------------

def wendland_c2(dim, r, h):
    """W and dW/dr / r of the Wendland C2 kernel of support 2h (Wendland 1995;
    sigma 7/(4 pi) in 2d, 21/(16 pi) in 3d: doc/src/pair_sphgrid.rst)."""
    sigma = 7.0 / (4.0 * np.pi) if dim == 2 else 21.0 / (16.0 * np.pi)
    q = r / h
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    w = sigma / h**dim * t**4 * (2.0 * q + 1.0)
    f = sigma / h**(dim + 2) * (-5.0) * t**3
    return w, f


def shift_formula(x, i, dim, h, box, A, U, R=0.2):
    """u_s of particle i by Sun et al. 2017 (sphgrid_shifting.h) on a periodic box."""
    d = x[i, :dim] - x[:, :dim]
    d -= box[:dim] * np.round(d / box[:dim])
    r = np.sqrt((d**2).sum(axis=1))
    inside = (r < 2.0 * h) & (np.arange(len(x)) != i)
    w, f = wendland_c2(dim, r[inside], h)
    wdx, _ = wendland_c2(dim, np.array([DX]), h)
    V = DX**dim                 # rho = rho0 everywhere
    s = ((1.0 + R * (w / wdx[0])**4) * f)[:, None] * d[inside] * V
    return -A * U * h * s.sum(axis=0)


def run_displaced_lattice(lmp, dim, n, pair, U, dt):
    """A periodic n^dim lattice at rho0 (p = 0: no force) with pair_style
    sphgrid's options pair, moving uniformly with U along x, the particle k
    in the middle displaced by 0.2 dx toward its +x neighbour; one step of
    dt. Returns x0, k, x1, v1 and u_s = (x1 - x0) / dt - U, the shift of the
    drift."""
    commands(lmp, slab_deck(dim, n, pair, "p p p"))
    x0 = gather(lmp, "x", 3)
    k = n // 2 * (1 + n + (n * n if dim == 3 else 0))     # a particle inside
    x0[k, 0] += 0.2 * DX
    scatter(lmp, "x", x0, 3)
    scatter(lmp, "v", np.tile([U, 0.0, 0.0], (len(x0), 1)), 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 1")
    x1, v1 = gather(lmp, "x", 3), gather(lmp, "v", 3)
    return x0, k, x1, v1, (x1 - x0) / dt - np.array([U, 0.0, 0.0])


@pytest.mark.parametrize("dim", [2, 3])
def test_shift_of_a_displaced_particle_is_suns(lmp, dim):
    # A periodic lattice at rho0 (p = 0: no force) moving uniformly with U,
    # one particle displaced by 0.2 dx: after one step every particle moved by
    # dt (U + u_s); u_s is 0 on the lattice far from it and Sun's formula at it
    # (to the rounding of the sums relative to the single terms, 1e-10).
    n = 8 if dim == 2 else 6
    A, U, dt, h = 4.0, 1.0, 1.0e-6, 1.3 * DX
    x0, k, _, _, us = run_displaced_lattice(lmp, dim, n, f"shifting sun {A}", U, dt)
    box = np.array([n * DX] * 3)
    expected = shift_formula(x0, k, dim, h, box, A, U)
    assert np.linalg.norm(expected) > 1e-3 * U          # a shift that matters
    assert expected[0] < 0.0                              # back, away from the neighbour it approached
    np.testing.assert_allclose(us[k, :dim], expected, rtol=1e-6, atol=1e-9 * np.linalg.norm(expected))
    # far from it (beyond the support of the displaced particle) no shift
    d = x0[:, :dim] - x0[k, :dim]
    d -= box[:dim] * np.round(d / box[:dim])
    far = np.sqrt((d**2).sum(axis=1)) > 2.0 * h + 0.3 * DX
    assert np.abs(us[far]).max() <= 1e-9 * np.linalg.norm(expected)


@pytest.mark.parametrize("dim", [2, 3])
def test_free_surface_shift_is_tangential(lmp, dim):
    # A perfect lattice slab with free top and bottom surfaces, moving with a
    # uniform U along the surface: inside, s = 0 by symmetry; on the surfaces s
    # points into the fluid (along the normal) and Sun's shift would move the
    # surface rows outward by A U h |s| dt, but only the tangential part is
    # kept, which is 0. So no particle moves but for U dt.
    n = 8 if dim == 2 else 6
    A, U, dt, h = 4.0, 1.0, 1.0e-6, 1.3 * DX
    boundary = "p f p" if dim == 2 else "p p f"
    commands(lmp, slab_deck(dim, n, f"shifting sun {A}", boundary))
    x0 = gather(lmp, "x", 3)
    scatter(lmp, "v", np.tile([U, 0.0, 0.0], (len(x0), 1)), 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 1")
    us = (gather(lmp, "x", 3) - x0) / dt - np.array([U, 0.0, 0.0])
    # Sun's unprojected shift of a surface particle, for scale
    _, f = wendland_c2(dim, np.array([DX]), h)
    normal_scale = A * U * h * abs(f[0]) * DX * DX**dim     # one neighbour's share: a lower bound
    assert np.abs(us).max() <= 1e-8 * normal_scale


@pytest.mark.parametrize("dim", [2, 3])
def test_shift_is_capped(lmp, dim):
    # The displaced particle of test_shift_of_a_displaced_particle_is_suns
    # with a cap (shifting sun A max F) midway between its shift of the step
    # and the largest of the others': it moves by the cap F dx along Sun's
    # direction, and every other particle,
    # whose shift is below the cap, by Sun's formula as without it.
    n = 8 if dim == 2 else 6
    A, U, dt, h = 4.0, 1.0, 1.0e-6, 1.3 * DX
    box = np.array([n * DX] * 3)
    k = n // 2 * (1 + n + (n * n if dim == 3 else 0))
    commands(lmp, slab_deck(dim, n, f"shifting sun {A}", "p p p"))
    x0 = gather(lmp, "x", 3)
    x0[k, 0] += 0.2 * DX
    expected = shift_formula(x0, k, dim, h, box, A, U)
    shift = dt * np.linalg.norm(expected)
    others = max(np.linalg.norm(shift_formula(x0, j, dim, h, box, A, U)) for j in range(len(x0)) if j != k)
    F = 0.5 * (shift + dt * others) / DX
    assert dt * others < F * DX < shift          # the cap binds at k alone
    lmp.command(f"pair_style sphgrid wendland/c2 shifting sun {A} max {float(F)!r}")
    lmp.command(f"pair_coeff * * linear {RHO0} {C0}")
    scatter(lmp, "x", x0, 3)
    scatter(lmp, "v", np.tile([U, 0.0, 0.0], (len(x0), 1)), 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 1")
    us = (gather(lmp, "x", 3) - x0) / dt - np.array([U, 0.0, 0.0])
    # (the rounding of x + dt u: 1e-16 of x over dt u)
    tol = 1e-15 * np.abs(x0).max() / (F * DX)
    np.testing.assert_allclose(us[k, :dim] * dt, F * DX * expected / np.linalg.norm(expected), rtol=max(tol, 1e-9),
                               atol=max(tol, 1e-9) * F * DX)
    j = (k + 1) % len(x0)                # the neighbour it approached: uncapped
    np.testing.assert_allclose(us[j, :dim], shift_formula(x0, j, dim, h, box, A, U), rtol=1e-6,
                               atol=1e-9 * np.linalg.norm(expected))


def test_surface_no_shifts_a_surface_outward(lmp):
    # The free-surface slab of test_free_surface_shift_is_tangential with
    # surface no: the surface rows keep Sun's whole shift, which points out of
    # the fluid (s points into it), and the middle rows, whose kernels are
    # full, do not move; the cap (max 1) does not bind.
    n, A, U, dt, h = 8, 4.0, 1.0, 1.0e-6, 1.3 * DX
    commands(lmp, slab_deck(2, n, f"shifting sun {A} surface no max 1", "p f p"))
    x0 = gather(lmp, "x", 3)
    scatter(lmp, "v", np.tile([U, 0.0, 0.0], (len(x0), 1)), 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 1")
    us = (gather(lmp, "x", 3) - x0) / dt - np.array([U, 0.0, 0.0])
    y = x0[:, 1]
    top, bottom = y > y.max() - 0.5 * DX, y < y.min() + 0.5 * DX
    middle = np.abs(y - 0.5 * (y.max() + y.min())) < 0.6 * DX
    _, f = wendland_c2(2, np.array([DX]), h)
    scale = A * U * h * abs(f[0]) * DX * DX**2     # one neighbour's share
    assert (us[top, 1] > scale).all() and (us[bottom, 1] < -scale).all()
    # (the kernel of the middle rows reaches 2h = 2.6 dx < 3.5 dx of a surface)
    assert np.abs(us[middle]).max() <= 1e-8 * scale
    assert np.abs(us[:, 0]).max() <= 1e-8 * scale            # along the surface: symmetric


def background_acceleration(x, i, dim, h, box, pb):
    """a_b of particle i (sphgrid_transport.h) on a periodic box at rho0:
    -p_b sum_j m (2 / rho0^2) grad_i W_ij, p_b = P rho0 c0^2."""
    d = x[i, :dim] - x[:, :dim]
    d -= box[:dim] * np.round(d / box[:dim])
    r = np.sqrt((d**2).sum(axis=1))
    inside = (r < 2.0 * h) & (np.arange(len(x)) != i)
    _, f = wendland_c2(dim, r[inside], h)
    m = RHO0 * DX**dim
    return -pb * RHO0 * C0**2 * m * 2.0 / RHO0**2 * (f[:, None] * d[inside]).sum(axis=0)


@pytest.mark.parametrize("dim", [2, 3])
def test_transport_velocity_is_adamis(lmp, dim):
    # A periodic lattice at rho0 (p = 0: no force) moving uniformly with U,
    # one particle displaced by 0.2 dx (pair_style sphgrid transport P):
    # after one step every particle moved by dt (U + dt/2 a_b), a_b the
    # background pressure's acceleration of the start (sphgrid_transport.h),
    # and its velocity is still U (the transport velocity moves the
    # particles, not the momentum). The sum of m u_s is 0 (a_b is a pair
    # sum, antisymmetric), to the rounding of the terms.
    n = 8 if dim == 2 else 6
    pb, U, dt, h = 1.0, 1.0, 1.0e-6, 1.3 * DX
    x0, k, _, v1, us = run_displaced_lattice(lmp, dim, n, f"transport {pb}", U, dt)
    box = np.array([n * DX] * 3)
    expected = np.array([0.5 * dt * background_acceleration(x0, j, dim, h, box, pb) for j in range(len(x0))])
    scale = np.abs(expected).max()
    assert scale > 1e-6 * U                    # a transport velocity that shows
    assert expected[k, 0] < 0.0                # back, away from the neighbour it approached
    # (x1 - x0 carries the rounding of x, 1e-16 of 8 dx, over dt)
    tol = 1e-15 * n * DX / dt
    np.testing.assert_allclose(us[:, :dim], expected, rtol=1e-9, atol=tol + 1e-9 * scale)
    np.testing.assert_allclose(v1[:, :dim], np.tile([U, 0.0, 0.0][:dim], (len(x0), 1)), rtol=0, atol=1e-12 * U)
    assert abs(us[:, :dim].sum(axis=0)).max() <= len(x0) * (tol + 1e-12 * scale)


def wall_slab_deck(n, layers, h, pair):
    """n x n fluid particles of spacing DX on `layers` rows of Adami wall,
    periodic in x, a free surface above; `pair` after the wall keyword."""
    return f"""
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p f p
lattice sq {DX} origin 0.5 0.5 0
region box block 0 {n} -{layers} {n + 3} -0.5 0.5
create_box 1 box
region wallr block INF INF -{layers} 0 INF INF
region fluidr block INF INF 0 {n} INF INF
create_atoms 1 region wallr
create_atoms 1 region fluidr
group walls region wallr
group fluid region fluidr
mass * {RHO0 * DX**2}
pair_style sphgrid wendland/c2 wall walls adami noslip {pair}
pair_coeff * * linear {RHO0} {C0}
neighbor {0.1 * h} bin
fix sph fluid sphgrid h {h}
"""


def start_over_wall(lmp, x0, U, dt):
    """The fluid moving with a uniform U along x over the wall particles at
    rest (those below y = 0), the time step dt, and the set-up forces of
    'run 0': returns the wall mask, v and f0."""
    wall = x0[:, 1] < 0.0
    v = np.tile([U, 0.0, 0.0], (len(x0), 1))
    v[wall] = 0.0
    scatter(lmp, "v", v, 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 0")
    return wall, v, gather(lmp, "f", 3)


def test_wall_pressure_does_not_shift_the_fluid(lmp):
    # A perfect lattice slab of fluid at rho0 on a lattice wall, with a large
    # body acceleration in the Adami wall pressure: the wall particles' density
    # then differs from rho0 by the hydrostatic term, but in the shift they
    # count with their lattice volume m / rho0, so the lattice is uniform to
    # the shift: s = 0 inside, tangential-only 0 at the free surface on top,
    # and no fluid particle moves but for U dt (sphgrid_shifting.h).
    n, layers, A, U, dt, h = 8, 4, 4.0, 1.0, 1.0e-6, 1.3 * DX
    commands(lmp, wall_slab_deck(n, layers, h, f"accel 0 -1.0e4 0 shifting sun {A}"))
    x0 = gather(lmp, "x", 3)
    # the wall pressure pushes the fluid: the first drift carries the kick
    # dt/2 f/m of the set-up forces, taken out below
    wall, v, f0 = start_over_wall(lmp, x0, U, dt)
    rho = gather(lmp, "d_rho")
    assert np.abs(rho[wall] / RHO0 - 1.0).max() > 1e-3     # the wall density is not rho0
    lmp.command("run 1")
    kick = 0.5 * dt * f0 / (RHO0 * DX**2)
    kick[wall] = 0.0
    us = (gather(lmp, "x", 3) - x0) / dt - v - kick
    _, f = wendland_c2(2, np.array([DX]), h)
    scale = A * U * h * abs(f[0]) * DX * DX**2
    assert np.abs(us[~wall]).max() <= 1e-8 * scale


def test_transport_velocity_at_a_wall_and_a_surface(lmp):
    # pair_style sphgrid transport P on a perfect lattice slab of fluid at
    # rho0 over a lattice wall (periodic in x, a free surface on top), the
    # fluid moving with U along x: the wall particles fill the kernel and do
    # not move, so a fluid particle whose support holds only lattice (the
    # rows next to the wall) has a_b = 0 to the rounding of the sums, while
    # the top row, its kernel half empty, is driven out of the fluid (up,
    # not along): why the doc restricts transport to confined flows.
    n, layers, P, U, dt, h = 8, 4, 1.0, 1.0, 1.0e-6, 1.3 * DX
    commands(lmp, wall_slab_deck(n, layers, h, f"transport {P}"))
    x0 = gather(lmp, "x", 3)
    wall, v, f0 = start_over_wall(lmp, x0, U, dt)
    lmp.command("run 1")
    x1 = gather(lmp, "x", 3)
    kick = 0.5 * dt * f0 / (RHO0 * DX**2)
    kick[wall] = 0.0
    us = (x1 - x0) / dt - v - kick
    assert np.array_equal(x1[wall], x0[wall])              # the walls do not move
    # one neighbour's share of u_s at the distance DX (sphgrid_transport.h)
    _, f = wendland_c2(2, np.array([DX]), h)
    scale = 0.5 * dt * P * RHO0 * C0**2 * RHO0 * DX**2 * 2.0 / RHO0**2 * abs(f[0]) * DX
    inside = ~wall & (x0[:, 1] + 2.0 * h < (n - 0.5) * DX)  # supports hold no gap
    top = ~wall & (x0[:, 1] > (n - 1) * DX)
    assert inside.sum() >= 3 * n and top.sum() == n
    assert np.abs(us[inside, :2]).max() <= 1e-8 * scale
    assert us[top, 1].min() > 0.1 * scale                   # out of the fluid
    assert np.abs(us[top, 0]).max() <= 1e-8 * scale


@pytest.mark.parametrize("term", ["shifting sun 4", "transport 1", "transport 1 correct no"])
def test_shifted_particle_takes_the_velocity_of_its_new_place(lmp, term):
    # A linear shear v = (gamma y, 0) in a slab (periodic in x, free in y),
    # at rho0 and mu = 0: no force acts at the start. One particle displaced
    # inside is shifted by dt u_s, and its velocity must become the flow's at
    # the new place, v + dt (u_s . grad) v = v + dt gamma u_s,y x^ (the Taylor
    # series with the renormalised gradient, exact for a linear field), to
    # the rounding of the sums (1e-9 of the change). The transport velocity
    # (its u_s is dt/2 a_b) makes the same correction (sphgrid_transport.h),
    # and with correct no none: the particle keeps its velocity.
    n, gamma, dt, h = 10, 100.0, 1.0e-6, 1.3 * DX
    commands(lmp, slab_deck(2, n, term, "p f p"))
    x0 = gather(lmp, "x", 3)
    k = n // 2 * (1 + n)
    x0[k, 0] += 0.2 * DX
    x0[k, 1] += 0.1 * DX
    scatter(lmp, "x", x0, 3)
    v0 = np.zeros_like(x0)
    v0[:, 0] = gamma * x0[:, 1]
    scatter(lmp, "v", v0, 3)
    lmp.command(f"timestep {dt}")
    lmp.command("run 1")
    # the velocity of the drift, v^{1/2}: the last half kick taken out (the
    # shifted particle's density, hence pressure, changed in the step)
    x1, f1 = gather(lmp, "x", 3), gather(lmp, "f", 3)
    v1 = gather(lmp, "v", 3) - 0.5 * dt * f1 / (RHO0 * DX**2)
    us = (x1[k] - x0[k]) / dt - v1[k]
    assert abs(us[1]) > 1e-4 * gamma * DX            # a shift across the shear that matters
    dv = v1[k] - v0[k]
    expected = 0.0 if term.endswith("correct no") else dt * gamma * us[1]
    np.testing.assert_allclose(dv[0], expected, rtol=1e-6, atol=1e-6 * dt * gamma * abs(us[1]))
    assert abs(dv[1]) <= 1e-6 * dt * gamma * abs(us[1])


def test_shifted_particle_takes_the_density_of_its_new_place():
    # A linear density rho = rho0 (1 + beta y) in a slab (periodic in x, free
    # in y) moving with a uniform U along x, one particle displaced inside:
    # it is shifted by dt u_s, and its density must become the flow's at the
    # new place, rho + dt u_s . grad rho = rho + dt rho0 beta u_s,y (the
    # Taylor series with the renormalised gradient, exact for a linear
    # field). The same step without shifting gives what continuity does
    # beside it; the two runs differ by the correction, plus the continuity
    # rate's change under the displacement dt u_s: that rate comes from the
    # half kick's v_ij ~ dt c0^2 rho0 beta / rho0 over dx, its change is
    # dt |u_s| / dx of it, so relative to the correction dt rho0 beta |u_s|
    # it is (c0 dt / dx)^2 = 1e-6 here, times the kernel's factors (bound 1e-4).
    n, A, U, beta, dt = 10, 4.0, 1.0, 10.0, 1.0e-7
    out = {}
    for pair in (f"shifting sun {A}", ""):
        with new_lammps() as inst:
            commands(inst, slab_deck(2, n, pair, "p f p"))
            x0 = gather(inst, "x", 3)
            k = n // 2 * (1 + n)
            x0[k, 0] += 0.2 * DX
            x0[k, 1] += 0.1 * DX
            scatter(inst, "x", x0, 3)
            scatter(inst, "v", np.tile([U, 0.0, 0.0], (len(x0), 1)), 3)
            rho0 = RHO0 * (1.0 + beta * x0[:, 1])
            scatter(inst, "d_rho", rho0)
            inst.command(f"timestep {dt}")
            inst.command("run 1")
            x1, v1, f1 = gather(inst, "x", 3), gather(inst, "v", 3), gather(inst, "f", 3)
            out[pair] = (x1[k] - x0[k], v1[k] - 0.5 * dt * f1[k] / (RHO0 * DX**2), gather(inst, "d_rho")[k] - rho0[k])
    dx_s, v_s, drho_s = out[f"shifting sun {A}"]
    dx_0, v_0, drho_0 = out[""]
    us = (dx_s - dx_0) / dt - (v_s - v_0)
    assert abs(us[1]) > 1e-4 * U                # a shift across the gradient that matters
    expected = dt * RHO0 * beta * us[1]
    assert (C0 * dt / DX) ** 2 <= 1e-6
    np.testing.assert_allclose(drho_s - drho_0, expected, rtol=1e-4)


def test_no_shift_into_a_wall(lmp):
    # A fluid lattice on a lattice wall; a particle of the first fluid row
    # lifted by 0.2 dx toward the second: Sun's shift would move it back down,
    # toward the wall (tested: its unprojected shift points down), but a shift
    # toward a wall is not made (its part along the wall's kernel gradient is
    # removed), so it does not move down, to the rounding of the sums.
    n, layers, A, U, dt, h = 8, 4, 4.0, 1.0, 1.0e-6, 1.3 * DX
    commands(lmp, wall_slab_deck(n, layers, h, f"shifting sun {A}"))
    x0 = gather(lmp, "x", 3)
    k = int(np.flatnonzero((x0[:, 1] > 0.0) & (x0[:, 1] < DX) & (np.abs(x0[:, 0] - 4.5 * DX) < 0.1 * DX))[0])
    x0[k, 1] += 0.2 * DX
    scatter(lmp, "x", x0, 3)
    _, v, f0 = start_over_wall(lmp, x0, U, dt)
    lmp.command("run 1")
    x1, f1 = gather(lmp, "x", 3), gather(lmp, "f", 3)
    vhalf = v + 0.5 * dt * f0 / (RHO0 * DX**2)
    us = (x1[k] - x0[k]) / dt - vhalf[k]
    # Sun's shift of the lifted particle, for scale: down, toward the wall
    box = np.array([n * DX, 1.0, 1.0])
    expected = shift_formula(x0, k, 2, h, box, A, U)
    assert expected[1] < -1e-3 * U
    assert us[1] >= -1e-9 * abs(expected[1])
