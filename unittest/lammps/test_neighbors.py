"""Neighbour completeness: on random particles whose h varies by a factor of
4, the pairs pair sphgrid uses (counted by compute sphgrid/atom on the pair's
own list with the same support test) equal an O(N^2) enumeration, for every
search (the paper's grid, LAMMPS's default bins, a deck's binsize, brute-force
nsq), with periodic boundaries, on SPHGRID_NP ranks."""

import numpy as np
import pytest

from conftest import NP, PLUGIN, brute_force_pairs, read_dump, run_lmp

H0 = 1.0e-3
SEARCHES = {
    "paper": ("", "bin", ""),
    "lammps-bins": ("bins lammps", "bin", ""),
    "deck-binsize": ("", "bin", f"neigh_modify binsize {1.7 * H0}"),
    "nsq": ("", "nsq", ""),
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
                    "nsq": "brute-force search (neighbor nsq)"}[search]
    assert expected_log in r.out
