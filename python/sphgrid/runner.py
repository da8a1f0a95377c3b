"""Running LAMMPS's ``lmp``: the one place that finds it, builds its command
line and runs it, for every tool of the package (validate, study,
stability, fuzz) and for the benchmarks in bench/.

- :func:`read_env`: the paths scripts/setup.sh wrote to build/sphgrid.env
  (SPHGRID_LMP, SPHGRID_PLUGIN, SPHGRID_PYTHON, ...), overridable by the
  environment; :func:`tools` the lmp and plugin of them, or a clear error.
- :func:`command`: ``lmp -in DECK -log LOG [-screen S] [-nocite] -var K V ...``,
  under ``mpirun -np N`` for more than one rank, optionally under ``nice``
  or another wrapper (``perf stat``).
- :func:`start` / :func:`execute` / :func:`run`: run a command in a folder
  with :func:`child_env` (one OpenMP thread), in a process group of its own,
  killed as a whole at the time bound. The :class:`Result` holds the exit
  code, the output (stdout and stderr), the text of the log file, the wall
  clock, whether the time bound was hit and the peak resident memory.

What the output says is read by :mod:`sphgrid.logs`.
"""

import os
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

NO_TOOLS = ("no lmp/plugin found: run scripts/setup.sh (or make) first, "
            "or set SPHGRID_LMP and SPHGRID_PLUGIN")

# the variables of build/sphgrid.env that the environment may override
ENV_KEYS = ("SPHGRID_LMP", "SPHGRID_PLUGIN", "SPHGRID_MPIEXEC")

# MPI variables a child may keep: those that let mpirun run as root or oversubscribe
_KEEP = ("OMPI_ALLOW_RUN_AS_ROOT", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "OMPI_MCA_rmaps_base_oversubscribe")


def repo_root():
    return Path(__file__).resolve().parents[2]


def read_env():
    """Paths written by scripts/setup.sh (build/sphgrid.env), overridable by the environment."""
    env = {}
    f = repo_root() / "build" / "sphgrid.env"
    if f.exists():
        for line in f.read_text().splitlines():
            if "=" in line:
                k, v = line.split("=", 1)
                env[k] = v
    for k in ENV_KEYS:
        if os.environ.get(k):
            env[k] = os.environ[k]
    return env


def tools(plugin=True):
    """(lmp, plugin) from :func:`read_env`; RuntimeError when lmp (or, with
    plugin, the plugin) is unknown. The plugin is None when not asked for and unknown."""
    env = read_env()
    lmp, so = env.get("SPHGRID_LMP"), env.get("SPHGRID_PLUGIN")
    if not lmp or (plugin and not so):
        raise RuntimeError(NO_TOOLS)
    return lmp, so


def child_env(extra=None):
    """The environment for a child lmp or mpirun: without the MPI singleton
    variables an in-process LAMMPS of this process left behind (a child
    mpirun would take them for an enclosing job and fail)."""
    e = {k: v for k, v in os.environ.items()
         if k in _KEEP or not k.startswith(("OMPI_", "PMIX_", "OPAL_", "PRTE_"))}
    e.update(extra or {})
    return e


def arguments(variables=None, *, log="none", screen=None, nocite=True):
    """lmp's options after ``-in DECK``: ``-log LOG [-screen SCREEN] [-nocite] -var K V ...``
    (variables in their order); also the cmdargs of an in-process LAMMPS."""
    args = ["-log", str(log)]
    if screen is not None:
        args += ["-screen", str(screen)]
    if nocite:
        args.append("-nocite")
    for k, v in (variables or {}).items():
        args += ["-var", str(k), str(v)]
    return args


def command(deck, variables=None, *, lmp=None, log="none", screen=None, nocite=True, np_=1, mpiexec=None,
            bind=None, nice=None, wrapper=()):
    """The command line of one lmp run: ``lmp -in DECK`` and :func:`arguments`, under
    ``MPIEXEC -np N --allow-run-as-root --oversubscribe [--bind-to BIND]`` for np_ > 1, then
    under ``nice -n NICE`` and ``wrapper``. lmp and mpiexec default to SPHGRID_LMP and
    SPHGRID_MPIEXEC (else mpirun)."""
    env = read_env() if lmp is None or (np_ > 1 and mpiexec is None) else {}
    if lmp is None:
        lmp = env.get("SPHGRID_LMP")
        if not lmp:
            raise RuntimeError(NO_TOOLS)
    cmd = [str(lmp), "-in", str(deck)] + arguments(variables, log=log, screen=screen, nocite=nocite)
    if np_ > 1:
        mpi = [mpiexec or env.get("SPHGRID_MPIEXEC", "mpirun"), "-np", str(np_), "--allow-run-as-root",
               "--oversubscribe"]
        cmd = mpi + (["--bind-to", bind] if bind else []) + cmd
    if nice is not None:
        cmd = ["nice", "-n", str(nice)] + cmd
    return list(wrapper) + cmd


@dataclass
class Result:
    """What one run gave: exit code (negative: killed by that signal), output
    (stdout and stderr in one), the log file's text ('' without one), wall clock (s),
    whether it was killed at the time bound, peak resident memory (bytes: the kernel's
    maxrss of the child, which on Linux also counts this process's memory up to the
    child's exec)."""
    command: list
    rc: int
    output: str
    wall_time: float
    timed_out: bool = False
    log: str = ""
    max_rss: float = 0.0
    cwd: Path = field(default=None, repr=False)

    def check(self, what="lmp"):
        """The result itself when it ended with exit 0 in time, else RuntimeError with the end
        of the log (or of the output)."""
        if self.timed_out or self.rc != 0:
            why = "timed out" if self.timed_out else f"exit {self.rc}"
            raise RuntimeError(f"{what} failed ({why}):\n{(self.log or self.output)[-3000:]}")
        return self


class Launch:
    """A command started in a process group of its own, its output read as it comes;
    :meth:`finish` waits for it (killing the group at the time bound) and gives the Result."""

    def __init__(self, cmd, cwd=".", env=None, timeout=None, log=None):
        """env: the whole environment of the child (None: this process's)."""
        self.cmd = [str(c) for c in cmd]
        self.cwd = Path(cwd)
        self.cwd.mkdir(parents=True, exist_ok=True)
        self.log = self.cwd / log if log and str(log) != "none" else None
        if self.log is not None and self.log.exists():
            self.log.unlink()      # a stale log must not pass for this run's
        self.timed_out = False
        self._done = False
        self._lock = threading.Lock()
        self._chunks = []
        self.t0 = time.time()
        self.proc = subprocess.Popen(self.cmd, cwd=self.cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     env=env, start_new_session=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()
        self._timer = None
        if timeout is not None:
            self._timer = threading.Timer(timeout, self._expire)
            self._timer.daemon = True
            self._timer.start()

    def _read(self):
        for chunk in iter(lambda: self.proc.stdout.read1(65536), b""):
            self._chunks.append(chunk)

    def _kill(self):
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def _expire(self):
        with self._lock:
            if not self._done:
                self.timed_out = True
                self._kill()

    def finish(self):
        try:
            _, status, usage = os.wait4(self.proc.pid, 0)
        except BaseException:          # Ctrl-C: the run's own process group does not get it
            self._kill()
            raise
        wall = time.time() - self.t0
        with self._lock:
            self._done = True
            self.proc.returncode = os.waitstatus_to_exitcode(status)
        if self._timer is not None:
            self._timer.cancel()
        self._reader.join(5.0)
        if self._reader.is_alive():    # a left-over child of the run holds the output open
            self._kill()
            self._reader.join()
        self.proc.stdout.close()
        out = b"".join(self._chunks).decode(errors="replace")
        text = self.log.read_text(errors="replace") if self.log is not None and self.log.exists() else ""
        return Result(self.cmd, self.proc.returncode, out, wall, self.timed_out, text,
                      usage.ru_maxrss * 1024.0, self.cwd)


def start(cmd, cwd=".", env=None, timeout=None, log=None):
    """Start a command (see :class:`Launch`): env is added to :func:`child_env` (OMP_NUM_THREADS=1
    unless given), log names the log file the run writes in cwd."""
    return Launch(cmd, cwd, child_env({"OMP_NUM_THREADS": "1", **(env or {})}), timeout, log)


def execute(cmd, cwd=".", env=None, timeout=None, log=None):
    """Run a command to its end or its time bound: a :class:`Result` (never raises for a failed run)."""
    return start(cmd, cwd, env, timeout, log).finish()


def run(deck, variables=None, cwd=".", *, timeout=None, env=None, **options):
    """Run lmp on a deck in cwd (the options of :func:`command`: log, screen, np_, ...); a
    :class:`Result`, whatever the exit."""
    return execute(command(deck, variables, **options), cwd, env, timeout, options.get("log", "none"))
