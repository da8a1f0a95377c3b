"""A fluid particle that goes through an Adami wall stops the run with a
clear error (fix sphgrid's wall check, on the wall colour
c_w = sum_w V_w W_fw that pair sphgrid sums with the wall state), before any
atom leaves the box; a fluid block that hits the wall slowly bounces off it
and never triggers the check."""

import pytest

from conftest import NP, PLUGIN, run_lmp

# A 10 x 10 block of fluid (dx = 1 mm, h = 1.5 dx, c0 = 10 m/s) moving down
# at v0 onto 6 layers of wall (thicker than the support 2h = 3 dx).
# densitylimit is lifted so that only the wall check can stop the run.
IMPACT = """
units si
dimension 2
atom_style atomic
atom_modify map array
boundary p f p
lattice sq 1.0e-3 origin 0.5 0.5 0
region box block 0 10 -6 30 -0.5 0.5
create_box 2 box
region fluidr block INF INF 4 14 INF INF
region wallr block INF INF -6 0 INF INF
create_atoms 1 region fluidr
create_atoms 2 region wallr
group fluid type 1
group walls type 2
mass * 1.0e-3
plugin load {plugin}
pair_style sphgrid wendland/c2 wall walls adami noslip
pair_coeff * * tait 1000.0 10.0 7.0 mu 1.0e-3
neighbor 2.0e-4 bin
fix sph fluid sphgrid h 1.5e-3 densitylimit 1000
velocity fluid set 0 -{v0} 0 units box
fix 2d all enforce2d
timestep 1.0e-5
thermo 1
thermo_style custom step atoms ke
run {steps}
"""


@pytest.mark.mpi
def test_slow_impact_bounces_without_tripping_the_wall_check(tmp_path):
    # Mach 0.2: the wall pressure stops the block well before it enters the
    # wall; 400 steps cover the approach (4 mm at 2 m/s = 200 steps) and the rebound
    r = run_lmp(IMPACT.format(plugin=PLUGIN, v0=2.0, steps=400), tmp_path, np_=NP).ok()
    assert "Lost atoms" not in r.out


@pytest.mark.mpi
def test_particle_through_the_wall_is_an_error_before_atoms_are_lost(tmp_path):
    # Mach 5: the block is 4 mm above the wall and moves 0.5 mm per step, so it
    # reaches the wall at step 8 and, unchecked, leaves the box through the
    # 6 mm wall by step ~20 (LAMMPS's "Lost atoms")
    r = run_lmp(IMPACT.format(plugin=PLUGIN, v0=50.0, steps=100), tmp_path, np_=NP)
    assert r.rc != 0
    assert "is inside the wall" in r.out and "it went through the wall" in r.out, r.out[-3000:]
    assert "Lost atoms" not in r.out
    step = int(r.out.split("ERROR: fix sphgrid: at step ")[1].split()[0])
    assert 8 <= step <= 20
