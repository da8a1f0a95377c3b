"""Shared helpers of the LAMMPS-driven tests.

The tests talk to a real LAMMPS with the real plugin, two ways:
- in-process through LAMMPS's own Python module (`lammps`), for state checks;
- as a user does, `lmp -in deck` (under mpirun with SPHGRID_NP ranks for the
  tests marked `mpi`), for exit codes, error texts and parallel runs.
CTest sets SPHGRID_PLUGIN, SPHGRID_LMP, SPHGRID_MPIEXEC and SPHGRID_NP.
"""

import os
import subprocess
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

# The plugin under test is the one each test loads (SPHGRID_PLUGIN): none
# loaded at start-up from an activated .venv's LAMMPS_PLUGIN_PATH, in process
# or in a child lmp (the tests that want that set it themselves).
os.environ.pop("LAMMPS_PLUGIN_PATH", None)

PLUGIN = os.environ.get("SPHGRID_PLUGIN", "")
LMP = os.environ.get("SPHGRID_LMP", "")
MPIEXEC = os.environ.get("SPHGRID_MPIEXEC", "mpirun")
NP = int(os.environ.get("SPHGRID_NP", "1"))


def pytest_configure(config):
    config.addinivalue_line("markers", "mpi: runs on SPHGRID_NP ranks; run again by CTest under -np 2, 3 and 4")
    if not PLUGIN or not LMP:
        raise pytest.UsageError("set SPHGRID_PLUGIN and SPHGRID_LMP (ctest does; see unittest/CMakeLists.txt)")


@dataclass
class Run:
    rc: int
    out: str
    cwd: Path

    def ok(self):
        assert self.rc == 0, f"lmp exited with {self.rc}:\n{self.out[-4000:]}"
        assert "ERROR" not in self.out, self.out[-4000:]
        return self


from sphgrid import runner  # noqa: E402
from sphgrid.runner import child_env  # noqa: E402,F401  (the environment for child lmp/mpirun)


def run_lmp(deck, cwd, np_=1, timeout=300, env=None, variables=None):
    """Run `lmp -in in.test` (under mpirun when np_ > 1); stdout+stderr and exit code."""
    cwd = Path(cwd)
    cwd.mkdir(parents=True, exist_ok=True)
    (cwd / "in.test").write_text(deck)
    cmd = runner.command("in.test", variables, lmp=LMP, log="log.lammps", np_=np_, mpiexec=MPIEXEC)
    r = runner.execute(cmd, cwd, env, timeout, "log.lammps")
    if r.timed_out:
        raise subprocess.TimeoutExpired(cmd, timeout, r.output)
    return Run(r.rc, r.output, cwd)


def read_dump(path):
    """Last snapshot of a `dump custom` text file: dict column -> array, sorted by id."""
    lines = Path(path).read_text().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[start].split()[2:]
    data = np.array([[float(v) for v in l.split()] for l in lines[start + 1:]])
    data = data[np.argsort(data[:, cols.index("id")])]
    return {c: data[:, k] for k, c in enumerate(cols)}


@contextmanager
def new_lammps(load=True):
    """An in-process LAMMPS (with the plugin loaded unless load is False), closed after use."""
    from lammps import lammps
    inst = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        if load:
            inst.command(f"plugin load {PLUGIN}")
        yield inst
    finally:
        inst.close()


@pytest.fixture
def lmp():
    """An in-process LAMMPS with the plugin loaded."""
    with new_lammps() as inst:
        yield inst


def gather(inst, name, count=1):
    """A per-atom quantity of all ranks ordered by atom ID (per-rank arrays reorder)."""
    kind = 0 if name in ("id", "type", "mask") else 1
    data = np.array(inst.gather(name, kind, count), dtype=float)
    return data.reshape(-1, count) if count > 1 else data


def lattice_deck(dim=2, n=8, kernel="wendland/c2", hdx=1.3, extra_pair="", fix_args="",
                 perturb=0.0, seed=12345, eos="tait 1000.0 10.0 7.0 pb 50.0 mu 1.0e-3", load=True,
                 enforce2d=True):
    """A periodic lattice of n^dim particles of spacing 1e-3 (SI), ready to run
    (with `plugin load` unless load is False)."""
    dx = 1.0e-3
    zr = "-0.5 0.5" if dim == 2 else f"0 {n}"
    lat = "sq" if dim == 2 else "sc"
    mass = 1000.0 * dx ** dim
    lines = f"""
units si
dimension {dim}
atom_style atomic
atom_modify map array
boundary p p p
lattice {lat} {dx}
region box block 0 {n} 0 {n} {zr}
create_box 1 box
create_atoms 1 box
mass 1 {mass}
{"plugin load " + PLUGIN if load else ""}
pair_style sphgrid {kernel} {extra_pair}
pair_coeff * * {eos}
neighbor {0.1 * hdx * dx} bin
fix sph all sphgrid h {hdx * dx} {fix_args}
"""
    if perturb > 0.0:
        lines += f"displace_atoms all random {perturb * dx} {perturb * dx} {0 if dim == 2 else perturb * dx} {seed} units box\n"
    if dim == 2 and enforce2d:
        lines += "fix 2d all enforce2d\n"
    return lines


# --- the kernels in NumPy (the test oracle): sphgrid.kernels, whose constants
# are those of doc/src/pair_sphgrid.rst and the literature it cites, checked
# against the plugin's own kernel sums in test_kernels.py
from sphgrid.kernels import KERNELS, kernel_w  # noqa: E402,F401


def brute_force_pairs(x, h, box, periodic, kernel, dim):
    """O(N^2) reference: neighbour count and Shepard sum (self included) per
    particle, with the minimum image along periodic directions."""
    kappa = KERNELS[kernel][0]
    d = x[:, None, :] - x[None, :, :]
    for a in range(dim):
        if periodic[a]:
            d[:, :, a] -= box[a] * np.round(d[:, :, a] / box[a])
    r = np.sqrt((d[:, :, :dim] ** 2).sum(axis=2))
    hbar = 0.5 * (h[:, None] + h[None, :])
    inside = r < kappa * hbar
    np.fill_diagonal(inside, False)
    count = inside.sum(axis=1)
    w = np.where(inside, kernel_w(kernel, dim, r, hbar), 0.0).sum(axis=1) + kernel_w(kernel, dim, 0.0, h)
    return count, w
