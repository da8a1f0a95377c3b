"""fix sphgrid/move: prescribed wall motion that stays exact when the time
step changes (fix sphgrid adaptive yes, or the timestep command), where fix
move stops the run.

Exact results: each closed-form path (linear, wiggle, rotate) is a function
of the simulated time, so after any sequence of steps the positions are the
path at the summed time, to round-off (the sum of a few hundred steps: a few
1e-16 relative, checked to 1e-12 of the lengths); the variable style's
trapezoidal rule is exact for a velocity linear in time; a rotation keeps
every distance. On SPHGRID_NP ranks the atoms cross between subdomains, so
their reference positions migrate with them."""

import math

import numpy as np
import pytest

from conftest import NP, PLUGIN, lattice_deck, run_lmp
from conftest import read_dump as read_columns
from sphgrid import analytic, logs, validate

STEPS = [(0.001, 137), (0.0037, 61), (0.00025, 203)]
T = sum(dt * n for dt, n in STEPS)
START = {1: (-0.1, 0.3), 2: (0.4, -0.6), 3: (-0.3, 0.1), 4: (0.2, 0.5), 5: (0.6, -0.2), 6: (0.1, 0.3),
         7: (-0.4, -0.2), 8: (0.1, -0.7), 9: (-0.05, 0.05), 10: (0.3, 0.2)}
LINEAR, AMP, WPERIOD = (0.5, -0.25), (0.1, 0.2), 0.37
CENTRE, RPERIOD = (0.1, -0.2), 0.9
ACC, VY = 0.3, -0.2    # variable: vx = ACC t, vy = VY

PATH_DECK = """units si
dimension 2
boundary p p p
atom_style atomic
atom_modify map array
region box block -2 2 -2 2 -0.1 0.1
create_box 1 box
{atoms}
mass 1 1.0
plugin load {plugin}
group a id 1 2
group b id 3 4
group c id 5 6 7 8
group d id 9 10
variable vx equal {acc}*time
variable vy equal {vy}
fix la a sphgrid/move linear {lin[0]} {lin[1]} 0
fix wb b sphgrid/move wiggle {amp[0]} {amp[1]} 0 {wperiod}
fix rc c sphgrid/move rotate {centre[0]} {centre[1]} 0 0 0 1 {rperiod}
fix vd d sphgrid/move variable v_vx v_vy NULL
pair_style zero 0.5
pair_coeff * *
neighbor 0.1 bin
neigh_modify every 1 delay 0 check yes
{runs}
write_dump all custom final.dump id x y vx vy modify sort id format float %.17g
"""


def read_dump(path):
    """id, x, y, vx, vy of the last snapshot, a row per atom sorted by id."""
    d = read_columns(path)
    return np.column_stack([d[c] for c in ("id", "x", "y", "vx", "vy")])


def path_deck(runs=None):
    atoms = "\n".join(f"create_atoms 1 single {x} {y} 0.0" for x, y in START.values())
    runs = runs if runs is not None else "\n".join(f"timestep {dt}\nrun {n}" for dt, n in STEPS)
    return PATH_DECK.format(atoms=atoms, plugin=PLUGIN, acc=ACC, vy=VY, lin=LINEAR, amp=AMP, wperiod=WPERIOD,
                            centre=CENTRE, rperiod=RPERIOD, runs=runs)


def expected(t):
    """Position and velocity of each atom at time t on its path."""
    out = {}
    w = 2 * math.pi / WPERIOD
    r = 2 * math.pi / RPERIOD
    for i, (x, y) in START.items():
        if i in (1, 2):
            out[i] = (x + LINEAR[0] * t, y + LINEAR[1] * t, LINEAR[0], LINEAR[1])
        elif i in (3, 4):
            s, c = math.sin(w * t), math.cos(w * t)
            out[i] = (x + AMP[0] * s, y + AMP[1] * s, AMP[0] * w * c, AMP[1] * w * c)
        elif i in (5, 6, 7, 8):
            dx, dy = x - CENTRE[0], y - CENTRE[1]
            c, s = math.cos(r * t), math.sin(r * t)
            ex, ey = dx * c - dy * s, dx * s + dy * c
            out[i] = (CENTRE[0] + ex, CENTRE[1] + ey, -r * ey, r * ex)
        else:
            out[i] = (x + 0.5 * ACC * t * t, y + VY * t, ACC * t, VY)
    return out


@pytest.mark.mpi
def test_paths_exact_under_changing_time_step(tmp_path):
    run_lmp(path_deck(), tmp_path, np_=NP).ok()
    d = read_dump(tmp_path / "final.dump")
    want = expected(T)
    for row in d:
        i = int(row[0])
        np.testing.assert_allclose(row[1:5], want[i], rtol=0, atol=1e-12, err_msg=f"atom {i}")


@pytest.mark.mpi
def test_rotation_keeps_the_shape(tmp_path):
    run_lmp(path_deck(), tmp_path, np_=NP).ok()
    d = {int(r[0]): r[1:3] for r in read_dump(tmp_path / "final.dump")}
    ids = (5, 6, 7, 8)
    for a in ids:
        for b in ids:
            d0 = math.dist(START[a], START[b])
            assert abs(math.dist(d[a], d[b]) - d0) < 1e-12, (a, b)


def test_same_path_as_fix_move_at_a_fixed_step(tmp_path):
    """At one time step, fix sphgrid/move's rotation is fix move's (x0 + the same rotation)."""
    deck = path_deck("timestep 0.001\nrun 300")
    run_lmp(deck, tmp_path / "ours").ok()
    theirs = deck.replace(f"sphgrid/move rotate {CENTRE[0]} {CENTRE[1]} 0 0 0 1 {RPERIOD}",
                          f"move rotate {CENTRE[0]} {CENTRE[1]} 0 0 0 1 {RPERIOD} units box")
    run_lmp(theirs, tmp_path / "theirs").ok()
    a, b = read_dump(tmp_path / "ours/final.dump"), read_dump(tmp_path / "theirs/final.dump")
    rot = np.isin(a[:, 0], (5, 6, 7, 8))
    np.testing.assert_allclose(a[rot, 1:5], b[rot, 1:5], rtol=0, atol=1e-12)


def test_restart_continues_the_path(tmp_path):
    """A run split by write_restart / read_restart ends where the whole run does."""
    first = path_deck(f"timestep {STEPS[0][0]}\nrun {STEPS[0][1]}\nwrite_restart mid.restart")
    run_lmp(first, tmp_path).ok()
    rest = "\n".join(f"timestep {dt}\nrun {n}" for dt, n in STEPS[1:])
    second = path_deck(rest)
    head, tail = second.split("mass 1 1.0\n")
    second = ("units si\ndimension 2\natom_style atomic\natom_modify map array\n"
              f"plugin load {PLUGIN}\nread_restart mid.restart\n" + tail.split("\n", 1)[1])
    run_lmp(second, tmp_path).ok()
    d = read_dump(tmp_path / "final.dump")
    want = expected(T)
    for row in d:
        np.testing.assert_allclose(row[1:5], want[int(row[0])], rtol=0, atol=1e-12)


@pytest.mark.mpi
def test_couette_with_the_adaptive_step(tmp_path):
    """The Couette example with its lid on fix sphgrid/move and fix sphgrid adaptive yes
    runs (fix move would stop it), and its profile at the end matches the analytic
    start-up flow as closely as the fixed-step run does (test_poiseuille.py's bound
    for N = 20, 3 %), and the two profiles agree to 0.5 % of V0 at the same time."""
    results = {}
    for mode in ("no", "yes"):
        extra = {"lid": "sphgrid", "adaptive": mode}
        info, profile = validate.run_case(tmp_path / mode, flow="couette", N=20, tend=0.1, np_=NP,
                                          extra_vars=extra, timeout=600)
        log = (tmp_path / mode / "couette_wendlandc2_N20.log").read_text()
        rows = logs.thermo_runs(log)[-1]
        t_end = rows["Time"][-1]
        step, y, values = validate.read_ave_chunk(profile)[-1]
        assert step == rows["Step"][-1]
        P = validate.PHYSICS
        u = analytic.couette(y, t_end, P["L"], P["nu"], P["V0"])
        results[mode] = (t_end, y, values[:, 0], u)
        err = np.sqrt(np.mean((values[:, 0] - u) ** 2)) / P["V0"]
        assert err < 0.03, (mode, err)
    (t_fixed, y, u_fixed, _), (t_adapt, _, u_adapt, _) = results["no"], results["yes"]
    assert t_adapt != pytest.approx(t_fixed, rel=1e-3)    # the adaptive run took other steps
    # the fixed-step run's profile moved to the adaptive run's end time by the analytic change
    P = validate.PHYSICS
    shift = analytic.couette(y, t_adapt, P["L"], P["nu"], P["V0"]) - analytic.couette(y, t_fixed, P["L"], P["nu"], P["V0"])
    assert np.max(np.abs(u_fixed + shift - u_adapt)) / P["V0"] < 0.005


BAD = {
    "no-style": ("fix m a sphgrid/move", "Illegal fix sphgrid/move command"),
    "unknown-style": ("fix m a sphgrid/move spin 1 2 3", "Unknown fix sphgrid/move style 'spin'"),
    "count": ("fix m a sphgrid/move linear 1 2", "fix sphgrid/move linear takes 3 values, not 2"),
    "period": ("fix m a sphgrid/move wiggle 1 0 0 0.0", "the period must be > 0"),
    "axis": ("fix m a sphgrid/move rotate 0 0 0 0 0 0 1.0", "the axis (0 0 0) must be a nonzero vector"),
    "axis-2d": ("fix m a sphgrid/move rotate 0 0 0 1 0 0 1.0", "in a 2d simulation the axis must be z"),
    "z-2d": ("fix m a sphgrid/move linear 0 0 1", "the z component 1 must be 0 in a 2d simulation"),
    "not-a-variable": ("fix m a sphgrid/move variable vx NULL NULL", "'vx' is neither v_name nor NULL"),
    "missing-variable": ("fix m a sphgrid/move variable v_nope NULL NULL\nrun 1", "variable nope does not exist"),
    "respa": ("fix m a sphgrid/move linear 1 0 0\nrun_style respa 2 2\nrun 1", "does not support run_style respa"),
    "atom-variable": ("variable w atom x\nfix m a sphgrid/move variable v_w NULL NULL\nrun 1",
                      "variable w must be equal-style"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input(case, tmp_path):
    text, expected_error = BAD[case]
    deck = path_deck("").split("fix la")[0] + text + "\n"
    r = run_lmp(deck, tmp_path, timeout=60)
    assert r.rc != 0 and "ERROR" in r.out and expected_error in r.out, r.out[-2000:]


def test_moving_atoms_also_in_fix_sphgrid_group(tmp_path):
    deck = lattice_deck(n=6) + "fix m all sphgrid/move linear 1.0e-3 0 0\nrun 1\n"
    r = run_lmp(deck, tmp_path, timeout=60)
    assert r.rc != 0 and "of its atoms are also in the group of fix sphgrid" in r.out, r.out[-2000:]
