"""Neighbour completeness: on random particles whose h varies by a factor of
4, the pairs pair sphgrid uses (counted by compute sphgrid/atom on the pair's
own list with the same support test) equal an O(N^2) enumeration, for every
search (the paper's grid, LAMMPS's default bins, a deck's binsize, brute-force
nsq, neighbor multi), with periodic boundaries, on SPHGRID_NP ranks. A single
particle with 20x the others' h: the grid warns of the cost, and neighbor multi
with that particle in a type of its own finds the same pairs, quietly."""

import re

import numpy as np
import pytest

from conftest import NP, PLUGIN, brute_force_pairs, read_dump, run_lmp

EPS = np.finfo(float).eps

H0 = 1.0e-3
SEARCHES = {
    "paper": ("", "bin", ""),
    "lammps-bins": ("bins lammps", "bin", ""),
    "deck-binsize": ("", "bin", f"neigh_modify binsize {1.7 * H0}"),
    "nsq": ("", "nsq", ""),
    "multi": ("", "multi", ""),
}


def deck(dim, kernel, search, n):
    pair_extra, style, modify = SEARCHES[search]
    side = 20.0 * H0 if kernel != "quintic" else 26.0 * H0
    z = "-0.5e-3 0.5e-3" if dim == 2 else f"0 {side}"
    return f"""
units si
dimension {dim}
atom_style atomic
atom_modify map array
boundary p p p
region box block 0 {side} 0 {side} {z} units box
create_box 1 box
create_atoms 1 random {n} 4321 box
mass 1 1.0e-6
plugin load {PLUGIN}
pair_style sphgrid {kernel} {pair_extra}
pair_coeff * * tait 1000.0 10.0 7.0
neighbor {0.2 * H0} {style}
{modify}
fix sph all sphgrid
variable hr atom {H0}*(1.0+3.0*random(0.0,1.0,777))
set group all d_h v_hr
compute s all sphgrid/atom neighbors wsum
dump d all custom 1 nb.dump id x y z d_h c_s[1] c_s[2]
dump_modify d format float %.17g
run 0
"""


@pytest.mark.mpi
@pytest.mark.parametrize("search", sorted(SEARCHES))
@pytest.mark.parametrize("dim,kernel", [(2, "wendland/c2"), (3, "cubic"), (3, "quintic"), (2, "wendland/c4")])
def test_pairs_equal_brute_force(dim, kernel, search, tmp_path):
    n = 400 if dim == 2 else 500
    r = run_lmp(deck(dim, kernel, search, n), tmp_path, np_=NP).ok()
    d = read_dump(tmp_path / "nb.dump")
    assert len(d["id"]) == n, "particles lost"
    x = np.stack([d["x"], d["y"], d["z"]], axis=1)
    assert d["d_h"].max() / d["d_h"].min() > 3.5, "h must vary by nearly 4x"
    side = 20.0 * H0 if kernel != "quintic" else 26.0 * H0
    count, wsum = brute_force_pairs(x, d["d_h"], [side, side, side], [True] * 3, kernel, dim)
    bad = np.nonzero(count != d["c_s[1]"])[0]
    assert bad.size == 0, f"{bad.size} particles with missing or extra pairs, e.g. id {d['id'][bad[:5]]}"
    # the same pairs summed in another order: round-off only, ~1e-16 per term
    np.testing.assert_allclose(d["c_s[2]"], wsum, rtol=1e-12)
    expected_log = {"paper": "the paper's grid: bins of side kappa h_max (1 + eps)",
                    "lammps-bins": "LAMMPS's default bins", "deck-binsize": "set by neigh_modify binsize",
                    "nsq": "brute-force search (neighbor nsq)",
                    "multi": "neighbor multi: bins and stencils per collection"}[search]
    assert expected_log in r.out


def outlier_deck(search, same_type=False, n=40, big=12.0):
    """A periodic n x n lattice (spacing H0, h = 1.5 H0) with one particle of
    h = big * 1.5 H0 in the middle, in type 2 unless same_type; the forces and
    drho of the first step, dumped at step 0. The big particle's support,
    (big + 1) * 1.5 H0, stays inside half the box."""
    mid = n * (n // 2) + n // 2 + 1
    return f"""
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
lattice sq {H0}
region box block 0 {n} 0 {n} -0.5 0.5
create_box 2 box
create_atoms 1 box
{"" if same_type else f"set atom {mid} type 2"}
mass * 1.0e-3
velocity all create 1.0e14 4321 dist gaussian
plugin load {PLUGIN}
pair_style sphgrid wendland/c2
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor {0.3 * H0} {search}
neigh_modify one 4000
fix sph all sphgrid h {1.5 * H0}
set atom {mid} d_h {big * 1.5 * H0}
fix 2d all enforce2d
dump d all custom 1 f.dump id fx fy d_drho
dump_modify d format float %.17g sort id
run 0
"""


def test_large_h_outlier_warns_and_neighbor_multi_is_the_remedy(tmp_path):
    big = 12.0
    runs = {s: run_lmp(outlier_deck(s, big=big), tmp_path / s).ok() for s in ("bin", "multi", "nsq")}
    # the grid sized for h_max: each particle scans ((2 h_max + skin) / (2 h_mean + skin))^2
    # ~ 120 times its candidates; the warning says so and names the remedy
    warn = [ln for ln in runs["bin"].out.splitlines() if ln.startswith("WARNING: pair sphgrid: the largest")]
    assert warn and "multi" in warn[0], runs["bin"].out[-3000:]
    factor = float(warn[0].split("scans about ")[1].split()[0])
    expected = ((2 * 1.5 * big + 0.3) / (2 * 1.5 * (1 + (big - 1) / 1600) + 0.3)) ** 2
    assert abs(factor - expected) < 0.01 * expected
    assert "WARNING" not in runs["multi"].out and "WARNING" not in runs["nsq"].out
    # per-type cut-offs: type 1 pairs are searched within 2 * 1.5 H0 + skin only
    nb = {s: int(r.out.split("Total # of neighbors =")[1].split()[0]) for s, r in runs.items()}
    assert nb["multi"] == nb["bin"] == nb["nsq"]
    # the same pairs summed in another order: the big particle sums ~1600 terms,
    # round-off below n_terms * eps * max|term| <= 1600 * eps * (sum of |f|)
    d = {s: read_dump(tmp_path / s / "f.dump") for s in runs}
    for k in ("fx", "fy", "d_drho"):
        scale = np.abs(d["nsq"][k]).sum()
        for s in ("bin", "multi"):
            np.testing.assert_allclose(d[s][k], d["nsq"][k], rtol=0, atol=1600 * EPS * scale, err_msg=f"{s} {k}")


def test_neighbor_multi_warns_when_one_type_holds_both_sizes(tmp_path):
    # h up to 5x the rest in one type: that type's cut-offs follow its largest h
    r = run_lmp(outlier_deck("multi", same_type=True, big=5.0), tmp_path).ok()
    assert "WARNING: pair sphgrid: the smoothing lengths of type 1 range up to" in r.out
    assert "atom type of their own" in r.out


# --- the pair loops' windows: any order of the atoms in memory -----------------

ORDER = """
units si
dimension {dim}
atom_style atomic
atom_modify map array sort {sort} 0.0
boundary p p p
newton {newton}
region box block 0 {side} 0 {side} {z} units box
create_box 1 box
create_atoms 1 random {n} 4321 box
mass 1 1.0e-6
plugin load PLUGIN
pair_style sphgrid {kernel} artificial 0.1 0.1
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor {skin} bin
fix sph all sphgrid
variable hr atom {h}*(1.0+{hvar}*random(0.0,1.0,777))
variable rr atom 1000.0*(1.0+0.02*random(-1.0,1.0,778))
set group all d_h v_hr
set group all d_rho v_rr
velocity all create 1.0e20 99 dist gaussian loop geom
dump d all custom 1 f.dump id fx fy fz d_drho
dump_modify d format float %.17g
run 0
"""


@pytest.mark.mpi
@pytest.mark.parametrize("dim,kernel,hvar", [(2, "wendland/c2", 0.0), (2, "cubic", 1.0), (3, "wendland/c4", 0.0),
                                             (3, "quintic", 1.0)])
def test_pair_sums_do_not_depend_on_memory_order_or_newton(dim, kernel, hvar, tmp_path):
    # The pair loops walk each list in windows of consecutive atom indices
    # and gather the j of sparse windows. Random atoms left in creation order
    # (sort 0) fall mostly into gathered blocks, sorted ones (sort 1) mostly
    # into windows; newton off computes each ghost pair on both ranks. The
    # forces and density rates are the same sums in another order: they agree
    # to round-off, a few eps times the sum of the magnitudes of the terms,
    # bounded here by the number of candidates (~100 in 3d) times the largest
    # result.
    h = 1.0e-3
    side = 16.0 * h if dim == 2 else 8.0 * h
    n = 1200 if dim == 2 else 1000
    z = "-0.5e-3 0.5e-3" if dim == 2 else f"0 {side}"
    res = {}
    for sort, newton in [(1, "on"), (0, "on"), (1, "off")]:
        deck = ORDER.format(dim=dim, sort=sort, newton=newton, side=side, z=z, n=n, kernel=kernel,
                            skin=0.2 * h, h=0.6 * h, hvar=hvar).replace("PLUGIN", PLUGIN)
        r = run_lmp(deck, tmp_path / f"s{sort}{newton}", np_=NP).ok()
        if sort == 1 and newton == "on":
            m = re.search(r"(\d+) % of them in ([0-9.]+) windows", r.out)
            assert m and float(m.group(2)) > 0, "no neighbour windows reported at set-up"
        res[(sort, newton)] = read_dump(tmp_path / f"s{sort}{newton}" / "f.dump")
    ref = res[(1, "on")]
    assert len(ref["id"]) == n
    cols = ["fx", "fy"] + (["fz"] if dim == 3 else []) + ["d_drho"]
    for key, d in res.items():
        np.testing.assert_array_equal(d["id"], ref["id"])
        for c in cols:
            scale = np.abs(ref[c]).max()
            assert scale > 0.0
            np.testing.assert_allclose(d[c], ref[c], rtol=0, atol=100 * 8 * EPS * scale, err_msg=f"{key} {c}")


@pytest.mark.mpi
def test_a_new_pair_style_gets_the_columns_its_terms_read(tmp_path):
    # The pair loops read per-particle columns, and a deck's terms decide
    # which of them have storage (the sound speed only with artificial
    # viscosity). A second pair_style command on the same pair adds the term:
    # its forces must be those of a deck that had it from the start, not
    # those of a sound speed left at zero.
    h = 1.0e-3
    base = ORDER.format(dim=2, sort=1, newton="on", side=16.0 * h, z="-0.5e-3 0.5e-3", n=1200,
                        kernel="wendland/c2", skin=0.2 * h, h=0.6 * h, hvar=0.0).replace("PLUGIN", PLUGIN)
    first = base.replace("artificial 0.1 0.1", "")
    first = first.replace("dump d all", "run 0\npair_style sphgrid wendland/c2 artificial 0.1 0.1\n"
                          "pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3\ndump d all")
    run_lmp(base, tmp_path / "from_start", np_=NP).ok()
    run_lmp(first, tmp_path / "added", np_=NP).ok()
    ref = read_dump(tmp_path / "from_start" / "f.dump")
    got = read_dump(tmp_path / "added" / "f.dump")
    np.testing.assert_array_equal(got["id"], ref["id"])
    for c in ["fx", "fy", "d_drho"]:
        scale = np.abs(ref[c]).max()
        np.testing.assert_allclose(got[c], ref[c], rtol=0, atol=100 * 8 * EPS * scale, err_msg=c)
    # and the artificial term is there: without it the forces differ
    run_lmp(base.replace("artificial 0.1 0.1", ""), tmp_path / "without", np_=NP).ok()
    plain = read_dump(tmp_path / "without" / "f.dump")
    assert np.abs(plain["fx"] - ref["fx"]).max() > 1.0e-6 * np.abs(ref["fx"]).max()


# --- pruning: between list builds the loops walk the pairs near the support ----

def read_dump_steps(path):
    """Every snapshot of a `dump custom` text file: {step: {column: array sorted by id}}."""
    lines = path.read_text().splitlines()
    out = {}
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            n = int(lines[k + 3])
            head = next(q for q in range(k, len(lines)) if lines[q].startswith("ITEM: ATOMS"))
            cols = lines[head].split()[2:]
            data = np.array([[float(v) for v in l.split()] for l in lines[head + 1:head + 1 + n]])
            data = data[np.argsort(data[:, cols.index("id")])]
            out[step] = {c: data[:, q] for q, c in enumerate(cols)}
            k = head + 1 + n
        else:
            k += 1
    return out


PRUNE_LOG = re.compile(r"pair sphgrid: ([0-9.]+) prunes and ([0-9.]+) list builds per rank in (\d+) steps")

HEAD_ON = """
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p p p
region box block -0.02 0.02 -0.02 0.02 -0.5e-3 0.5e-3 units box
create_box 1 box
create_atoms 1 single {x0} 0.0 0.0 units box
create_atoms 1 single {x1} 0.0 0.0 units box
mass 1 1.0e-3
plugin load PLUGIN
pair_style sphgrid wendland/c2 prune {prune}
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 1.0e-3 bin
neigh_modify every 1 delay 0 check yes
fix sph all sphgrid h 1.0e-3
fix 2d all enforce2d
velocity all set 0.0 0.0 0.0 units box
group left id 1
velocity left set 1.0 0.0 0.0 units box
group right id 2
velocity right set -1.0 0.0 0.0 units box
timestep 2.0e-5
dump d all custom 1 f.dump id x fx d_drho
dump_modify d format float %.17g
run 40
"""


def test_pruned_windows_keep_a_pair_that_enters_the_support(tmp_path):
    # Two particles approach head-on at 1 m/s each (2e-5 m per step; the gap
    # closes by 4e-5 per step). They start 2.91e-3 apart: in LAMMPS's list
    # (support 2e-3 + skin 1e-3) but beyond the support + any margin, so the
    # pruned windows leave them out at set-up. The pair must come back at the
    # first step its gap is below the support: its force and density rate
    # equal those of prune no, step by step. With margin 1e-4 a drift check
    # that counted one displacement, not two, would prune every 5 steps, the
    # last time at a gap of 2.11e-3, and miss the pair at steps 23 and 24
    # (gaps 1.99e-3 and 1.95e-3, forces 1e-7 and 1e-5 of the peak); round-off
    # between the two code paths of one pair is a few eps.
    runs = {}
    for prune in ["no", "auto", "1.0e-4"]:
        d = HEAD_ON.format(x0=-1.455e-3, x1=1.455e-3, prune=prune).replace("PLUGIN", PLUGIN)
        r = run_lmp(d, tmp_path / prune.replace(".", "_")).ok()
        if prune != "no":
            m = PRUNE_LOG.search(r.out)
            assert m, r.out[-2000:]
            assert float(m.group(1)) > 2, "the pair was never pruned again"
        runs[prune] = read_dump_steps(tmp_path / prune.replace(".", "_") / "f.dump")
    ref = runs["no"]
    assert set(ref) == set(range(41))
    fx = np.array([abs(ref[s]["fx"][0]) for s in range(41)])
    assert fx[0] == 0.0 and fx[-1] > 0.0, "the pair must enter the support during the run"
    for prune in ["auto", "1.0e-4"]:
        for s in range(41):
            for c in ["fx", "d_drho"]:
                scale = max(np.abs(ref[t][c]).max() for t in range(41))
                np.testing.assert_allclose(runs[prune][s][c], ref[s][c], rtol=0, atol=16 * EPS * scale,
                                           err_msg=f"prune {prune}, step {s}, {c}")


GAS = """
units si
dimension {dim}
atom_style atomic
atom_modify map array sort 50 0.0
boundary p p p
region box block 0 {side} 0 {side} {z} units box
create_box 1 box
create_atoms 1 random {n} 4321 box overlap 0.4e-3
mass 1 {mass}
plugin load PLUGIN
pair_style sphgrid wendland/c2 prune {prune}
pair_coeff * * tait 1000.0 100.0 7.0 mu 1.0e-3
neighbor 0.6e-3 bin
neigh_modify every 1 delay 0 check yes
fix sph all sphgrid h 0.6e-3
{fix2d}
velocity all create {temp} 99 dist gaussian loop geom
timestep 1.0e-6
dump d all custom 10 f.dump id x y z fx fy fz d_drho
dump_modify d format float %.17g
run 100
"""


@pytest.mark.mpi
@pytest.mark.parametrize("dim", [2, 3])
def test_pruned_windows_give_the_trajectory_of_the_whole_list(dim, tmp_path):
    # A gas of random particles moving at ~10 m/s (10 um per step; 1/60 of
    # the support; Mach 0.1), with LAMMPS rebuilding its list every ~20 steps and a
    # sort every 50: the pruned windows are rebuilt from the list, pruned
    # again as the particles drift, on SPHGRID_NP ranks with their ghosts.
    # Over 100 steps the trajectory must be that of prune no: the two differ
    # only by the order of each sum, a few eps of the largest term per step,
    # which 100 steps of a gas amplify by far less than the 1e-9 checked
    # here; a pair lost for a step changes the forces by up to 1e-4 of the
    # largest ones (the kernel just inside the support).
    side = 12.0e-3 if dim == 2 else 5.0e-3
    n = 900 if dim == 2 else 700
    mass = 1000.0 * side**dim / n    # rho0 times each particle's share of the box
    runs = {}
    for prune in ["no", "auto", "0.1e-3"]:
        d = GAS.format(dim=dim, side=side, z="-0.5e-3 0.5e-3" if dim == 2 else f"0 {side}", n=n,
                       mass=mass, prune=prune, temp=100.0 * mass / 1.380649e-23,
                       fix2d="fix 2d all enforce2d" if dim == 2 else "").replace("PLUGIN", PLUGIN)
        r = run_lmp(d, tmp_path / prune.replace(".", "_"), np_=NP).ok()
        if prune != "no":
            m = PRUNE_LOG.search(r.out)
            assert m, r.out[-2000:]
            assert float(m.group(1)) > float(m.group(2)) > 1, "pruned no more often than the list was built"
        runs[prune] = read_dump_steps(tmp_path / prune.replace(".", "_") / "f.dump")
    ref = runs["no"]
    cols = ["x", "y", "fx", "fy", "d_drho"] + (["z", "fz"] if dim == 3 else [])
    for prune in ["auto", "0.1e-3"]:
        assert set(runs[prune]) == set(ref)
        for s in ref:
            for c in cols:
                scale = np.abs(ref[s][c]).max()
                np.testing.assert_allclose(runs[prune][s][c], ref[s][c], rtol=0, atol=1.0e-9 * scale,
                                           err_msg=f"prune {prune}, step {s}, {c}")


def test_a_list_rebuilt_every_step_is_not_pruned(tmp_path):
    # With neigh_modify every 1 check no (the paper's setting: a search every
    # step) each list serves one step, fewer than a prune costs: the style
    # prunes only at set-up and walks the lists as LAMMPS builds them.
    d = GAS.format(dim=2, side=12.0e-3, z="-0.5e-3 0.5e-3", n=900, mass=1000.0 * 12.0e-3**2 / 900,
                   prune="auto", temp=100.0 * 1000.0 * 12.0e-3**2 / 900 / 1.380649e-23,
                   fix2d="fix 2d all enforce2d").replace("PLUGIN", PLUGIN)
    d = d.replace("neigh_modify every 1 delay 0 check yes", "neigh_modify every 1 delay 0 check no")
    d = d.replace("run 100", "run 20")
    r = run_lmp(d, tmp_path).ok()
    m = PRUNE_LOG.search(r.out)
    assert m, r.out[-2000:]
    assert float(m.group(2)) == 21.0    # set-up and every step
    assert float(m.group(1)) == 1.0     # set-up only
