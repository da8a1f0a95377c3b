"""Bad input: every keyword and value of every style gives a clear LAMMPS
ERROR naming what is wrong, and `lmp` exits non-zero (no crash, no hang)."""

import pytest

from conftest import PLUGIN, lattice_deck, run_lmp


def deck(pair="wendland/c2", coeff="* * tait 1000.0 10.0 7.0 mu 1.0e-3", fix="h 0.0013", ntypes=1,
         tail="run 1", pre=""):
    """A 2D lattice with a wall group, with one line replaced by the case."""
    # 8 x 8 lattice; the wall group is the rows y = 0, 1, 2 (3 x 8 = 24 particles)
    return f"""
units si
dimension 2
atom_style atomic
boundary p p p
lattice sq 1.0e-3
region box block 0 8 0 8 -0.5 0.5
create_box {ntypes} box
create_atoms 1 box
region low block INF INF 0 2 INF INF
group walls region low
group fluid subtract all walls
mass * 1.0e-3
plugin load {PLUGIN}
{pre}
pair_style sphgrid {pair}
pair_coeff {coeff}
neighbor 1.0e-4 bin
fix sph fluid sphgrid {fix}
fix 2d all enforce2d
{tail}
"""


def box_deck(nx=8, ny=8, nz=None, h=0.0013, kernel="wendland/c2"):
    """A periodic lattice of nx x ny (x nz: 3D) fluid particles of spacing 1e-3, no walls."""
    dim = 2 if nz is None else 3
    zr = "-0.5 0.5" if dim == 2 else f"0 {nz}"
    return f"""
units si
dimension {dim}
atom_style atomic
boundary p p p
lattice {"sq" if dim == 2 else "sc"} 1.0e-3
region box block 0 {nx} 0 {ny} {zr}
create_box 1 box
create_atoms 1 box
mass * {1000.0 * 1.0e-3 ** dim}
plugin load {PLUGIN}
pair_style sphgrid {kernel}
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.0e-4 bin
fix sph all sphgrid h {h}
{"fix 2d all enforce2d" if dim == 2 else ""}
run 1
"""


def wall_deck(layers, h=0.0013, kernel="wendland/c2"):
    """8 x 8 fluid particles of spacing 1e-3 on `layers` rows of Adami wall,
    periodic in x, a free surface above (2 spacings of empty box)."""
    return f"""
units si
dimension 2
atom_style atomic
boundary p f p
lattice sq 1.0e-3 origin 0.5 0.5 0
region box block 0 8 -{layers} 10 -0.5 0.5
create_box 1 box
region wallr block INF INF -{layers} 0 INF INF
region fluidr block INF INF 0 8 INF INF
create_atoms 1 region wallr
create_atoms 1 region fluidr
group walls region wallr
group fluid region fluidr
mass * 1.0e-3
plugin load {PLUGIN}
pair_style sphgrid {kernel} wall walls adami noslip
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.0e-4 bin
fix sph fluid sphgrid h {h}
fix 2d all enforce2d
run 1
"""


MISSING = "missing argument"
CASES = {
    # pair_style
    "no-kernel": (deck(pair=""), "Illegal pair_style sphgrid command: missing kernel; use one of cubic, quintic"),
    "unknown-kernel": (deck(pair="lucy"), "Unknown kernel 'lucy' in pair_style sphgrid: use one of cubic"),
    "density-value": (deck(pair="cubic density exact"), "Unknown density 'exact' in pair_style sphgrid: use continuity or summation"),
    "density-missing": (deck(pair="cubic density"), MISSING),
    "viscosity-value": (deck(pair="cubic viscosity sph"), "Unknown viscosity 'sph' in pair_style sphgrid: use morris or none"),
    "viscosity-missing": (deck(pair="cubic viscosity"), MISSING),
    "eta-zero": (deck(pair="cubic eta 0"), "pair_style sphgrid eta 0: the viscous regularisation eta/h must be in (0, 0.5]"),
    "eta-large": (deck(pair="cubic eta 0.9"), "eta/h must be in (0, 0.5]"),
    "eta-text": (deck(pair="cubic eta small"), "Expected floating point parameter instead of 'small'"),
    "artificial-negative": (deck(pair="cubic artificial -0.1 0"), "pair_style sphgrid artificial alpha -0.1 beta 0: both must be >= 0"),
    "artificial-missing": (deck(pair="cubic artificial 0.1"), MISSING),
    "wall-model": (deck(pair="cubic wall walls mirror noslip"), "Unknown wall model 'mirror' in pair_style sphgrid: use adami"),
    "wall-condition": (deck(pair="cubic wall walls adami sticky"), "Unknown wall condition 'sticky' in pair_style sphgrid: use noslip or freeslip"),
    "wall-missing": (deck(pair="cubic wall walls adami"), MISSING),
    "wall-group": (deck(pair="cubic wall nowhere adami noslip"), "pair_style sphgrid wall group 'nowhere' does not exist"),
    "accel-without-wall": (deck(pair="cubic accel 0 -9.8 0"), "pair_style sphgrid accel is the body acceleration of the Adami wall pressure and of diffusion fourtakas: it needs the wall keyword or diffusion fourtakas"),
    "diffusion-model": (deck(pair="cubic diffusion colagrossi 0.1"), "Unknown density diffusion 'colagrossi' in pair_style sphgrid: use molteni, antuono, fourtakas or none"),
    "diffusion-missing": (deck(pair="cubic diffusion"), MISSING),
    "diffusion-delta-missing": (deck(pair="cubic diffusion antuono"), MISSING),
    "diffusion-delta-zero": (deck(pair="cubic diffusion antuono 0"), "pair_style sphgrid diffusion antuono delta 0: delta must be in (0, 1]"),
    "diffusion-delta-large": (deck(pair="cubic diffusion molteni 2"), "delta must be in (0, 1]"),
    "diffusion-delta-text": (deck(pair="cubic diffusion molteni some"), "Expected floating point parameter instead of 'some'"),
    "diffusion-summation": (deck(pair="cubic density summation diffusion molteni 0.1"), "pair_style sphgrid diffusion molteni is a term of the continuity equation: it needs density continuity"),
    "shifting-model": (deck(pair="cubic shifting lind 1"), "Unknown particle shifting 'lind' in pair_style sphgrid: use sun or none"),
    "shifting-missing": (deck(pair="cubic shifting"), MISSING),
    "shifting-A-missing": (deck(pair="cubic shifting sun"), MISSING),
    "shifting-A-zero": (deck(pair="cubic shifting sun 0"), "pair_style sphgrid shifting sun A 0: A must be in (0, 20]"),
    "shifting-A-large": (deck(pair="cubic shifting sun 50"), "A must be in (0, 20]"),
    "shifting-max-zero": (deck(pair="cubic shifting sun 4 max 0"), "pair_style sphgrid shifting sun max 0: the cap of a step's shift is a fraction of the mean particle spacing in (0, 1]"),
    "shifting-max-large": (deck(pair="cubic shifting sun 4 max 1.5"), "the cap of a step's shift is a fraction of the mean particle spacing in (0, 1]"),
    "shifting-max-missing": (deck(pair="cubic shifting sun 4 max"), MISSING),
    "shifting-surface-text": (deck(pair="cubic shifting sun 4 surface maybe"), "Expected boolean parameter instead of 'maybe'"),
    "shifting-surface-no-cap": (deck(pair="cubic shifting sun 4 surface no"), "pair_style sphgrid shifting sun ... surface no needs a cap, max F"),
    "transport-zero": (deck(pair="cubic transport 0"), "pair_style sphgrid transport 0: the background pressure p_b must be > 0"),
    "transport-negative": (deck(pair="cubic transport -5"), "the background pressure p_b must be > 0"),
    "transport-missing": (deck(pair="cubic transport"), MISSING),
    "transport-text": (deck(pair="cubic transport high"), "Expected floating point parameter instead of 'high'"),
    "transport-correct-text": (deck(pair="cubic transport 1 correct maybe"), "Expected boolean parameter instead of 'maybe'"),
    "transport-correct-missing": (deck(pair="cubic transport 1 correct"), MISSING),
    "transport-and-shifting": (deck(pair="cubic transport 1 shifting sun 4"), "pair_style sphgrid transport and shifting both move the particles off the flow to regularise them: use one of them"),
    # h = 0.3 dx: the mean spacing lies outside the support 2h
    "shifting-h-small": (deck(pair="cubic shifting sun 4", fix="h 3e-4"), "pair_style sphgrid shifting: the mean particle spacing (m/rho0)^(1/d) = 0.001 is not inside the smallest support 0.0006"),
    "accel-missing": (deck(pair="cubic wall walls adami noslip accel 0 -9.8"), MISSING),
    "bins-value": (deck(pair="cubic bins half"), "Unknown bins 'half' in pair_style sphgrid: use paper or lammps"),
    "eps-negative": (deck(pair="cubic eps -0.1"), "pair_style sphgrid eps -0.1 is out of range: use 0 <= eps <= 1"),
    "eps-large": (deck(pair="cubic eps 2"), "is out of range: use 0 <= eps <= 1"),
    "prune-zero": (deck(pair="cubic prune 0"), "pair_style sphgrid prune 0: the margin must be a distance > 0 (or auto, or no)"),
    "prune-text": (deck(pair="cubic prune often"), "Expected floating point parameter instead of 'often'"),
    "prune-missing": (deck(pair="cubic prune"), MISSING),
    # the deck's skin is 1e-4
    "prune-above-skin": (deck(pair="cubic prune 2e-4"), "pair_style sphgrid prune 0.0002 is larger than the neighbor skin 0.0001"),
    "pair-keyword": (deck(pair="cubic shift yes"), "Unknown pair_style sphgrid keyword 'shift': use density, viscosity, eta, artificial, wall, accel, diffusion, shifting, transport, bins, eps or prune"),
    # pair_coeff
    "coeff-unlike-types": (deck(coeff="1 2 tait 1000.0 10.0 7.0", ntypes=2), "pair sphgrid sets a material per particle type; give the same type or range twice"),
    "coeff-eos": (deck(coeff="* * ideal 1000.0 10.0"), "Unknown equation of state 'ideal' in pair_coeff for pair sphgrid: use tait or linear"),
    "coeff-tait-missing": (deck(coeff="* * tait 1000.0 10.0"), MISSING),
    "coeff-linear-missing": (deck(coeff="* * linear 1000.0"), MISSING),
    "coeff-rho0": (deck(coeff="* * tait -1000.0 10.0 7.0"), "reference density rho0 = -1000 must be > 0"),
    "coeff-c0": (deck(coeff="* * linear 1000.0 0"), "sound speed c0 = 0 must be > 0"),
    # found by sphgrid-fuzz --sweep: B = c0^2 rho0 / gamma underflows, the Adami wall density was inf
    "coeff-c0-tiny": (deck(coeff="* * tait 1000.0 1e-300 7.0"), "which is not a positive number in double precision"),
    "coeff-rho0-huge": (deck(coeff="* * linear 1e308 10.0"), "which is not a positive number in double precision"),
    "coeff-gamma": (deck(coeff="* * tait 1000.0 10.0 0"), "Tait exponent gamma = 0 must be > 0"),
    "coeff-mu": (deck(coeff="* * tait 1000.0 10.0 7.0 mu -1"), "dynamic viscosity mu = -1 must be >= 0"),
    "coeff-keyword": (deck(coeff="* * tait 1000.0 10.0 7.0 nu 1e-6"), "Unknown pair_coeff keyword 'nu' for pair sphgrid: use pb or mu"),
    "coeff-keyword-missing": (deck(coeff="* * tait 1000.0 10.0 7.0 mu"), MISSING),
    "coeff-type-unset": (deck(coeff="1 1 tait 1000.0 10.0 7.0", ntypes=2), "All pair coeffs are not set"),
    "coeff-type-range": (deck(coeff="3 3 tait 1000.0 10.0 7.0"), "Numeric index 3 is out of bounds (1-1)"),
    # fix sphgrid
    "fix-h": (deck(fix="h -1"), "fix sphgrid h -1: the value must be > 0"),
    "fix-h-missing": (deck(fix="h"), MISSING),
    "fix-adaptive": (deck(fix="h 0.0013 adaptive maybe"), "Expected boolean parameter instead of 'maybe'"),
    "fix-cfl": (deck(fix="h 0.0013 cfl 0"), "fix sphgrid cfl 0: the value must be > 0"),
    "fix-viscous": (deck(fix="h 0.0013 viscous -1"), "fix sphgrid viscous -1: the value must be > 0"),
    "fix-force": (deck(fix="h 0.0013 force 0"), "fix sphgrid force 0: the value must be > 0"),
    "fix-safety": (deck(fix="h 0.0013 safety 1.5"), "fix sphgrid safety 1.5: the safety factor must be in (0, 1]"),
    "fix-dtmax": (deck(fix="h 0.0013 dtmax 0"), "fix sphgrid dtmax 0: the value must be > 0"),
    "fix-dtmin-dtmax": (deck(fix="h 0.0013 dtmin 1 dtmax 0.1"), "fix sphgrid dtmin 1 is larger than dtmax 0.1"),
    # an absurd viscosity: the adaptive step would shrink to ~1e-304; a clean stop, at set-up
    "fix-adaptive-absurd-viscosity": (deck(coeff="* * tait 1000.0 10.0 7.0 mu 1e300", fix="h 0.0013 adaptive yes"),
                                      "(viscous limit) is 6.5e-300 times the CFL limit 3.25e-05: no run of LAMMPS's largest step count would reach one CFL step"),
    "fix-densitylimit": (deck(fix="h 0.0013 densitylimit 0"), "fix sphgrid densitylimit 0: the largest allowed |rho/rho0 - 1| must be > 0"),
    "fix-check": (deck(fix="h 0.0013 check -2"), "fix sphgrid check -2: use a step interval >= 1, or 0 for no checks"),
    "fix-keyword": (deck(fix="h 0.0013 integrator rk4"), "Unknown fix sphgrid keyword 'integrator': use h, adaptive"),
    "fix-no-h": (deck(fix=""), "fix sphgrid: 64 particles have no smoothing length: give the fix the h keyword or set d_h"),
    "fix-set-h-negative": (deck(tail="set atom 5 d_h -0.001\nrun 1"), "particles have a smoothing length h <= 0 or not a number (atom 5 among them)"),
    # found by sphgrid-fuzz --sweep: h^-(d+2) overflows, so the kernel and the limits are inf / 0
    "fix-set-h-tiny": (deck(tail="set atom 5 d_h 1e-300\nrun 1"), "or so small that h^-(d+2) overflows"),
    "fix-set-rho-negative": (deck(tail="set atom 5 d_rho -1\nrun 1"), "particles have a density <= 0 or not a number"),
    # found by sphgrid-fuzz --sweep: a start density far above rho0 threw the fluid out of the box
    # in the first drift ("Lost atoms"); the start is refused
    "fix-set-rho-huge": (deck(tail="set atom 5 d_rho 99999999999\nrun 1"),
                         "1 particles start with a density more than 0.5 away from rho0"),
    "fix-own-h-without-ghost": (deck(pre="fix mine all property/atom d_h"), "per-atom property d_h must be a double vector with ghost yes"),
    "fix-two": (deck(tail="fix sph2 walls sphgrid h 0.0013\nrun 1"), "pair_style sphgrid needs exactly one fix sphgrid, which holds the SPH state (found 2)"),
    "fix-missing": (deck(tail="unfix sph\nrun 1"), "pair_style sphgrid needs exactly one fix sphgrid, which holds the SPH state (found 0)"),
    "fix-without-pair": (deck(tail="pair_style zero 0.003\npair_coeff * *\nrun 1"), "fix sphgrid needs pair_style sphgrid"),
    "fix-respa": (deck(tail="run_style respa 2 2\nrun 1"), "fix sphgrid does not support run_style respa"),
    "mass-unset": (deck().replace("mass * 1.0e-3", ""), "Not all per-type masses are set"),
    # the support against LAMMPS's lists (Grid::check_box): the h of 2.5 box lengths was
    # LAMMPS's "Neighbor list overflow, boost neigh_modify one"
    "box-h-above-box": (box_deck(h=0.02),
                        "pair sphgrid: the support kappa h_max = 2 x 0.02 = 0.04 is too large for the neighbour lists: "
                        "at the mean density of 64 particles in the box 0.008 x 0.008 a particle has about 5052 "
                        "neighbours within kappa h_max + skin, 2526 of them in its half list: more than neigh_modify "
                        "one 2000, so LAMMPS would stop with \"Neighbor list overflow\". The support is 5 times the "
                        "periodic box length 0.008 in x: the kernel reaches around the box, a particle meets several "
                        "images of each neighbour. Remedy: a smaller h (about h_max <= 0.01779 fits"),
    "box-y": (box_deck(nx=16, ny=4, h=0.02), "The support is 10 times the periodic box length 0.004 in y"),
    "box-3d": (box_deck(nx=6, ny=6, nz=6, h=0.005), "= 0.01 is too large for the neighbour lists: at the mean density of 216 particles in the box 0.006 x 0.006 x 0.006"),
    # a wall thinner than the support (Walls::thickness_verdict): support 2.6 spacings, one layer
    "wall-one-layer": (wall_deck(1),
                       "pair sphgrid: wall group 'walls' is thinner than the support: 8 fluid particles have their "
                       "kernel cut off behind the wall, e.g. atom 9 at (0.0005, 0.0005, 0), wall colour 0.212: along "
                       "the wall normal its support reaches kappa hbar = 0.0026 from it, but the wall's deepest "
                       "particle only 0.001, so the wall ends about 0.0011 (1.1 wall particle spacings of 0.001) short "
                       "of the support's edge. Remedy: make the wall at least kappa h_max = 0.0026 thick, 3 layers of "
                       "spacing 0.001"),
    # two layers hold a support up to 3.25 spacings (D + 1.25 s >= rc): 3.26 is just outside
    "wall-two-layers-just-too-thin": (wall_deck(2, h=0.00163), "is thinner than the support: 8 fluid particles"),
    "wall-quintic": (wall_deck(2, kernel="quintic"), "along the wall normal its support reaches kappa hbar = 0.0039 from it"),
    # compute sphgrid/atom
    "compute-no-values": (deck(tail="compute s all sphgrid/atom\nrun 1"), "Illegal compute sphgrid/atom command: name one or more of rho, drho, p, h, neighbors, wsum"),
    "compute-value": (deck(tail="compute s all sphgrid/atom rho velocity\nrun 1"), "Unknown compute sphgrid/atom value 'velocity': use rho, drho, p, h, neighbors or wsum"),
    "compute-without-pair": (deck(tail="compute s all sphgrid/atom rho\nunfix sph\npair_style zero 0.003\npair_coeff * *\nfix nve all nve\ndump d all custom 1 d.txt id c_s\nrun 1"), "compute sphgrid/atom needs pair_style sphgrid"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_input(case, tmp_path):
    text, expected = CASES[case]
    r = run_lmp(text, tmp_path, timeout=60)
    assert r.rc != 0, f"{case}: lmp exited 0\n{r.out[-2000:]}"
    assert "ERROR" in r.out and expected in r.out, f"{case}: expected '{expected}' in\n{r.out[-2000:]}"
    assert "Segmentation" not in r.out and "signal" not in r.out.lower()


def test_good_deck_runs(tmp_path):
    """The base deck of the cases above is itself valid: each case fails for its own change."""
    run_lmp(deck(), tmp_path).ok()


def test_adaptive_step_below_dtmin(tmp_path):
    r = run_lmp(deck(fix="h 0.0013 adaptive yes dtmin 1.0 dtmax 2.0"), tmp_path)
    assert r.rc != 0
    assert "fix sphgrid: the adaptive time step" in r.out and "fell below dtmin 1" in r.out


def test_wall_group_inside_fix_group_warns(tmp_path):
    text = deck(pair="wendland/c2 wall walls adami noslip").replace("fix sph fluid sphgrid", "fix sph all sphgrid")
    r = run_lmp(text, tmp_path).ok()
    assert "WARNING: pair sphgrid: 24 particles of wall group 'walls' are also in the group of fix sphgrid" in r.out


@pytest.mark.parametrize("density,warns", [("continuity", True), ("summation", False)])
def test_transport_with_walls_and_continuity_warns(tmp_path, density, warns):
    r = run_lmp(deck(pair=f"wendland/c2 density {density} wall walls adami noslip transport 10"), tmp_path).ok()
    warning = "WARNING: pair_style sphgrid transport with walls and density continuity"
    assert (warning in r.out) == warns


@pytest.mark.parametrize("nx,h,extra", [
    (2, 0.0013, ""),       # a box of less than one support in x: the periodic images are summed (not an error)
    (8, 0.0165, ""),       # h twice the box, 1721 half-list entries: just inside neigh_modify one 2000
    (8, 0.02, "neigh_modify one 3789 page 100000\n"),    # the remedy the error names
])
def test_support_against_the_box_runs(nx, h, extra, tmp_path):
    """The border of Grid::check_box: it refuses only lists LAMMPS could not hold."""
    text = box_deck(nx=nx, h=h).replace("neighbor 1.0e-4 bin\n", "neighbor 1.0e-4 bin\n" + extra)
    run_lmp(text, tmp_path).ok()


@pytest.mark.parametrize("layers,h", [(2, 0.0013), (2, 0.00162), (3, 0.00195)])
def test_wall_just_thick_enough_runs(layers, h, tmp_path):
    """The border of the wall thickness check: n layers hold a support up to (n + 1.25) spacings;
    the free surface above the fluid does not trip it."""
    run_lmp(wall_deck(layers, h=h), tmp_path).ok()
