"""The READMEs' commands as a user types them, after scripts/setup.sh:
`source .venv/bin/activate` puts `lmp` (the cached LAMMPS build) on PATH and
the plugin's folder build/plugins on LAMMPS_PLUGIN_PATH, so that in a copy of
examples/poiseuille `mpirun -np 2 lmp -in in.poiseuille` runs, and
`import lammps` in that shell is the same build with the plugin loaded.

Each command runs in `bash -c` from an environment without what the activate
script must provide (the .venv on PATH, LAMMPS_PLUGIN_PATH, Open MPI's
root and oversubscription settings)."""

import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

from conftest import child_env

REPO = Path(__file__).resolve().parents[2]
VENV = REPO / ".venv"
EXAMPLES = Path(os.environ.get("SPHGRID_EXAMPLES", REPO / "examples"))

# the short run of examples/poiseuille/README.md: 45 steps of the default deck
SHORT_RUN = "mpirun -np 2 lmp -in in.poiseuille -var tend 0.05"
PROVIDED = ("LAMMPS_PLUGIN_PATH", "OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM",
            "OMPI_MCA_rmaps_base_oversubscribe", "VIRTUAL_ENV", "PYTHONHOME")


def user_shell(commands, cwd, timeout=300):
    """`source .venv/bin/activate && commands` in bash, from a shell without the venv."""
    env = {k: v for k, v in child_env().items() if k not in PROVIDED}
    venv_bin = str(VENV / "bin")
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and os.path.realpath(p) != os.path.realpath(venv_bin))
    script = f"source {shlex.quote(str(VENV / 'bin' / 'activate'))} && {commands}"
    p = subprocess.run(["bash", "--noprofile", "--norc", "-c", script], cwd=cwd, env=env,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    return p.returncode, p.stdout


def profile_blocks(path):
    """(step, vx of each bin) of each block of a fix ave/chunk file (columns Chunk Coord1 Ncount vx)."""
    lines = [l.split() for l in Path(path).read_text().splitlines() if l.strip() and not l.startswith("#")]
    blocks, i = [], 0
    while i < len(lines):
        step, nrows = int(lines[i][0]), int(lines[i][1])
        blocks.append((step, [float(r[3]) for r in lines[i + 1:i + 1 + nrows]]))
        i += 1 + nrows
    return blocks


def lammps_prefix():
    """The LAMMPS build scripts/setup.sh set up (build/sphgrid.env)."""
    env = dict(l.split("=", 1) for l in (REPO / "build" / "sphgrid.env").read_text().splitlines() if "=" in l)
    return Path(env["LAMMPS_PREFIX"])


def test_setup_made_lmp_and_plugin_path():
    lmp = VENV / "bin" / "lmp"
    assert os.access(lmp, os.X_OK), f"{lmp} missing: scripts/setup.sh writes it"
    plugins = sorted(p.name for p in (REPO / "build" / "plugins").iterdir())
    assert plugins == ["sphgridplugin.so"], plugins  # the wrong-version test plugin is not on the path
    assert (REPO / "build" / "plugins" / "sphgridplugin.so").resolve() == (REPO / "build" / "sphgridplugin.so").resolve()


def test_poiseuille_as_the_readme_types_it(tmp_path):
    readme = (EXAMPLES / "poiseuille" / "README.md").read_text()
    assert SHORT_RUN in readme, "the command this test runs is no longer in examples/poiseuille/README.md"
    work = tmp_path / "poiseuille"
    work.mkdir()
    for f in (EXAMPLES / "poiseuille").glob("in.*"):
        shutil.copy(f, work)
    rc, out = user_shell(f"cd {shlex.quote(str(work))} && {SHORT_RUN}", tmp_path)
    assert rc == 0, out[-4000:]
    assert "ERROR" not in out, out[-4000:]
    log = (work / "log.lammps").read_text()
    assert f"Loaded 1 plugins from {REPO / 'build' / 'plugins'}" in log, log[:3000]
    m = re.search(r"Loop time of \S+ on (\d+) procs for (\d+) steps with (\d+) atoms", log)
    assert m and m.groups() == ("2", "45", "272"), log[-3000:]
    # the same start as the reference log (N = 20, 2 ranks): kinetic energy at step 45
    ref = (EXAMPLES / "poiseuille" / "log.4Feb25.poiseuille.g++.2").read_text()
    row = re.compile(r"^\s+45\s+0\.05\s+(\S+)", re.M)
    ke, ke_ref = float(row.search(log).group(1)), float(row.search(ref).group(1))
    assert abs(ke / ke_ref - 1.0) < 1e-3, (ke, ke_ref)
    blocks = profile_blocks(work / "poiseuille.profile")
    assert [b[0] for b in blocks] == [9 * k for k in range(6)], [b[0] for b in blocks]
    vx = blocks[-1][1]
    assert len(vx) == 20 and min(vx) > 0.0, vx  # the flow has started in every bin


def test_python_in_the_activated_shell_has_the_plugin(tmp_path):
    check = ("import os, lammps\n"
             "L = lammps.lammps(cmdargs=['-log', 'none', '-nocite'])\n"
             "L.command('plugin list')\n"
             "print('styles', L.has_style('pair', 'sphgrid'), L.has_style('fix', 'sphgrid'),"
             " L.has_style('compute', 'sphgrid/atom'))\n"
             "print('liblammps', os.path.realpath(L.lib._name))\n"
             "L.close()\n")
    (tmp_path / "check.py").write_text(check)
    # and lmp of that shell: which binary runs (the shell command's parent is lmp)
    (tmp_path / "in.exe").write_text('shell "readlink -f /proc/$PPID/exe > lmp.exe"\n')
    rc, out = user_shell("command -v lmp python && python check.py && lmp -nocite -log none -in in.exe",
                         tmp_path, timeout=120)
    assert rc == 0, out
    assert out.splitlines()[:2] == [str(VENV / "bin" / "lmp"), str(VENV / "bin" / "python")], out
    assert "pair style plugin sphgrid" in out and "styles True True True" in out, out
    prefix = lammps_prefix().resolve()
    lib = Path(re.search(r"^liblammps (.+)$", out, re.M).group(1))
    assert lib.parent == prefix / "lib", (lib, prefix)
    assert Path((tmp_path / "lmp.exe").read_text().strip()) == prefix / "bin" / "lmp", out
