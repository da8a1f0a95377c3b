"""The per-particle state lives in stock LAMMPS per-atom storage: it can be
set, dumped, read from Python, and it survives restart and data files."""

import numpy as np
import pytest

from conftest import PLUGIN, gather, lattice_deck, read_dump, run_lmp


def commands(inst, text):
    for line in text.strip().splitlines():
        if line.strip():
            inst.command(line)


def test_set_dump_and_python_access(lmp, tmp_path):
    commands(lmp, lattice_deck(n=6, load=False))
    lmp.command("set atom 3 d_h 0.0015")
    lmp.command("set atom 4 d_rho 1001.0")
    lmp.command(f"dump d all custom 1 {tmp_path}/s.dump id d_h d_rho d_p d_drho")
    lmp.command("run 0")
    d = read_dump(tmp_path / "s.dump")
    assert d["d_h"][2] == 0.0015 and d["d_h"][0] == 0.0013
    assert d["d_rho"][3] == 1001.0 and d["d_rho"][0] == 1000.0
    # Tait with pb: p(rho0) = pb = 50
    assert d["d_p"][0] == 50.0 and d["d_p"][3] > 50.0
    assert np.array_equal(gather(lmp, "d_rho"), d["d_rho"])


RESTART_BASE = lattice_deck(n=8, perturb=0.15, seed=3) + """
velocity all create 1.0e17 11 dist gaussian
timestep 2.0e-5
"""

CONTINUE = f"""
units si
dimension 2
plugin load {PLUGIN}
read_restart mid.restart
pair_style sphgrid wendland/c2
pair_coeff * * tait 1000.0 10.0 7.0 pb 50.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid h 0.0013
fix 2d all enforce2d
timestep 2.0e-5
"""


def final_state(text, cwd, steps):
    text += f"dump d all custom {steps} end.dump id x y vx vy d_rho d_h\ndump_modify d format float %.17g\n"
    text += f"run {steps}\n"
    run_lmp(text, cwd).ok()
    return read_dump(cwd / "end.dump")


def test_restart_continues_the_uninterrupted_run(tmp_path):
    # write_restart stores x, v and the property/atom state in full double
    # precision. The continued run can differ only through the order of the
    # pair sums (atoms come back from the file in another local order): round-off,
    # 1e-16 per operation, amplified at most like exp(c t / h) ~ e^6 over the
    # 40 steps here (c = 10, t = 8e-4, h = 1.3e-3), so 1e-11 of the scale.
    ref = final_state(RESTART_BASE + "run 40\n", tmp_path / "ref", 40)
    run_lmp(RESTART_BASE + "run 40\nwrite_restart mid.restart\n", tmp_path / "split").ok()
    got = final_state(CONTINUE, tmp_path / "split", 40)
    assert len(got["id"]) == len(ref["id"])
    scale = {"x": 8e-3, "y": 8e-3, "vx": np.abs(ref["vx"]).max(), "vy": np.abs(ref["vy"]).max(),
             "d_rho": 1000.0, "d_h": 1.3e-3}
    assert not np.array_equal(ref["d_rho"], np.full_like(ref["d_rho"], 1000.0)), "the state must evolve"
    for k, sc in scale.items():
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-11 * sc, err_msg=k)



@pytest.mark.parametrize("np_continue", [2, 1])
def test_restart_from_2_ranks_continues_the_uninterrupted_run(np_continue, tmp_path):
    # The restart test above with the restart written on 2 ranks, continued
    # on 2 ranks or on 1. The uninterrupted run is on 2 ranks too, so that
    # create_atoms numbers the particles the same way (it numbers them rank by
    # rank) and velocity create gives each the same velocity. Ranks, like the
    # restart, change only the order of the pair sums: the same round-off,
    # amplified at most e^6 over the 40 steps, so the same 1e-11 of the scale.
    def final(text, cwd, steps, np_):
        text += f"dump d all custom {steps} end.dump id x y vx vy d_rho d_h\ndump_modify d format float %.17g\n"
        run_lmp(text + f"run {steps}\n", cwd, np_=np_).ok()
        return read_dump(cwd / "end.dump")

    ref = final(RESTART_BASE + "run 40\n", tmp_path / "ref", 40, 2)
    w = run_lmp(RESTART_BASE + "run 40\nwrite_restart mid.restart\n", tmp_path / "split", np_=2).ok()
    assert "2 by 1 by 1 MPI processor grid" in w.out
    got = final(CONTINUE, tmp_path / "split", 40, np_continue)
    assert len(got["id"]) == len(ref["id"]) == 64
    scale = {"x": 8e-3, "y": 8e-3, "vx": np.abs(ref["vx"]).max(), "vy": np.abs(ref["vy"]).max(),
             "d_rho": 1000.0, "d_h": 1.3e-3}
    assert not np.array_equal(ref["d_rho"], np.full_like(ref["d_rho"], 1000.0)), "the state must evolve"
    for k, sc in scale.items():
        np.testing.assert_allclose(got[k], ref[k], rtol=0, atol=1e-11 * sc, err_msg=k)

def test_data_file_carries_the_state(tmp_path):
    text = lattice_deck(n=6) + "set atom 2 d_h 0.0014\nrun 5\nwrite_data out.data\n"
    text += "dump d all custom 1 a.dump id d_rho d_h\ndump_modify d format float %.17g\nrun 0\n"
    run_lmp(text, tmp_path).ok()
    data = (tmp_path / "out.data").read_text()
    assert "sph_SPHGRID_H" in data and "sph_SPHGRID_STATE" in data
    reread = f"""
units si
dimension 2
atom_style atomic
fix sph_SPHGRID_H all property/atom d_h ghost yes
fix sph_SPHGRID_STATE all property/atom d_rho d_drho d_p
read_data out.data fix sph_SPHGRID_H NULL sph_SPHGRID_H fix sph_SPHGRID_STATE NULL sph_SPHGRID_STATE
plugin load {PLUGIN}
pair_style sphgrid wendland/c2
pair_coeff * * tait 1000.0 10.0 7.0 pb 50.0 mu 1.0e-3
neighbor 1.3e-4 bin
fix sph all sphgrid
dump d all custom 1 b.dump id d_rho d_h
dump_modify d format float %.17g
run 0
"""
    run_lmp(reread, tmp_path).ok()
    a, b = read_dump(tmp_path / "a.dump"), read_dump(tmp_path / "b.dump")
    np.testing.assert_array_equal(a["d_h"], b["d_h"])
    # write_data prints %.16g or better: the density is exact to the last digit or two
    np.testing.assert_allclose(a["d_rho"], b["d_rho"], rtol=1e-15)


def test_state_survives_unfix_and_redefinition(lmp):
    commands(lmp, lattice_deck(n=6, load=False))
    lmp.command("set atom 3 d_h 0.0015")
    lmp.command("run 0")
    lmp.command("fix sph all sphgrid adaptive yes")   # same ID: replaces the fix
    lmp.command("run 0")
    assert gather(lmp, "d_h")[2] == 0.0015
    lmp.command("unfix sph")
    lmp.command("fix again all sphgrid")
    lmp.command("run 0")
    assert gather(lmp, "d_h")[2] == 0.0015 and gather(lmp, "d_h")[0] == 1.3 * 1.0e-3
