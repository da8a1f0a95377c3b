"""The chain: the plugin loads (by `plugin load` and from LAMMPS_PLUGIN_PATH),
registers its styles, refuses a LAMMPS it was not built for, and a bad
argument ends the run with the expected ERROR and a non-zero exit."""

import os
from pathlib import Path

from conftest import PLUGIN, lattice_deck, run_lmp

STYLES = [("pair", "sphgrid"), ("fix", "sphgrid"), ("compute", "sphgrid/atom")]


def test_styles_registered(lmp):
    for category, name in STYLES:
        assert lmp.has_style(category, name), (category, name)


def test_plugin_list_names_package(tmp_path):
    r = run_lmp(f"plugin load {PLUGIN}\nplugin list\n", tmp_path).ok()
    for category, name in STYLES:
        assert f"{category} style plugin {name}" in r.out, r.out


def test_autoload_from_plugin_path(tmp_path):
    deck = lattice_deck(load=False) + "plugin list\nrun 2\n"
    r = run_lmp(deck, tmp_path, env={"LAMMPS_PLUGIN_PATH": str(Path(PLUGIN).parent)}).ok()
    assert "pair style plugin sphgrid" in r.out


def test_wrong_lammps_version_is_refused(tmp_path):
    wrong = os.environ["SPHGRID_WRONGVERSION_PLUGIN"]
    r = run_lmp(f"plugin load {wrong}\nregion b block 0 1 0 1 0 1\ncreate_box 1 b\npair_style sphgrid cubic\n",
                tmp_path)
    assert "USER-SPHGRID plugin not loaded: it was built for LAMMPS '1 Jan 2000'" in r.out, r.out
    assert r.rc != 0
    assert "Unrecognized pair style 'sphgrid'" in r.out


def test_bad_argument_gives_error_and_nonzero_exit(tmp_path):
    r = run_lmp(lattice_deck(kernel="lucy") + "run 1\n", tmp_path)
    assert r.rc != 0
    assert "ERROR: Unknown kernel 'lucy' in pair_style sphgrid: use one of cubic, quintic, wendland/c2, wendland/c4" in r.out


def test_clear_unloads_and_reload_works(lmp):
    lmp.command("clear")
    assert not lmp.has_style("pair", "sphgrid")
    lmp.command(f"plugin load {PLUGIN}")
    assert lmp.has_style("pair", "sphgrid")
