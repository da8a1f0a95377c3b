"""Validation of the Poiseuille example against the analytic solution.

Runs ``examples/poiseuille/in.poiseuille`` with ``lmp`` (under ``mpirun``
when more than one rank is asked for), reads the velocity profiles that its
``fix ave/chunk`` wrote, and compares them with the transient series of
Morris, Fox & Zhu (1997) at t nu / L^2 = 0.01, 0.02, 0.05, 0.1, 0.2 and at the
end of the run (steady state when the run is long enough). Errors are
relative to the steady peak velocity u_max = F L^2 / (8 nu):

    L2   = sqrt(mean_bins (u_sph - u_exact)^2) / u_max
    Linf = max_bins |u_sph - u_exact| / u_max

Command line: ``sphgrid-validate --np 2 --N 20`` (``--help`` for the rest).
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import analytic

SAMPLE_TIMES = (0.01, 0.02, 0.05, 0.1, 0.2)
DEFAULTS = {"L": 1.0e-3, "nu": 1.0e-6, "F": 1.0e-4}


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
    for k in ("SPHGRID_LMP", "SPHGRID_PLUGIN"):
        if os.environ.get(k):
            env[k] = os.environ[k]
    return env


def read_ave_chunk(path):
    """Blocks of a fix ave/chunk file: list of (step, coord, values[ncol])."""
    blocks = []
    lines = [l for l in Path(path).read_text().splitlines() if l and not l.startswith("#")]
    i = 0
    while i < len(lines):
        step, nrows = (int(float(v)) for v in lines[i].split()[:2])
        rows = np.array([[float(v) for v in lines[i + 1 + k].split()] for k in range(nrows)])
        blocks.append((step, rows[:, 1], rows[:, 3:]))
        i += 1 + nrows
    return blocks


def parse_log(text):
    """Loop time, ranks, steps and the time step of the last run in a LAMMPS log."""
    m = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", text)
    if not m:
        raise RuntimeError("no 'Loop time' in the LAMMPS output: the run did not finish")
    loop, procs, steps = m[-1]
    dt = re.findall(r"^\s*timestep\s+([0-9.eE+-]+)", text, flags=re.M)
    return {"loop_time": float(loop), "ranks": int(procs), "steps": int(steps),
            "timestep": float(dt[-1]) if dt else None}


def run_poiseuille(outdir, N=20, kernel="wendland/c2", hdx=1.5, tend=1.0, np_=2, extra_vars=None,
                   timeout=None):
    """Run the example deck; returns the parsed log and the profile file."""
    env = read_env()
    lmp, plugin = env.get("SPHGRID_LMP"), env.get("SPHGRID_PLUGIN")
    if not lmp or not plugin:
        raise RuntimeError("no lmp/plugin found: run scripts/setup.sh (or make) first, "
                           "or set SPHGRID_LMP and SPHGRID_PLUGIN")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    deck = repo_root() / "examples" / "poiseuille" / "in.poiseuille"
    prefix = f"poiseuille_N{N}_{kernel.replace('/', '')}"
    variables = {"plugin": plugin, "N": N, "kernel": kernel, "hdx": hdx, "tend": tend, "prefix": prefix}
    variables.update(extra_vars or {})
    cmd = [lmp, "-in", str(deck), "-log", f"{prefix}.log", "-nocite"]
    for k, v in variables.items():
        cmd += ["-var", k, str(v)]
    if np_ > 1:
        cmd = ["mpirun", "-np", str(np_), "--allow-run-as-root", "--oversubscribe"] + cmd
    t0 = time.time()
    p = subprocess.run(cmd, cwd=outdir, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=timeout)
    wall = time.time() - t0
    if p.returncode != 0:
        raise RuntimeError(f"lmp failed ({p.returncode}):\n{p.stdout[-3000:]}")
    info = parse_log((outdir / f"{prefix}.log").read_text())
    info.update({"wall_time": wall, "N": N, "kernel": kernel, "hdx": hdx, "tend": tend})
    return info, outdir / f"{prefix}.profile"


def profile_errors(profile, timestep, L, nu, F, times=SAMPLE_TIMES):
    """L2 and Linf errors of the profiles at the sampled times (t nu/L^2) and at the last block."""
    blocks = read_ave_chunk(profile)
    tvisc = analytic.viscous_time(L, nu)
    umax = analytic.poiseuille_umax(L, nu, F)
    btimes = np.array([b[0] * timestep / tvisc for b in blocks])
    out = []
    wanted = list(times) + ["end"]
    for t in wanted:
        k = len(blocks) - 1 if t == "end" else int(np.argmin(np.abs(btimes - t)))
        if t != "end" and abs(btimes[k] - t) > 1e-6 * max(t, 1e-12):
            continue   # the run did not reach this time
        _, y, vals = blocks[k]
        u = vals[:, 0]
        ue = analytic.poiseuille(y, btimes[k] * tvisc, L, nu, F)
        out.append({"t": float(btimes[k]), "label": str(t), "L2": float(np.sqrt(np.mean((u - ue) ** 2)) / umax),
                    "Linf": float(np.abs(u - ue).max() / umax), "y": y.tolist(), "u": u.tolist(),
                    "u_exact": ue.tolist()})
    return out


def plot_profiles(errors, L, nu, F, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    umax = analytic.poiseuille_umax(L, nu, F)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    yy = np.linspace(0.0, L, 201)
    for e in errors:
        line, = ax.plot(yy / L, analytic.poiseuille(yy, e["t"] * L * L / nu, L, nu, F) / umax, lw=1)
        ax.plot(np.array(e["y"]) / L, np.array(e["u"]) / umax, "o", ms=3, color=line.get_color(),
                label=f"t nu/L^2 = {e['t']:.3g}")
    ax.set_xlabel("y / L")
    ax.set_ylabel("u / u_max")
    ax.set_title(title)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_report(outdir, info, errors, L, nu, F):
    outdir = Path(outdir)
    name = f"poiseuille_N{info['N']}_{info['kernel'].replace('/', '')}"
    (outdir / f"{name}.json").write_text(json.dumps({"run": info, "errors": errors}, indent=1))
    lines = [f"# Poiseuille validation: {info['kernel']}, {info['N']} particles across, h/dx = {info['hdx']}",
             "",
             f"LAMMPS loop time {info['loop_time']:.3f} s on {info['ranks']} ranks for {info['steps']} steps "
             f"(wall clock {info['wall_time']:.2f} s).",
             "Errors relative to the steady peak velocity u_max = F L^2 / (8 nu) "
             "against the series of Morris, Fox & Zhu (1997).",
             "",
             "| t nu / L^2 | L2 | Linf |", "|---|---|---|"]
    for e in errors:
        lines.append(f"| {e['t']:.4g}{' (end)' if e['label'] == 'end' else ''} | {e['L2']:.3e} | {e['Linf']:.3e} |")
    plot = outdir / f"{name}.png"
    plot_profiles(errors, L, nu, F, plot, f"{info['kernel']}, N = {info['N']}")
    lines += ["", f"![profiles]({plot.name})", ""]
    md = outdir / f"{name}.md"
    md.write_text("\n".join(lines))
    return md


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--N", type=int, default=20, help="particles across the channel")
    ap.add_argument("--kernel", default="wendland/c2")
    ap.add_argument("--hdx", type=float, default=1.5)
    ap.add_argument("--tend", type=float, default=1.0, help="run time in units of L^2/nu")
    ap.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks")
    ap.add_argument("--out", default=str(repo_root() / "examples" / "poiseuille" / "output"))
    a = ap.parse_args(argv)
    print(f"sphgrid-validate: running {a.kernel}, N = {a.N}, to t nu/L^2 = {a.tend} on {a.np_} ranks ...",
          flush=True)
    info, profile = run_poiseuille(a.out, N=a.N, kernel=a.kernel, hdx=a.hdx, tend=a.tend, np_=a.np_)
    errors = profile_errors(profile, info["timestep"], **DEFAULTS)
    md = write_report(a.out, info, errors, **DEFAULTS)
    print(Path(md).read_text().split("![")[0])
    print(f"sphgrid-validate: report {md}")
    print(f"sphgrid-validate: outputs (log, profile, JSON, PNG) in {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
