"""Stability suite: stiff and extreme cases of USER-SPHGRID, each run through
``lmp`` with its expected outcome, and a report of what happened.

The cases (``examples/stability/``, decks ``in.channel``, ``in.column`` and
``in.lattice``; ``--list`` prints them) cover the regimes a weakly
compressible SPH run meets: low and high Reynolds number, a very high sound
speed, a very high viscosity, a gravity-dominated column; a fixed time step
under and over each limit of fix sphgrid (CFL, viscous, force: Morris, Fox &
Zhu 1997, eq. 25-27); 4 particles across a channel and 10^6 particles;
h/dx from 1.0 to 2.5, h varying 10x, one particle with 20x h; the pairing
instability (Dehnen & Aly 2012), the tensile instability (Swegle et al. 1995;
Monaghan 2000) and the background pressure; the time integration of the
continuity density on inviscid sound waves.

For each case the tool records the outcome (stable; stopped with an ERROR of
the package; a WARNING; or a FAILURE of the package: NaN in the output, lost
atoms, fluid particles outside the walls, a crash or a hang), the largest
|rho/rho0 - 1|, the kinetic energy against the expected one (the analytic
channel flow; the total energy for the inviscid cases), the time step and
the limits of fix sphgrid (its vector f_ID[1..4]), the wall-clock time, and
whether all of this met the case's expectation. It writes ``report.json`` and
``report.md`` into the output folder (default examples/stability).

Command line: ``sphgrid-stability`` (all cases), ``--cases NAME ...``,
``--np 2``, ``--quick`` (shorter runs, 10^5 instead of 10^6 particles),
``--out DIR``, ``--list``. The exit status is 1 when a run ended in a package
failure, 0 otherwise (an expectation that was not met is reported, not an exit).
"""

import argparse
import json
import math
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import analytic
from .validate import child_env, read_env, repo_root

# ---------------------------------------------------------------------------
# linear stability of the time integration on a square lattice (2D)
# ---------------------------------------------------------------------------
# Kernels W = sigma2 / h^2 f(q) (constants: doc/src/pair_sphgrid.rst, ../shared/reference/sph-facts.md).


def _pos(t, n):
    return np.where(t > 0.0, t, 0.0) ** n


KERNELS_2D = {
    "cubic": (2.0, 10.0 / (7.0 * np.pi),
              lambda q: np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, 0.25 * _pos(2.0 - q, 3))),
    "quintic": (3.0, 7.0 / (478.0 * np.pi),
                lambda q: _pos(3.0 - q, 5) - 6.0 * _pos(2.0 - q, 5) + 15.0 * _pos(1.0 - q, 5)),
    "wendland/c2": (2.0, 7.0 / (4.0 * np.pi), lambda q: _pos(1.0 - q / 2.0, 4) * (2.0 * q + 1.0)),
    "wendland/c4": (2.0, 9.0 / (4.0 * np.pi),
                    lambda q: _pos(1.0 - q / 2.0, 6) * (35.0 / 12.0 * q**2 + 3.0 * q + 1.0)),
}


def lattice_margins(kernel, hdx, eta=0.01, nk=81):
    """How far a fixed time step may exceed the CFL and viscous limits of fix sphgrid (Morris et al.
    1997: 0.25 h/c and 0.125 h^2/nu) before the kick-drift-kick integration of a fluid at rest on a
    square lattice (spacing dx, h = hdx dx) becomes unstable.

    Linearised about rest (p = 0), the pressure term makes each Fourier mode k an oscillator with
    omega(k) = c (m/rho) |S(k)|, S(k) = sum_j grad W(r_j) sin(k.r_j); velocity Verlet is stable for
    omega dt < 2. Morris's viscous term makes each velocity mode decay at
    lambda(k) = -2 nu (m/rho) sum_j F_j r_j^2 / (r_j^2 + eta^2 h^2) (1 - cos k.r_j), grad W = F r;
    the half-step velocity of kick-drift-kick then follows v <- (1 - lambda dt) v, stable for
    lambda dt < 2. Returns {"cfl": dt_crit / (0.25 h/c), "viscous": dt_crit / (0.125 h^2/nu)}
    (the largest omega and lambda over a grid of k in the Brillouin zone)."""
    kappa, sigma, f = KERNELS_2D[kernel]
    h = float(hdx)
    R = int(math.ceil(kappa * h)) + 1
    ij = np.array([(i, j) for i in range(-R, R + 1) for j in range(-R, R + 1) if (i, j) != (0, 0)], float)
    r = np.hypot(ij[:, 0], ij[:, 1])
    ij, r = ij[r < kappa * h], r[r < kappa * h]
    dq = 1.0e-6
    q = r / h
    dfdq = (f(q + dq) - f(np.maximum(q - dq, 0.0))) / (q + dq - np.maximum(q - dq, 0.0))
    F = sigma / h**3 * dfdq / r          # grad W = F r, with dx = 1 and m / rho = dx^2 = 1
    k = np.linspace(-np.pi, np.pi, nk)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    ph = kx.ravel()[:, None] * ij[None, :, 0] + ky.ravel()[:, None] * ij[None, :, 1]
    S = np.stack([(np.sin(ph) * (F * ij[:, a])).sum(axis=1) for a in (0, 1)], axis=1)
    omega = np.hypot(S[:, 0], S[:, 1]).max()                     # times c / dx
    lam = (-(2.0 * F * r**2 / (r**2 + eta**2 * h**2)) * (1.0 - np.cos(ph))).sum(axis=1).max()   # nu / dx^2
    return {"cfl": float((2.0 / omega) / (0.25 * h)), "viscous": float((2.0 / lam) / (0.125 * h * h))}


def expected_for_factor(factor, margin):
    """The outcome the linear analysis predicts for dt = factor x a limit: stable below the critical
    factor (margin), unstable above it (then the package must stop with an ERROR)."""
    return "stable" if factor < margin else "error"


# ---------------------------------------------------------------------------
# the cases
# ---------------------------------------------------------------------------

# thresholds used by several expectations, each with its reason
KE_TOL_CHANNEL = 0.03   # |KE/KE_exact - 1| of a resolved channel (N = 20, h >= 1.5 dx): the steady L2 velocity
                        # error is 0.57 % at h = 2 dx (examples/poiseuille/README.md), ~1.2 % in KE (the re-low
                        # case); a steady start relaxes toward that discrete steady state; 3 % leaves room
DRHO_WEAK = 0.05        # weakly compressible: |rho/rho0 - 1| well inside densitylimit 0.5; the decks choose c0
                        # for ~1 % (Morris et al. 1997)
VY_TOL = 0.01           # a parallel channel flow: |vy| < 1 % of umax (a transverse instability grows beyond)
# inviscid runs started with kinetic energy KE0 only: velocity Verlet keeps a modified energy, so |E(t) - E(0)|
# stays below about (omega_max dt)^2 / 4 KE0 = (dt / dt_crit)^2 KE0 (dt_crit = 2 / omega_max, lattice_margins)
PAIRED_NN = 0.5         # a particle is paired when its nearest neighbour is closer than 0.5 dx
CLUMP_NN = 0.8          # clumped: nearest neighbour closer than 0.8 dx; a start displaced by at most
                        # 0.05 dx per coordinate has none below 0.9 dx, so only the dynamics can make them


@dataclass
class Case:
    name: str
    family: str
    deck: str                 # channel, column or lattice
    what: str                 # one line for the table
    variables: dict
    expect: dict              # see check_case()
    quick: dict = field(default_factory=dict)   # variable overrides under --quick
    compare: dict = None      # a second run with these overrides (same forces expected)
    timeout: float = 600.0


def _cases():
    C = []
    add = C.append
    # --- regimes: adaptive time step on the channel (in.channel) ----------------------------------
    add(Case("re-low", "regime", "channel",
             "Re = 1e-3 channel from rest to t = L^2/nu: the viscous limit dominates",
             {"Re": 1e-3, "tend": 1.0},
             {"outcome": "stable", "binds": "viscous", "ke_tol": KE_TOL_CHANNEL, "drho_max": DRHO_WEAK},
             quick={"tend": 0.3}))
    add(Case("viscosity-high", "regime", "channel",
             "mu = 10 Pa s (1e4 x water), same body force: the viscous limit far below the CFL limit",
             {"nu": 1.0e-2, "Re": 1.25e-10, "tend": 1.0},
             {"outcome": "stable", "binds": "viscous", "ke_tol": KE_TOL_CHANNEL, "drho_max": DRHO_WEAK},
             quick={"tend": 0.3}))
    for re_ in (100, 1000):
        add(Case(f"re-{re_}", "regime", "channel",
                 f"Re = {re_} channel started on its steady profile, 5 L/umax, continuity density",
                 {"Re": re_, "start": "steady", "tend": 5.0 / re_},
                 {"outcome": "stable", "binds": "cfl", "ke_tol": KE_TOL_CHANNEL, "vy_max": VY_TOL, "drho_max": DRHO_WEAK},
                 quick={"tend": 2.0 / re_}))
        add(Case(f"re-{re_}-summation", "regime", "channel",
                 f"the same Re = {re_} channel with density summation",
                 {"Re": re_, "start": "steady", "tend": 5.0 / re_, "density": "summation"},
                 {"outcome": "stable", "binds": "cfl", "ke_tol": KE_TOL_CHANNEL, "vy_max": VY_TOL, "drho_max": DRHO_WEAK},
                 quick={"tend": 2.0 / re_}))
    add(Case("c-high", "regime", "channel",
             "c0/umax = 1000 (Re = 1, steady start), 4000 steps: the CFL limit dominates",
             {"Re": 1.0, "cu": 1000, "start": "steady", "nsteps": 4000},
             {"outcome": "stable", "binds": "cfl", "ke_tol": KE_TOL_CHANNEL, "vy_max": VY_TOL, "drho_max": DRHO_WEAK},
             quick={"nsteps": 1500}))
    add(Case("c-high-summation", "regime", "channel",
             "the same c0/umax = 1000 channel with density summation",
             {"Re": 1.0, "cu": 1000, "start": "steady", "nsteps": 4000, "density": "summation"},
             {"outcome": "stable", "binds": "cfl", "ke_tol": KE_TOL_CHANNEL, "vy_max": VY_TOL, "drho_max": DRHO_WEAK},
             quick={"nsteps": 1500}))
    # --- gravity: the column (in.column) ------------------------------------------------------------
    add(Case("column", "gravity", "column",
             "hydrostatic column, c0 = 10 sqrt(gH) (compression 1 %), 2 sqrt(H/g)",
             {},
             {"outcome": "stable", "binds": "cfl", "drho_max": DRHO_WEAK}, quick={"tend": 1.0}))
    add(Case("column-gravity-dominated", "gravity", "column",
             "c0 = 0.2 sqrt(gH): g h / c0^2 = 1.9 > 1, so the force limit binds and the column "
             "cannot be weakly compressible (g H / c0^2 = 25)",
             {"cg": 0.2, "mu": 0.05},
             {"outcome": "error", "error_contains": "density", "binds": "force"}))
    add(Case("column-gravity-dominated-nolimit", "gravity", "column",
             "the same with densitylimit 5 (the density check relaxed): the fluid sinks into the wall",
             {"cg": 0.2, "mu": 0.05, "densitylimit": 5.0, "tend": 4.0},
             {"outcome": "error", "error_contains": "wall"}))
    # --- fixed time step just under and over each limit ----------------------------------------------
    # the outcome over a limit is the one the linear analysis of the lattice predicts (lattice_margins:
    # for wendland/c2 at h = 2 dx the time integration is stable to 7.0 x the CFL limit and 2.35 x the
    # viscous limit); every step over a limit must also be warned about at set-up
    mg = lattice_margins("wendland/c2", 2.0)
    visc = {"Re": 1e-3, "dtmode": "fixed", "dtlimit": "viscous", "tend": 1.0}
    for f in (0.9, 2.0, 3.0, 4.0):
        out = expected_for_factor(f, mg["viscous"])
        add(Case(f"dt-viscous-{f:g}", "time step", "channel",
                 f"Re = 1e-3 channel, dt = {f:g} x viscous limit (critical factor {mg['viscous']:.2f})",
                 {**visc, "dtfactor": f},
                 {"outcome": out, "warn": f > 1.0, **({"ke_tol": KE_TOL_CHANNEL} if out == "stable" else {})},
                 quick={"tend": 0.3}))
    # c0/umax = 300: the summation channel keeps its KE within 1.3 % (at 1000 it dips 4.7 %: c-high-summation)
    cfl = {"Re": 1.0, "cu": 300, "start": "steady", "density": "summation", "dtmode": "fixed",
           "dtlimit": "cfl"}
    for f in (0.9, 2.0, 4.0, 8.0):
        out = expected_for_factor(f, mg["cfl"])
        n = int(2000 / f)
        add(Case(f"dt-cfl-{f:g}", "time step", "channel",
                 f"c0/umax = 300 channel (summation), dt = {f:g} x CFL limit (critical factor "
                 f"{mg['cfl']:.2f}), {n} steps",
                 {**cfl, "dtfactor": f, "nsteps": n},
                 {"outcome": out, "warn": f > 1.0, **({"ke_tol": KE_TOL_CHANNEL} if out == "stable" else {})},
                 quick={"nsteps": max(100, n // 3)}))
    add(Case("dt-cfl-0.9-continuity", "time step", "channel",
             "dt = 0.9 x CFL limit as dt-cfl-0.9, with continuity density (the default)",
             {**cfl, "density": "continuity", "dtfactor": 0.9, "nsteps": 2222},
             {"outcome": "stable", "warn": False, "ke_tol": KE_TOL_CHANNEL}, quick={"nsteps": 800}))
    force = {"cg": 0.2, "mu": 0.05, "dtmode": "fixed", "dtlimit": "force"}
    add(Case("dt-force-0.9", "time step", "column",
             "gravity-dominated column, dt = 0.9 x force limit (no weakly compressible run exists)",
             {**force, "dtfactor": 0.9}, {"outcome": "error", "error_contains": "density", "warn": False}))
    add(Case("dt-force-2", "time step", "column", "dt = 2 x force limit",
             {**force, "dtfactor": 2.0}, {"outcome": "error", "warn": True}))
    # --- resolution ---------------------------------------------------------------------------------
    add(Case("N4", "resolution", "channel", "4 particles across the channel (h = 2 dx = L/2), Re = 0.0125",
             {"N": 4, "tend": 1.0}, {"outcome": "stable", "binds": "viscous"}))
    add(Case("N1e6", "resolution", "lattice",
             "10^6 particles (1000 x 1000 periodic lattice, summation, pb > 0), 5 steps",
             {"n": 1000, "nsteps": 5, "density": "summation", "pb": 14285.7, "mu": 2.5, "hdx": 1.3,
              "dumpfile": "no", "nthermo": 5},
             {"outcome": "stable"}, quick={"n": 316}, timeout=900))
    # --- smoothing length ---------------------------------------------------------------------------
    for hdx in (1.0, 1.5, 2.0, 2.5):
        add(Case(f"hdx-{hdx}", "smoothing length", "channel",
                 f"h/dx = {hdx}, Re = 0.0125 channel from rest to t = L^2/nu",
                 {"hdx": hdx, "tend": 1.0},
                 {"outcome": "stable", "binds": "viscous", **({} if hdx < 1.5 else {"ke_tol": KE_TOL_CHANNEL})},
                 quick={"tend": 0.3}))
    add(Case("h-varying-10x", "smoothing length", "channel",
             "h from 1.0 dx to 10 dx along the flow (d_h per atom), Re = 0.0125, to t = 0.05 L^2/nu",
             {"hdx": 1.0, "hvar": 10.0, "nx": 40, "tend": 0.05},
             {"outcome": "stable", "binds": "viscous"}, quick={"tend": 0.02}))
    add(Case("h-one-20x", "smoothing length", "lattice",
             "one particle with 20x h in a 60 x 60 lattice: the grid warns; neighbor multi with that "
             "particle in a type of its own gives the same forces",
             {"n": 60, "hbig": 20.0, "hdx": 1.3, "nsteps": 5, "density": "summation", "pb": 14285.7,
              "mu": 2.5, "nthermo": 5},
             {"outcome": "stable", "warn": True, "same_forces": True},
             compare={"bigtype": 2, "neigh": "multi"}))
    # --- kernel instabilities (summation density: the SPH analysed by Dehnen & Aly 2012) ------------
    for kern, hdx in (("cubic", 1.3), ("cubic", 2.5), ("cubic", 3.0), ("wendland/c2", 2.5),
                      ("wendland/c2", 3.0)):
        pairs = kern == "cubic" and hdx >= 2.5
        add(Case(f"pairing-{kern.replace('/', '')}-{hdx}", "kernel", "lattice",
                 f"{kern}, h/dx = {hdx}, p = pb > 0, perturbed lattice at rest, 400 h/c0",
                 {"kernel": kern, "hdx": hdx, "density": "summation", "pb": 14285.7, "mu": 2.5,
                  "tend": 400},
                 {"outcome": "stable", "paired": pairs}, quick={"tend": 200}))
    add(Case("tensile-p<0", "kernel", "lattice",
             "wendland/c2, h/dx 1.3, rho = 0.99 rho0, tait, pb 0: p < 0 (tensile), 400 h/c0",
             {"rhoratio": 0.99, "pb": 0.0, "density": "summation", "mu": 2.5, "tend": 400},
             {"outcome": "stable", "clumped": True}, quick={"tend": 200}))
    add(Case("tensile-pb", "kernel", "lattice",
             "the same with pb 2000 Pa (p = +1009 Pa > 0)",
             {"rhoratio": 0.99, "pb": 2000.0, "density": "summation", "mu": 2.5, "tend": 400},
             {"outcome": "stable", "clumped": False}, quick={"tend": 200}))
    # --- integration of the continuity density --------------------------------------------------------
    sound = {"n": 10, "perturb": 0.0, "mach": 1.0e-4, "tend": 200}
    tol = lambda safety: (safety / lattice_margins("wendland/c2", 1.3)["cfl"]) ** 2   # noqa: E731
    add(Case("sound-continuity", "integrator", "lattice",
             "inviscid sound waves (random velocities, Mach 1e-4), continuity density, 200 h/c0",
             dict(sound), {"outcome": "stable", "energy_tol": tol(1.0)}))
    add(Case("sound-continuity-safety0.25", "integrator", "lattice",
             "the same with safety 0.25 (dt = 0.0625 h/c0)",
             {**sound, "safety": 0.25}, {"outcome": "stable", "energy_tol": tol(0.25)}))
    add(Case("sound-summation", "integrator", "lattice",
             "the same with density summation",
             {**sound, "density": "summation"}, {"outcome": "stable", "energy_tol": tol(1.0)}))
    return C


CASES = _cases()

# ---------------------------------------------------------------------------
# running a deck and reading its log
# ---------------------------------------------------------------------------


def run_deck(outdir, deck, prefix, variables, np_=1, timeout=600.0):
    """Run examples/stability/in.DECK with lmp (under mpirun for np_ > 1) in outdir;
    never raises for a failed run: returns rc, the log text, stdout, wall-clock, timeout flag."""
    env = read_env()
    lmp, plugin = env.get("SPHGRID_LMP"), env.get("SPHGRID_PLUGIN")
    if not lmp or not plugin:
        raise RuntimeError("no lmp/plugin found: run scripts/setup.sh (or make) first, "
                           "or set SPHGRID_LMP and SPHGRID_PLUGIN")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    path = repo_root() / "examples" / "stability" / f"in.{deck}"
    cmd = [lmp, "-in", str(path), "-log", f"{prefix}.log", "-screen", "none", "-nocite",
           "-var", "plugin", plugin, "-var", "prefix", prefix]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    if np_ > 1:
        cmd = [env.get("SPHGRID_MPIEXEC", "mpirun"), "-np", str(np_), "--allow-run-as-root",
               "--oversubscribe"] + cmd
    cmd = ["nice", "-n", "10"] + cmd
    for stale in (outdir / f"{prefix}.log", outdir / f"{prefix}.dump"):
        if stale.exists():
            stale.unlink()
    t0 = time.time()
    timed_out = False
    try:
        p = subprocess.run(cmd, cwd=outdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=timeout, env=child_env({"OMP_NUM_THREADS": "1"}))
        rc, out = p.returncode, p.stdout
    except subprocess.TimeoutExpired as e:
        timed_out, rc = True, None
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
    wall = time.time() - t0
    log = outdir / f"{prefix}.log"
    text = log.read_text(errors="replace") if log.exists() else ""
    shown = " ".join(f"-var {k} {v}" for k, v in variables.items())
    return {"rc": rc, "log": text, "stdout": out, "wall_time": wall, "timeout": timed_out,
            "command": f"lmp -in in.{deck} {shown}".strip(), "dump": outdir / f"{prefix}.dump"}


def _num(s):
    try:
        return float(s)
    except ValueError:
        return float("nan")


def thermo_table(text):
    """The thermo block of the last run in a log: dict column -> array."""
    lines = text.splitlines()
    starts = [i for i, l in enumerate(lines) if l.split()[:1] == ["Step"]]
    if not starts:
        return {}
    head = lines[starts[-1]].split()
    rows = []
    for l in lines[starts[-1] + 1:]:
        parts = l.split()
        if len(parts) != len(head) or not re.match(r"^-?\d+$", parts[0]):
            break
        rows.append([_num(v) for v in parts])
    if not rows:
        return {}
    a = np.array(rows)
    return {c: a[:, k] for k, c in enumerate(head)}


def deck_params(text):
    """key=value pairs of the 'stability-params:' lines the decks print."""
    out = {}
    for l in text.splitlines():
        if l.startswith("stability-params:"):
            for kv in l.split()[1:]:
                if "=" in kv:
                    k, v = kv.split("=", 1)
                    try:
                        out[k] = float(v)
                    except ValueError:
                        out[k] = v
    return out


def messages(text, kind):
    """First line of each distinct ERROR or WARNING message, without LAMMPS's source location."""
    seen = []
    for l in text.splitlines():
        if l.startswith(kind):
            m = re.sub(r"\s*\(src/[^)]*\)\s*$", "", l.strip())
            if m not in seen:
                seen.append(m)
    return seen


def classify(run, thermo, fluid_outside=0):
    """stable / error / FAILURE: ... from a run."""
    text = run["log"] + "\n" + run["stdout"]
    errors = messages(text, "ERROR")
    finite = all(np.all(np.isfinite(v)) for v in thermo.values()) if thermo else True
    if run["timeout"]:
        return "failure", "hang: no end within the time limit"
    if errors:
        e = errors[0]
        if "Lost atoms" in e:
            return "failure", f"lost atoms ({e})"
        if not finite:
            return "failure", f"NaN in the output before the error ({e})"
        return "error", e
    if run["rc"] != 0:
        return "failure", f"crash: exit code {run['rc']} without an ERROR message"
    if not finite:
        return "failure", "NaN or inf in the thermo output without an error"
    if fluid_outside > 0:
        return "failure", f"{int(fluid_outside)} fluid particles outside the walls without an error"
    if not thermo:
        return "failure", "no thermo output"
    return "stable", ""


# ---------------------------------------------------------------------------
# measurements
# ---------------------------------------------------------------------------


def read_dump(path):
    """Last snapshot of a text dump: (columns dict, box lengths)."""
    lines = Path(path).read_text().splitlines()
    b = max(i for i, l in enumerate(lines) if l.startswith("ITEM: BOX BOUNDS"))
    box = np.array([[float(v) for v in lines[b + 1 + k].split()[:2]] for k in range(3)])
    s = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    cols = lines[s].split()[2:]
    data = np.array([[float(v) for v in l.split()] for l in lines[s + 1:]])
    data = data[np.argsort(data[:, cols.index("id")])]
    return {c: data[:, k] for k, c in enumerate(cols)}, box[:, 1] - box[:, 0]


def nearest_neighbour(x, y, lengths, chunk=512):
    """Nearest-neighbour distance of each particle in a 2D periodic box (minimum image)."""
    p = np.stack([x, y], axis=1)
    L = np.asarray(lengths[:2])
    out = np.empty(len(p))
    for a in range(0, len(p), chunk):
        d = p[a:a + chunk, None, :] - p[None, :, :]
        d -= L * np.round(d / L)
        r2 = (d ** 2).sum(axis=2)
        r2[np.arange(min(chunk, len(p) - a)), np.arange(a, min(a + chunk, len(p)))] = np.inf
        out[a:a + chunk] = np.sqrt(r2.min(axis=1))
    return out


def channel_ke_exact(par, t):
    """Kinetic energy of the fluid lattice moving with the analytic flow at time t."""
    N, nx, dx, L = int(par["N"]), int(par["nx"]), par["dx"], par["L"]
    y = (np.arange(N) + 0.5) * dx
    if par["start"] == "steady":
        u = analytic.poiseuille_steady(y, L, par["nu"], par["F"])
    else:
        u = analytic.poiseuille(y, t, L, par["nu"], par["F"])
    return 0.5 * par["mass"] * nx * float(np.sum(u ** 2))


def limits_at(thermo, row):
    names = ("cfl", "viscous", "force")
    lim = {n: float(thermo[f"f_sph[{k + 1}]"][row]) for k, n in enumerate(names)}
    dt = float(thermo["f_sph[4]"][row])
    binds = min(lim, key=lim.get)
    return lim, dt, binds


def measure(case, run):
    par = deck_params(run["log"])
    th = thermo_table(run["log"])
    m = {"params": par}
    if th:
        m["steps"] = int(th["Step"][-1])
        m["time"] = float(th["Time"][-1])
        m["drho_max"] = float(np.nanmax(th["v_drho"]))
        # row 0: the limits at set-up (with adaptive yes, the step chosen for the first step)
        lim, dt, binds = limits_at(th, -1)
        lim1, dt1, binds1 = limits_at(th, 0)
        m["limits_end"] = lim
        m["dt_end"] = dt
        m["binds_end"] = binds
        m["dt_over_limit_end"] = dt / lim[binds]
        m["limits_first"] = lim1
        m["binds_first"] = binds1
        m["dt_over_limit_first"] = dt1 / lim1[binds1]
        m["ke_end"] = float(th.get("v_kef", th.get("v_kea"))[-1])
        if "c_nout" in th:
            m["fluid_outside"] = float(np.nanmax(th["c_nout"]))
        if "Atoms" in th:
            m["atoms_lost"] = int(th["Atoms"][0] - np.nanmin(th["Atoms"]))
    loop = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", run["log"])
    if loop:
        m["loop_time"], m["ranks"], m["atoms"] = float(loop[-1][0]), int(loop[-1][1]), int(loop[-1][3])
        m["time_per_step"] = m["loop_time"] / max(1, int(loop[-1][2]))
    if th and case.deck == "channel":
        ke_exact = channel_ke_exact(par, m["time"])
        m["ke_exact_end"] = ke_exact
        m["ke_err_end"] = m["ke_end"] / ke_exact - 1.0 if ke_exact > 0 else float("nan")
        if par.get("start") == "steady":
            m["ke_err_max"] = float(np.nanmax(np.abs(th["v_kef"] / ke_exact - 1.0)))
        m["vy_over_umax"] = float(np.nanmax(th["c_vymax"])) / par["umax"]
    if th and case.deck == "column":
        m["compression_gH_c2"] = par.get("gH_c2")
        m["force_over_cfl_setup"] = par["dtforce"] / par["dtcfl"]
    if th and case.deck == "lattice" and "v_etot" in th:
        ke0 = float(th["v_kea"][0])
        if ke0 > 0:
            de = th["v_etot"] - th["v_etot"][0]
            m["energy_drift"] = float(np.nanmax(np.abs(de))) / ke0
            m["ke_growth_end"] = float(th["v_kea"][-1]) / ke0
    if case.deck == "lattice" and run["dump"].exists() and par.get("n", 0) <= 100:
        d, lengths = read_dump(run["dump"])
        nn = nearest_neighbour(d["x"], d["y"], lengths) / par["dx"]
        m["nn"] = {"min": float(nn.min()), "p5": float(np.percentile(nn, 5)), "median": float(np.median(nn)),
                   "paired_frac": float(np.mean(nn < PAIRED_NN)), "clumped_frac": float(np.mean(nn < CLUMP_NN))}
    return m


# ---------------------------------------------------------------------------
# expectations
# ---------------------------------------------------------------------------


def check_case(case, outcome, detail, m, warnings, other=None):
    """The checks of a case's expectation: list of (name, passed, text)."""
    e = case.expect
    checks = []
    want = e.get("outcome")
    if outcome == "failure":
        checks.append(("no package failure", False, detail))
    elif want == "stable":
        checks.append(("runs to the end", outcome == "stable", detail or "ran to the end"))
    elif want == "error":
        ok = outcome == "error" and e.get("error_contains", "") in detail
        checks.append(("stops with an ERROR" + (f" ({e['error_contains']})" if "error_contains" in e else ""),
                       ok, detail or "ran to the end without an error"))
    elif want == "no-failure":
        checks.append(("ends without NaN or lost atoms", True, detail or "ran to the end"))
    if "warn" in e:
        has = any("exceeds the" in w or "the largest smoothing length" in w for w in warnings)
        checks.append(("warns at set-up" if e["warn"] else "no time-step warning", has == e["warn"],
                       "warned" if has else "no warning"))
    if "binds" in e and "binds_first" in m:
        checks.append((f"adaptive dt = {e['binds']} limit", m["binds_first"] == e["binds"]
                       and abs(m["dt_over_limit_first"] - 1.0) < 1e-6,
                       f"{m['binds_first']} limit, dt/limit {m['dt_over_limit_first']:.4g}"))
    if outcome == "stable":
        if "ke_tol" in e and "ke_err_end" in m:
            err = m.get("ke_err_max", abs(m["ke_err_end"]))
            checks.append((f"|KE/KE_exact - 1| < {e['ke_tol']:g}", err < e["ke_tol"], f"{err:.3g}"))
        if "vy_max" in e and "vy_over_umax" in m:
            checks.append((f"|vy|/umax < {e['vy_max']:g}", m["vy_over_umax"] < e["vy_max"],
                           f"{m['vy_over_umax']:.3g}"))
        if "drho_max" in e and "drho_max" in m:
            checks.append((f"max|rho/rho0-1| < {e['drho_max']:g}", m["drho_max"] < e["drho_max"],
                           f"{m['drho_max']:.3g}"))
    if "energy_tol" in e:
        de = m.get("energy_drift", float("nan"))
        checks.append((f"|dE|/KE0 < {e['energy_tol']:.3g}", outcome == "stable" and de < e["energy_tol"],
                       f"{de:.3g}" + ("" if outcome == "stable" else " before the stop")))
    if "paired" in e and "nn" in m:
        f = m["nn"]["paired_frac"]
        ok = f > 0.5 if e["paired"] else f == 0.0
        checks.append(("pairs (>50 % with NN < 0.5 dx)" if e["paired"] else "no pairs (none with NN < 0.5 dx)",
                       ok, f"paired {f:.3f}, median NN {m['nn']['median']:.3f} dx"))
    if "clumped" in e and "nn" in m:
        f = m["nn"]["clumped_frac"]
        ok = f > 0.1 if e["clumped"] else f == 0.0
        checks.append(("clumps (>10 % with NN < 0.8 dx)" if e["clumped"] else "no clumps (none with NN < 0.8 dx)",
                       ok, f"clumped {f:.3f}, p5 NN {m['nn']['p5']:.3f} dx"))
    if e.get("same_forces") and other is not None:
        checks.append(("same forces with neighbor multi", other.get("same_forces", False),
                       other.get("forces_detail", "")))
        checks.append(("neighbor multi run: no warning", not other.get("warnings"),
                       "; ".join(other.get("warnings", [])) or "none"))
    return checks


def compare_forces(dump_a, dump_b):
    """Largest force and drho difference of two runs, against a round-off bound: each sum has up to
    n terms, so |difference| <= n eps sum|f| (n = the neighbour count of the largest particle)."""
    a, _ = read_dump(dump_a)
    b, _ = read_dump(dump_b)
    if len(a["id"]) != len(b["id"]):
        return False, "different particle counts"
    worst = 0.0
    for k in ("fx", "fy"):
        scale = np.abs(a[k]).sum()
        worst = max(worst, float(np.abs(a[k] - b[k]).max() / scale))
    bound = 4000 * np.finfo(float).eps
    return bool(worst <= bound), f"max |df| / sum|f| = {worst:.2e} (bound {bound:.1e})"


# ---------------------------------------------------------------------------
# the suite
# ---------------------------------------------------------------------------


def run_one(case, outdir, np_, quick):
    variables = dict(case.variables)
    if quick:
        variables.update(case.quick)
    prefix = case.name.replace("<", "lt").replace(".", "p")
    run = run_deck(outdir, case.deck, prefix, variables, np_, case.timeout)
    m = measure(case, run)
    outcome, detail = classify(run, thermo_table(run["log"]), m.get("fluid_outside", 0))
    warnings = messages(run["log"] + "\n" + run["stdout"], "WARNING")
    other = None
    if case.compare:
        run2 = run_deck(outdir, case.deck, prefix + "-compare", {**variables, **case.compare}, np_, case.timeout)
        m2 = measure(case, run2)
        out2, det2 = classify(run2, thermo_table(run2["log"]))
        other = {"variables": case.compare, "outcome": out2, "detail": det2, "wall_time": run2["wall_time"],
                 "warnings": messages(run2["log"] + "\n" + run2["stdout"], "WARNING"),
                 "time_per_step": m2.get("time_per_step")}
        if out2 == "stable" and outcome == "stable" and run["dump"].exists() and run2["dump"].exists():
            other["same_forces"], other["forces_detail"] = compare_forces(run["dump"], run2["dump"])
        else:
            other["same_forces"], other["forces_detail"] = False, f"second run: {out2} {det2}"
        m["compare"] = other
    checks = check_case(case, outcome, detail, m, warnings, other)
    return {"name": case.name, "family": case.family, "deck": f"examples/stability/in.{case.deck}",
            "what": case.what, "variables": variables, "expect": case.expect, "outcome": outcome,
            "detail": detail, "warnings": warnings, "metrics": m, "checks": checks,
            "met": all(c[1] for c in checks), "package_failure": outcome == "failure",
            "wall_time": run["wall_time"] + (other["wall_time"] if other else 0.0),
            "command": run["command"]}


def _fmt(x, spec=".3g"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _expect_text(e):
    parts = {"stable": "stable", "error": "ERROR", "no-failure": "no NaN/lost atoms"}.get(e.get("outcome"), "")
    parts = [parts] if parts else []
    if "warn" in e:
        parts.append("warns" if e["warn"] else "no warning")
    if "binds" in e:
        parts.append(f"dt = {e['binds']}")
    if "paired" in e:
        parts.append("pairs" if e["paired"] else "no pairs")
    if "clumped" in e:
        parts.append("clumps" if e["clumped"] else "no clumps")
    if "energy_tol" in e:
        parts.append("energy kept")
    if "same_forces" in e:
        parts.append("same forces with multi")
    return ", ".join(parts)


def _outcome_text(r):
    if r["outcome"] == "stable":
        s = "stable"
    elif r["outcome"] == "error":
        s = "ERROR: " + r["detail"].replace("ERROR: ", "")[:110] + ("..." if len(r["detail"]) > 118 else "")
    else:
        s = "**FAILURE**: " + r["detail"][:110]
    w = [x for x in r["warnings"] if "exceeds the" in x or "smoothing length" in x]
    if w:
        s += "; WARNING: " + w[0].replace("WARNING: ", "")[:80] + "..."
    return s.replace("|", "\\|")


def _ke_text(m):
    if "energy_drift" in m:
        return f"dE/KE0 {_fmt(m['energy_drift'])}"
    if "ke_err_max" in m:
        return f"max {_fmt(m['ke_err_max'])}"
    if "ke_err_end" in m:
        return f"{m['ke_err_end']:+.3g}"
    if "nn" in m:
        nn = m["nn"]
        return f"NN/dx: med {nn['median']:.3f}, <0.5: {nn['paired_frac']:.2f}, <0.8: {nn['clumped_frac']:.2f}"
    return "-"


def write_report(outdir, results, meta):
    outdir = Path(outdir)
    (outdir / "report.json").write_text(json.dumps({"meta": meta, "cases": results}, indent=1, default=str))
    n_met = sum(r["met"] for r in results)
    fails = [r for r in results if r["package_failure"]]
    lines = ["# Stability suite: stiff and extreme cases",
             "",
             f"`sphgrid-stability{' --quick' if meta['quick'] else ''} --np {meta['np']}` "
             f"({meta['date']}, {meta['wall_time']:.0f} s). {n_met} of {len(results)} cases met their "
             f"expectation; {len(fails)} package failures (NaN, lost atoms, crash, hang).",
             "Decks: examples/stability/in.channel, in.column, in.lattice; every case's variables are in "
             "report.json. Columns: max|rho/rho0-1| over the run; KE: KE/KE_exact - 1 of the channel at the end "
             "(max over the run for a steady start), the total-energy drift over the initial KE for the inviscid "
             "cases, or the nearest-neighbour (NN) distances of the lattice at the end; dt/limit: the time step "
             "over the smallest limit of fix sphgrid at set-up (the smallest named).",
             "",
             "| case | what | expected | outcome | met | max drho | KE | dt/limit | steps | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        m = r["metrics"]
        dtl = f"{_fmt(m.get('dt_over_limit_first'))} ({m.get('binds_first', '-')})" if "binds_first" in m else "-"
        met = "yes" if r["met"] else "**no**: " + "; ".join(
            f"{c[0]}" + ("" if c[0] == "runs to the end" else f": {c[2][:60]}") for c in r["checks"] if not c[1])
        lines.append(f"| {r['name']} | {r['what']} | {_expect_text(r['expect'])} | {_outcome_text(r)} | "
                     f"{met.replace('|', chr(92) + '|')} | {_fmt(m.get('drho_max'))} | {_ke_text(m)} | {dtl} | "
                     f"{m.get('steps', '-')} | {r['wall_time']:.1f} |")
    lines += ["", "Critical time step of kick-drift-kick on a square lattice at rest, as a multiple of each limit "
              "of fix sphgrid (sphgrid.stability.lattice_margins; a fixed step below it is stable, above it "
              "the run must stop with an ERROR):", "",
              "| kernel | h/dx | x CFL limit (0.25 h/c) | x viscous limit (0.125 h^2/nu) |", "|---|---|---|---|"]
    for kern in KERNELS_2D:
        for hdx in (1.3, 2.0):
            mg = lattice_margins(kern, hdx)
            lines.append(f"| {kern} | {hdx} | {mg['cfl']:.2f} | {mg['viscous']:.2f} |")
    extra = [r for r in results if "compare" in r["metrics"]]
    for r in extra:
        c = r["metrics"]["compare"]
        lines += ["", f"{r['name']}: the grid run took {_fmt(r['metrics'].get('time_per_step'))} s per step and "
                  f"{r['wall_time'] - c['wall_time']:.1f} s in all, the run with {c['variables']} "
                  f"{_fmt(c.get('time_per_step'))} s per step and {c['wall_time']:.1f} s; {c['forces_detail']}."]
    big = [r for r in results if r["name"] == "N1e6"]
    for r in [r for r in results if r["deck"].endswith("in.column") and r["outcome"] == "stable"]:
        m = r["metrics"]
        lines += ["", f"{r['name']}: force limit / CFL limit at set-up {_fmt(m.get('force_over_cfl_setup'))} "
                  f"(a weakly compressible column has sqrt(H / (delta h)) = 10 sqrt(H/h) > 1)."]
    for r in big:
        m = r["metrics"]
        lines += ["", f"N1e6: {m.get('atoms', '-')} particles on {m.get('ranks', '-')} ranks, "
                  f"{_fmt(m.get('time_per_step'))} s per step."]
    if fails:
        lines += ["", "## Package failures", ""]
        for r in fails:
            lines.append(f"- {r['name']}: {r['detail']} (`{r['command']}`)")
    (outdir / "report.md").write_text("\n".join(lines) + "\n")
    return outdir / "report.md"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=None, help="names of the cases to run (default: all; "
                    "a name ending in * selects by prefix)")
    ap.add_argument("--np", dest="np_", type=int, default=1, help="MPI ranks per run (1)")
    ap.add_argument("--out", default=None, help="output folder (examples/stability)")
    ap.add_argument("--quick", action="store_true", help="shorter runs, 10^5 particles for N1e6")
    ap.add_argument("--list", action="store_true", help="print the cases and exit")
    a = ap.parse_args(argv)
    if a.list:
        for c in CASES:
            print(f"{c.name:34s} {c.family:17s} in.{c.deck:8s} {c.what}")
        return 0
    selected = CASES
    if a.cases:
        names = {c.name for c in CASES}
        for n in a.cases:
            if not n.endswith("*") and n not in names:
                ap.error(f"unknown case '{n}': --list shows them")
        selected = [c for c in CASES if any(c.name == n or (n.endswith("*") and c.name.startswith(n[:-1]))
                                            for n in a.cases)]
    out = Path(a.out) if a.out else repo_root() / "examples" / "stability"
    runs = out / "runs"
    t0 = time.time()
    results = []
    for k, c in enumerate(selected):
        print(f"sphgrid-stability: [{k + 1}/{len(selected)}] {c.name} ...", end=" ", flush=True)
        r = run_one(c, runs, a.np_, a.quick)
        results.append(r)
        print(f"{r['outcome']}{' (' + r['detail'][:70] + ')' if r['detail'] else ''}; "
              f"{'met' if r['met'] else 'NOT MET'}; {r['wall_time']:.1f} s", flush=True)
    meta = {"np": a.np_, "quick": a.quick, "wall_time": time.time() - t0,
            "date": time.strftime("%Y-%m-%d"), "cases": [c.name for c in selected]}
    md = write_report(out, results, meta)
    failures = sum(r["package_failure"] for r in results)
    print(f"sphgrid-stability: {sum(r['met'] for r in results)} of {len(results)} met their expectation; "
          f"{failures} package failures; report {md}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
