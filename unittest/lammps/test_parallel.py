"""Runs of whole decks on SPHGRID_NP ranks (CTest repeats them on 2, 3 and 4):
rank invariance of the Poiseuille example (and, always on 4 ranks, on the
processor grids 1 x 4 and 2 x 2), conservation with walls and gravity
(hydrostatic column), momentum without them."""

import os
from pathlib import Path

import numpy as np
import pytest

from conftest import NP, PLUGIN, read_dump, run_lmp

EPS = np.finfo(float).eps
EXAMPLES = Path(os.environ.get("SPHGRID_EXAMPLES", Path(__file__).resolve().parents[2] / "examples"))


def poiseuille_deck(nsteps_dump="${nsteps}"):
    text = (EXAMPLES / "poiseuille" / "in.poiseuille").read_text()
    dump = ("dump d all custom " + nsteps_dump + " state.dump id type x y vx vy d_rho\n"
            "dump_modify d format float %.17g\n")
    return text.replace("\nrun ", "\n" + dump + "run ", 1)


def assert_same_flow(serial, a, b):
    """The Poiseuille state b equals the serial state a within the round-off
    bound of the rank-invariance test below (same particle order)."""
    umax = 1.0e-4 * 1.0e-6 / (8 * 1.0e-6)
    nsteps = int(serial.out.split("Loop time of")[1].split("for")[1].split()[0])
    assert np.abs(a["vx"]).max() > 0.1 * umax, "the flow must have started"
    bound = 10 * nsteps * 30 * EPS * umax
    assert np.abs(a["vx"] - b["vx"]).max() <= bound
    assert np.abs(a["vy"] - b["vy"]).max() <= bound
    np.testing.assert_allclose(a["d_rho"], b["d_rho"], rtol=10 * nsteps * 30 * EPS)


@pytest.mark.mpi
def test_poiseuille_rank_invariance(tmp_path):
    # Ranks change only the order of the pair sums (ghosts, sorting): round-off
    # of eps per operation. The flow is viscous and stable, so differences do
    # not grow exponentially; after n steps with ~30 neighbours they stay below
    # n * 30 * eps * u_max; x10 margin.
    v = {"plugin": PLUGIN, "N": 10, "tend": 0.05, "prefix": "p"}
    serial = run_lmp(poiseuille_deck(), tmp_path / "np1", np_=1, variables=v).ok()
    par = run_lmp(poiseuille_deck(), tmp_path / f"np{NP}", np_=NP, variables=v).ok()
    a, b = read_dump(tmp_path / "np1" / "state.dump"), read_dump(tmp_path / f"np{NP}" / "state.dump")
    assert len(a["id"]) == len(b["id"]) and (a["id"] == b["id"]).all(), "particles lost"
    assert_same_flow(serial, a, b)



@pytest.mark.parametrize("grid", ["1 4 1", "2 2 1"])
def test_poiseuille_processor_grids(grid, tmp_path):
    # The rank invariance above with the grid forced: 4 ranks as 1 x 4 (four
    # slabs across the channel, each 6 spacings tall: walls and fluid on
    # different ranks) and 2 x 2 (subdomains 4 spacings wide, less than the
    # ghost cut-off 4.4 spacings, so ghosts come from two ranks away). Not
    # marked mpi: it always runs on 4 ranks. Same derivation and tolerance as
    # test_poiseuille_rank_invariance.
    v = {"plugin": PLUGIN, "N": 10, "tend": 0.05, "prefix": "p"}
    deck = poiseuille_deck().replace("\natom_modify", f"\nprocessors {grid}\natom_modify", 1)
    assert f"processors {grid}" in deck
    serial = run_lmp(poiseuille_deck(), tmp_path / "np1", np_=1, variables=v).ok()
    par = run_lmp(deck, tmp_path / "np4", np_=4, variables=v).ok()
    assert f"{grid.replace(' ', ' by ')} MPI processor grid" in par.out
    a, b = read_dump(tmp_path / "np1" / "state.dump"), read_dump(tmp_path / "np4" / "state.dump")
    assert len(a["id"]) == len(b["id"]), "particles lost"
    # create_atoms numbers the particles rank by rank, so on a 2 x 2 grid an
    # ID is another particle than in serial: match them by lattice site
    # (they move by ~1e-7 spacings in this run)
    dx = 1.0e-3 / 10
    for d in (a, b):
        order = np.lexsort((np.round(d["x"] / dx - 0.5), np.round(d["y"] / dx - 0.5)))
        for k in d:
            d[k] = d[k][order]
    assert np.abs(a["x"] - b["x"]).max() < 0.01 * dx and (a["type"] == b["type"]).all()
    assert_same_flow(serial, a, b)

HYDRO = """
variable dx equal 1.0e-3
variable H equal 20*v_dx
variable g equal 9.81
variable c0 equal 10.0*sqrt(v_g*v_H)
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p f p
lattice sq ${dx} origin 0.5 0.5 0
region box block 0 10 -4 30 -0.5 0.5
create_box 2 box
region fluidr block INF INF 0 20 INF INF
region wallr block INF INF -4 0 INF INF
create_atoms 1 region fluidr
create_atoms 2 region wallr
group fluid type 1
group walls type 2
mass * $(1000*v_dx^2)
plugin load PLUGIN
pair_style sphgrid wendland/c2 wall walls adami noslip accel 0 -${g} 0
pair_coeff * * tait 1000.0 ${c0} 7.0 mu 2.0
neighbor $(0.2*v_dx) bin
fix sph fluid sphgrid h $(1.5*v_dx) adaptive yes
fix grav fluid gravity ${g} vector 0 -1 0
fix 2d all enforce2d
dump d all custom 12000 hydro.dump id type x y vx vy d_rho d_p
dump_modify d format float %.17g
run 12000
"""


@pytest.mark.mpi
def test_hydrostatic_column_settles(tmp_path):
    """A 20-particle column on an Adami wall under gravity, c0 = 10 sqrt(gH)
    so the hydrostatic compression gH/c0^2 is 1 %: the column settles to the
    hydrostatic density within a tenth of that compression, with no particle
    through the wall and none lost."""
    run_lmp(HYDRO.replace("PLUGIN", PLUGIN), tmp_path, np_=NP, timeout=600).ok()
    d = read_dump(tmp_path / "hydro.dump")
    assert len(d["id"]) == 240, "particles lost"
    fl = d["type"] == 1
    y, rho = d["y"][fl], d["d_rho"][fl]
    g, H = 9.81, 0.02
    c0 = 10.0 * np.sqrt(g * H)
    B = c0**2 * 1000.0 / 7.0
    rho_h = 1000.0 * (1000.0 * g * (H - y) / B + 1.0) ** (1.0 / 7.0)   # Tait, inverted
    compression = g * H / c0**2
    assert np.abs(rho - rho_h).max() / 1000.0 < 0.1 * compression
    assert y.min() > 0.0, "a particle went through the wall"
    assert np.abs(d["vy"][fl]).max() < 0.01 * np.sqrt(g * H), "not settled"


MOMENTUM = """
units si
dimension 3
atom_style atomic
atom_modify map array
boundary p p p
lattice sc 1.0e-3
region box block 0 8 0 8 0 8
create_box 1 box
create_atoms 1 box
mass 1 1.0e-6
displace_atoms all random 2.0e-4 2.0e-4 2.0e-4 5 units box
velocity all create 3.0e17 4 dist gaussian mom yes
plugin load PLUGIN
pair_style sphgrid cubic artificial 0.1 0.1
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 2.0e-4 bin
fix sph all sphgrid h 1.3e-3
variable hr atom 1.3e-3*(1.0+random(0.0,1.0,31))
set group all d_h v_hr
variable px equal mass(all)*vcm(all,x)
variable py equal mass(all)*vcm(all,y)
variable pz equal mass(all)*vcm(all,z)
variable pabs equal mass(all)*sqrt(ke(all)*2/mass(all))
thermo 100
thermo_style custom step v_px v_py v_pz v_pabs
thermo_modify format float %.17g
timestep 2.0e-5
run 300
"""


def thermo_table(out):
    """The thermo rows of the last run in a log, as an array."""
    lines = out.splitlines()
    start = max(i for i, l in enumerate(lines) if l.split()[:1] == ["Step"])
    rows = []
    for l in lines[start + 1:]:
        if l.startswith("Loop time"):
            break
        rows.append([float(v) for v in l.split()])
    return np.array(rows)


@pytest.mark.mpi
def test_momentum_conserved_in_parallel(tmp_path):
    # total momentum starts at zero (mom yes); pair forces cancel pairwise
    # across ranks too (newton on, reverse communication of ghost forces)
    r = run_lmp(MOMENTUM.replace("PLUGIN", PLUGIN), tmp_path, np_=NP).ok()
    p = thermo_table(r.out)[:, 1:]
    scale = p[:, 3].max()   # |P| scale: M * v_rms
    assert scale > 0.0
    assert np.abs(p[:, :3]).max() <= 300 * 100 * EPS * scale
