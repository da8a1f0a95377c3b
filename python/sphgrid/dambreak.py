"""Dam break (examples/dambreak): the surge front of this package and of LAMMPS's RHEO
package on the same scene against Martin & Moyce (1952).

The scene is examples/dambreak/in.dambreak: a water column of width a and height
H = 2a (Martin & Moyce's n^2 = 2) collapsing in a tank of length 4a.
examples/dambreak/in.dambreak.rheo runs the same particles with pair_style rheo /
fix rheo, adapted from LAMMPS's examples/rheo/dam-break (its header says what was
kept and what was changed), and writes the same front file. For every code and
resolution N (particles across a) the tool runs the deck through sphgrid.runner and
measures

- the surge front Z = x_front / a (the rightmost fluid particle plus half a spacing)
  against Martin & Moyce's time T = t sqrt(2 g / a), linearly interpolated at the
  times of Martin & Moyce's n^2 = 2 record (figure 3, a = 2.25 in;
  python/sphgrid/reference/martin_moyce1952.json) while their front is short of this
  tank's far wall (Z <= tankL - 1, the front a column width away from it: the first
  four points, T = 0.83 to 2.55), and the RMS and largest difference there, in units of a;
- the same at the times of Koshizuka & Oka's (1996) experiment, whose tank (4a) this is;
- the energy (kinetic plus gravitational over its start value) at its largest: above 1
  only by the elastic energy of the compressed start, which is at most 1/600 of it
  (examples/dambreak/README.md);
- the run time: LAMMPS's loop time, steps and CPU use, and the wall clock of a fresh run.

Outputs in --out (default examples/dambreak/report): dambreak.json, dambreak.md and
front.png; the runs in --work (default examples/dambreak/output/CODE-N).

    sphgrid-dambreak                                  # N 12 24, this package and RHEO
    sphgrid-dambreak --N 12 24 48 --codes sphgrid
    sphgrid-dambreak --codes rheo --var cfl 0.1       # a deck variable for every run
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import logs, runner

DECKS = {"sphgrid": "in.dambreak", "rheo": "in.dambreak.rheo"}
PREFIX = {"sphgrid": "dambreak", "rheo": "dambreak-rheo"}
LABEL = {"sphgrid": "this package (pair sphgrid)", "rheo": "LAMMPS RHEO (pair rheo, fix rheo)"}
ELASTIC = 1.0 / 600.0      # the elastic energy of the hydrostatic start over the total (README)


def example_dir():
    return runner.repo_root() / "examples" / "dambreak"


def reference_dir():
    return Path(__file__).resolve().parent / "reference"


def experiments(path=None, tankL=4.0):
    """Martin & Moyce's n^2 = 2 record (a = 2.25 in) while its front is at least a column width
    short of a far wall at tankL a, and Koshizuka & Oka's, as (T, Z) arrays with their sources."""
    d = json.loads(Path(path or reference_dir() / "martin_moyce1952.json").read_text())

    def points(record):
        T, Z = np.array(record["T"], float), np.array(record["Z"], float)
        keep = (Z <= tankL - 1.0) & (T > 0.0)    # (a T = 0 point is the start, Z = 1)
        return {"T": T[keep], "Z": Z[keep], "source": record.get("read_from", "")}

    return {"martin_moyce": points(d["figure3_n2_2_a_2p25in"]),
            "koshizuka_oka": points(d["koshizuka_oka_1996_experiment"]), "citation": d["citation"]}


def read_front(path):
    """t (s), T, Z = x_front/a, y_top/H, E/E0 of a front file (in.dambreak's columns)."""
    a = np.loadtxt(path, comments="#", ndmin=2)
    return {"t": a[:, 0], "T": a[:, 1], "Z": a[:, 2], "ytop": a[:, 3], "E": a[:, 4]}


def front_at(front, Ts):
    """Z of the run at the times Ts, linearly interpolated (nan past the run's end)."""
    T, Z = front["T"], front["Z"]
    return np.array([float(np.interp(t, T, Z)) if t <= T[-1] else float("nan") for t in Ts])


def front_errors(front, ref):
    """The run's Z at the reference's times, the differences, their RMS and largest magnitude."""
    z = front_at(front, ref["T"])
    d = z - ref["Z"]
    ok = np.isfinite(d)
    rms = float(np.sqrt(np.mean(d[ok] ** 2))) if ok.any() else float("nan")
    big = float(np.max(np.abs(d[ok]))) if ok.any() else float("nan")
    return {"Z": z.tolist(), "diff": d.tolist(), "rms": rms, "max": big, "points": int(ok.sum())}


def analyse_run(folder, code, exp):
    """What one finished run gives: its front, the errors against both experiments, the
    energy and the run time."""
    folder = Path(folder)
    text = (folder / "log.lammps").read_text(errors="replace")
    fr = read_front(folder / f"{PREFIX[code]}.front")
    loops = logs.loop_times(text)
    return {
        "front": fr,
        "martin_moyce": front_errors(fr, exp["martin_moyce"]),
        "koshizuka_oka": front_errors(fr, exp["koshizuka_oka"]),
        "E_max": float(np.max(fr["E"])), "E_end": float(fr["E"][-1]), "T_end": float(fr["T"][-1]),
        "ytop_max": float(np.max(fr["ytop"])),
        "loop_time": loops[-1]["loop_time"] if loops else float("nan"),
        "steps": loops[-1]["steps"] if loops else 0, "atoms": loops[-1]["atoms"] if loops else 0,
        "cpu_use": logs.cpu_use(text),
    }


def run_case(work, code, N, extra=None, timeout=None, reuse=False, exp=None):
    """Run one code's deck at resolution N in work/CODE-N (unless reuse and a finished run with
    the same variables is there) and analyse it."""
    exp = exp or experiments()
    folder = Path(work) / f"{code}-N{N}"
    variables = {"N": N, **(extra or {})}
    stamp = folder / "variables.json"
    log = folder / "log.lammps"
    done = log.exists() and "Loop time" in log.read_text(errors="replace")
    want = {k: str(v) for k, v in variables.items()}
    if reuse and done and stamp.exists() and json.loads(stamp.read_text()) == want:
        rec = folder / "run.json"
        wall = json.loads(rec.read_text()).get("wall_time", float("nan")) if rec.exists() else float("nan")
    else:
        lmp, plugin = runner.tools(plugin=(code == "sphgrid"))
        folder.mkdir(parents=True, exist_ok=True)
        stamp.write_text(json.dumps(want))
        deck_vars = ({"plugin": plugin} if code == "sphgrid" else {}) | variables
        r = runner.run(example_dir() / DECKS[code], deck_vars, folder, timeout=timeout, lmp=lmp, log="log.lammps",
                       screen="none")
        r.check(f"{DECKS[code]} N={N}")
        wall = r.wall_time
        (folder / "run.json").write_text(json.dumps({"wall_time": wall}))
    res = analyse_run(folder, code, exp)
    res.update(code=code, N=N, vars=want, wall_time=wall, folder=str(folder))
    return res


def run_study(work, codes, Ns, extra=None, timeout=None, reuse=False, log=print):
    exp = experiments()
    cases = [(c, N) for c in codes for N in Ns]
    results, t_start = [], time.time()
    for i, (c, N) in enumerate(cases):
        t0 = time.time()
        try:
            r = run_case(work, c, N, extra, timeout, reuse, exp)
            results.append(r)
            status = (f"front RMS {r['martin_moyce']['rms']:.3f} a against Martin & Moyce, E/E0 at most "
                      f"{r['E_max']:.4f}, loop {r['loop_time']:.1f} s for {r['steps']} steps at {r['cpu_use']:.0f} % CPU")
        except Exception as exc:    # a failed run is reported, the study goes on
            results.append({"code": c, "N": N, "failed": str(exc)[-2000:]})
            status = "FAILED: " + str(exc).splitlines()[0]
        log(f"[{i + 1}/{len(cases)}] {c} N={N}: {status} ({time.time() - t0:.0f} s; elapsed "
            f"{time.time() - t_start:.0f} s)")
    return results, exp


# --- report --------------------------------------------------------------------------------------

def _f(v, fmt="{:.3f}"):
    return fmt.format(v) if isinstance(v, (int, float)) and math.isfinite(v) else "-"


def report(out, results, exp, args_text):
    ok = [r for r in results if "failed" not in r]
    mm, ko = exp["martin_moyce"], exp["koshizuka_oka"]
    L = ["# Dam break: the surge front against Martin & Moyce (1952), this package and LAMMPS's RHEO package", "",
         "examples/dambreak/in.dambreak (this package) and in.dambreak.rheo (RHEO, adapted from LAMMPS's "
         "examples/rheo/dam-break) on the same particles: a column of width a and height 2a in a tank 4a long, "
         "N particles across a. Z = x_front / a (the rightmost fluid particle plus half a spacing), "
         "T = t sqrt(2 g / a). Errors in units of a at the times of Martin & Moyce's n^2 = 2 record (a = 2.25 in) "
         f"while their front is at least a column width short of the far wall ({len(mm['T'])} points, T = "
         f"{mm['T'][0]:.2f} to {mm['T'][-1]:.2f}), and of Koshizuka & Oka's ({len(ko['T'])} points). Sources: "
         "python/sphgrid/reference/martin_moyce1952.json.", "",
         f"Command: `{args_text}`", "",
         "| code | N | particles | RMS / max vs Martin & Moyce (a) | RMS / max vs Koshizuka & Oka (a) | "
         "largest E/E0 | steps | loop time (s) | CPU use |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        if "failed" in r:
            L.append(f"| {r['code']} | {r['N']} | failed: {r['failed'].splitlines()[-1] if r['failed'] else ''} "
                     "| | | | | | |")
            continue
        a, b = r["martin_moyce"], r["koshizuka_oka"]
        L.append(f"| {r['code']} | {r['N']} | {r['atoms']} | {_f(a['rms'])} / {_f(a['max'])} | "
                 f"{_f(b['rms'])} / {_f(b['max'])} | {_f(r['E_max'], '{:.4f}')} | {r['steps']} | "
                 f"{_f(r['loop_time'], '{:.1f}')} | {_f(r['cpu_use'], '{:.0f}')} % |")
    L += ["", "Z at Martin & Moyce's times:", "",
          "| T | Martin & Moyce | " + " | ".join(f"{r['code']} N = {r['N']}" for r in ok) + " |",
          "|---|---|" + "---|" * len(ok)]
    for k, (t, z) in enumerate(zip(mm["T"], mm["Z"])):
        L.append(f"| {t:.3f} | {z:.3f} | " + " | ".join(_f(r["martin_moyce"]["Z"][k]) for r in ok) + " |")
    L += ["", "Z at Koshizuka & Oka's times:", "",
          "| T | Koshizuka & Oka | " + " | ".join(f"{r['code']} N = {r['N']}" for r in ok) + " |",
          "|---|---|" + "---|" * len(ok)]
    for k, (t, z) in enumerate(zip(ko["T"], ko["Z"])):
        L.append(f"| {t:.3f} | {z:.3f} | " + " | ".join(_f(r["koshizuka_oka"]["Z"][k]) for r in ok) + " |")
    L += ["", "![front](front.png)", ""]
    (Path(out) / "dambreak.md").write_text("\n".join(L))
    slim = [{k: v for k, v in r.items() if k != "front"} for r in results]
    doc = {"experiments": {k: ({kk: (vv.tolist() if isinstance(vv, np.ndarray) else vv) for kk, vv in v.items()}
                               if isinstance(v, dict) else v) for k, v in exp.items()},
           "runs": slim, "command": args_text}
    (Path(out) / "dambreak.json").write_text(json.dumps(doc, indent=1, default=float))


def plots(out, results, exp):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in results if "failed" not in r]
    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(exp["martin_moyce"]["T"], exp["martin_moyce"]["Z"], "ko", label="Martin & Moyce 1952, n^2 = 2")
    ax.plot(exp["koshizuka_oka"]["T"], exp["koshizuka_oka"]["Z"], "ks", mfc="none", label="Koshizuka & Oka 1996")
    tt = np.linspace(0, 3.2, 10)
    ax.plot(tt, 1 + 2 * tt, "k:", lw=1, label="Ritter: Z = 1 + 2T")
    Ns = sorted({r["N"] for r in ok})
    colours = dict(zip(Ns, plt.cm.viridis(np.linspace(0.0, 0.85, max(len(Ns), 1)))))
    for r in ok:
        ls = "-" if r["code"] == "sphgrid" else "--"
        ax.plot(r["front"]["T"], r["front"]["Z"], ls, color=colours[r["N"]], lw=1.2,
                label=f"{r['code']} N = {r['N']}: RMS {r['martin_moyce']['rms']:.3f} a, {r['loop_time']:.0f} s")
    ax.axhline(4.0, color="0.5", lw=1)
    ax.set_xlim(0, 3.5)
    ax.set_ylim(1, 4.5)
    ax.set_xlabel("T = t sqrt(2 g / a)")
    ax.set_ylabel("Z = x_front / a")
    ax.set_title("Dam break, n^2 = 2: surge front (solid: this package, dashed: RHEO)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(Path(out) / "front.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, nargs="+", default=[12, 24], help="resolutions (particles across a)")
    ap.add_argument("--codes", nargs="+", default=["sphgrid", "rheo"], choices=sorted(DECKS))
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a deck variable for every run (repeatable), e.g. --var tend 2")
    ap.add_argument("--out", default=None, help="report folder (default examples/dambreak/report)")
    ap.add_argument("--work", default=None, help="run folders (default examples/dambreak/output)")
    ap.add_argument("--reuse", action="store_true", help="analyse finished runs with the same variables again")
    ap.add_argument("--timeout", type=float, default=3600.0, help="time bound of one run (s)")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else example_dir() / "report"
    work = Path(a.work) if a.work else example_dir() / "output"
    out.mkdir(parents=True, exist_ok=True)
    print(f"sphgrid-dambreak: codes {', '.join(a.codes)}, N {a.N}, runs in {work}, report in {out}", flush=True)
    results, exp = run_study(work, a.codes, a.N, dict(a.var), a.timeout, a.reuse, log=lambda s: print(s, flush=True))
    args_text = "sphgrid-dambreak " + " ".join(argv if argv is not None else sys.argv[1:])
    plots(out, results, exp)
    report(out, results, exp, args_text)
    print((out / "dambreak.md").read_text())
    return 0 if all("failed" not in r for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
