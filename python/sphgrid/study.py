"""Resolution study of a channel flow: error against resolution and against run time.

For every code (this package with each kernel; LAMMPS's SPH and RHEO packages
on 2D Poiseuille) and every resolution N (particles across the channel) it
runs the example deck to t nu/L^2 = tend, records the relative L2 and Linf
errors at t nu/L^2 = 0.01, 0.02, 0.05, 0.1, 0.2 and at the end, and the
measured run time (LAMMPS's loop time, ranks, steps, wall clock). Outputs in
--out: study.json, study.md, and the plots profiles.png (profiles against the
analytic curves at the sampled times), convergence.png (error against N with
the fitted order) and front.png (error against run time: the accuracy-cost
front).

    sphgrid-study                       # the full study: about 7 minutes on 2 cores
                                        # (this package at N 10-80, the references at 10-40)
    sphgrid-study --quick               # the short form the README's demo runs
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import validate

KERNELS = ("wendland/c2", "cubic", "quintic", "wendland/c4")


def available_codes(flow):
    decks = validate.FLOWS[flow]["decks"]
    root = validate.repo_root() / "examples"
    return [c for c in ("sphgrid", "sph", "rheo") if c in decks and (root / decks[c]).exists()]


def headline(errors):
    """The largest L2 error over the sampled times and the end."""
    return max(e["L2"] for e in errors)


def fitted_order(Ns, errs):
    """Least-squares slope of -log(err) against log(N): the observed order of convergence."""
    Ns, errs = np.asarray(Ns, float), np.asarray(errs, float)
    if len(Ns) < 2:
        return None
    return float(-np.polyfit(np.log(Ns), np.log(errs), 1)[0])


def series_label(run):
    return run["kernel"] if run["code"] == "sphgrid" else f"LAMMPS {run['code'].upper()} package"


# The reference packages start from the same perfect lattice as this package's
# decks (RHEO's own example perturbs it by 0.1 dx; its deck takes disorder 0).
REFERENCE_VARS = {"sph": {}, "rheo": {"disorder": 0.0}}


def run_study(out, flow, codes, kernels, Ns, tend, np_, timeout=None, log=print, Ns_ref=None, hdx=None,
              deck_vars=None):
    Ns_ref = Ns if Ns_ref is None else Ns_ref
    cases = [(c, k, N) for c in codes for k in (kernels if c == "sphgrid" else [c])
             for N in (Ns if c == "sphgrid" else Ns_ref)]
    runs, t_start = [], time.time()
    times = {}   # (code, kernel) -> list of (N, wall) to extrapolate the cost
    expo = 4 if validate.FLOWS[flow]["dim"] == 2 else 5   # particles N^d x steps N^2 (viscous limit)

    def estimate(code, kernel, N):
        # loop time scales like N^expo; start-up (MPI, LAMMPS, set-up) is a constant
        known = times.get((code, kernel)) or [w for v in times.values() for w in v]
        if not known:
            return None
        n0, loop0, overhead = known[-1]
        return overhead + loop0 * (N / n0) ** expo

    for i, (code, kernel, N) in enumerate(cases):
        try:
            info, profile = validate.run_case(out, flow, code, N, kernel, hdx if code == "sphgrid" else None,
                                              tend, np_, timeout=timeout,
                                              extra_vars=(deck_vars if code == "sphgrid" else
                                                          REFERENCE_VARS.get(code)))
            errors = validate.profile_errors(profile, info["timestep"], flow)
            runs.append({**info, "errors": errors, "headline_L2": headline(errors)})
            times.setdefault((code, kernel), []).append(
                (N, info["loop_time"], max(info["wall_time"] - info["loop_time"], 0.0)))
            status = f"max L2 {headline(errors):.3e}, loop {info['loop_time']:.2f} s"
        except Exception as exc:   # a failed run is reported, the study goes on
            runs.append({"flow": flow, "code": code, "kernel": kernel if code == "sphgrid" else code, "N": N,
                         "failed": str(exc)[-2000:]})
            status = "FAILED: " + str(exc).splitlines()[0]
        left = [estimate(c, k, n) for c, k, n in cases[i + 1:]]
        eta = sum(x for x in left if x) if all(left) else None
        log(f"[{i + 1}/{len(cases)}] {flow} {code} {kernel if code == 'sphgrid' else ''} N={N}: {status}; "
            f"{len(cases) - i - 1} left" + (f", about {eta:.0f} s to go" if eta is not None else "") +
            f" (elapsed {time.time() - t_start:.0f} s)")
    return runs


def summarise(runs, Ns_fit):
    series = {}
    for r in runs:
        if "failed" in r:
            continue
        series.setdefault((r["code"], r["kernel"]), []).append(r)
    summary = []
    for (code, kernel), rs in series.items():
        rs.sort(key=lambda r: r["N"])
        fit = [(r["N"], r["headline_L2"]) for r in rs if r["N"] in Ns_fit]
        summary.append({"code": code, "kernel": kernel,
                        "order": fitted_order([f[0] for f in fit], [f[1] for f in fit]),
                        "fit_N": [f[0] for f in fit]})
    return series, summary


def finish(fig, ax, xlabel, title, path):
    """Labels, legend and grid of a log-log error plot, saved and closed."""
    import matplotlib.pyplot as plt
    ax.set_xlabel(xlabel)
    ax.set_ylabel("max relative L2 error over sampled times")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plots(out, flow, series, summary):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # profiles at the sampled times, finest run of each series
    n = len(series)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.5 * cols, 3.6 * rows), squeeze=False)
    L = validate.PHYSICS["L"]
    tvisc = L * L / validate.PHYSICS["nu"]
    scale = validate.FLOWS[flow]["scale"]()
    yy = np.linspace(0.0, L, 201)
    for ax, ((code, kernel), rs) in zip(axes.flat, series.items()):
        r = rs[-1]
        for e in r["errors"]:
            line, = ax.plot(yy / L, validate.FLOWS[flow]["exact"](yy, e["t"] * tvisc) / scale, lw=1)
            ax.plot(np.array(e["y"]) / L, np.array(e["u"]) / scale, "o", ms=2.5, color=line.get_color(),
                    label=f"{e['t']:.3g}")
        ax.set_title(f"{series_label(r)}, N = {r['N']}", fontsize=9)
        ax.set_xlabel("y / L")
        ax.set_ylabel("u / u_scale")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(title="t nu/L^2", fontsize=6, title_fontsize=7)
    fig.suptitle(f"{flow}: SPH (dots) against the analytic solution (lines)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "profiles.png", dpi=110)
    plt.close(fig)

    orders = {(s["code"], s["kernel"]): s["order"] for s in summary}
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for key, rs in series.items():
        Ns = [r["N"] for r in rs]
        er = [r["headline_L2"] for r in rs]
        o = orders.get(key)
        ax.loglog(Ns, er, "o-", label=series_label(rs[0]) + (f" (order {o:.2f})" if o is not None else ""))
    finish(fig, ax, "particles across the channel N", f"{flow}: error against resolution",
           out / "convergence.png")

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for key, rs in series.items():
        ax.loglog([r["loop_time"] for r in rs], [r["headline_L2"] for r in rs], "o-", label=series_label(rs[0]))
        for r in rs:
            ax.annotate(str(r["N"]), (r["loop_time"], r["headline_L2"]), fontsize=6)
    finish(fig, ax, f"LAMMPS loop time (s) on {rs[0]['ranks']} ranks", f"{flow}: accuracy against cost (labels: N)",
           out / "front.png")


def report(out, flow, runs, summary, args):
    lines = [f"# {flow}: resolution study", "",
             f"Run to t nu/L^2 = {args.tend} on {args.np} MPI ranks; errors relative to the velocity scale "
             "(u_max = F L^2/(8 nu) for Poiseuille, V0 for Couette) against python/sphgrid/analytic.py. "
             "Produced by `sphgrid-study` (python/sphgrid/study.py)." +
             (" This package's deck with " + ", ".join(f"`{k} = {v}`" for k, v in args.var) + "."
              if getattr(args, "var", None) else ""), "",
             "| code | kernel | N | particles | steps | loop time (s) | wall (s) | " +
             " | ".join(f"L2 @ {t}" for t in validate.SAMPLE_TIMES) + " | L2 end | max L2 |",
             "|---|---|---|---|---|---|---|" + "---|" * (len(validate.SAMPLE_TIMES) + 2)]
    for r in runs:
        if "failed" in r:
            lines.append(f"| {r['code']} | {r['kernel']} | {r['N']} | failed | | | | " +
                         " | ".join("" for _ in validate.SAMPLE_TIMES) + " | | |")
            continue
        by = {e["label"]: e["L2"] for e in r["errors"]}
        cells = [f"{by[str(t)]:.2e}" if str(t) in by else "-" for t in validate.SAMPLE_TIMES]
        lines.append(f"| {r['code']} | {r['kernel']} | {r['N']} | {r['atoms']} | {r['steps']} | "
                     f"{r['loop_time']:.2f} | {r['wall_time']:.2f} | " + " | ".join(cells) +
                     f" | {by['end']:.2e} | {r['headline_L2']:.2e} |")
    lines += ["", "Observed order of convergence (least-squares slope of the max L2 error against N):", "",
              "| code | kernel | N fitted | order |", "|---|---|---|---|"]
    for s in summary:
        o = f"{s['order']:.2f}" if s["order"] is not None else "-"
        lines.append(f"| {s['code']} | {s['kernel']} | {', '.join(map(str, s['fit_N']))} | {o} |")
    lines += ["", "![profiles](profiles.png)", "", "![convergence](convergence.png)", "", "![front](front.png)", ""]
    (out / "study.md").write_text("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--flow", default="poiseuille", choices=sorted(validate.FLOWS))
    ap.add_argument("--N", type=int, nargs="+", default=None, help="resolutions (default 10 20 40 80)")
    ap.add_argument("--kernels", nargs="+", default=None, choices=KERNELS)
    ap.add_argument("--hdx", type=float, default=None, help="h / dx of this package's runs (default: the deck's)")
    ap.add_argument("--codes", nargs="+", default=None, choices=["sphgrid", "sph", "rheo"])
    ap.add_argument("--tend", type=float, default=1.0)
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--quick", action="store_true",
                    help="short form: N 10 20 40 with Wendland C2, the reference packages at N 10 20")
    ap.add_argument("--N-ref", type=int, nargs="+", default=None,
                    help="resolutions of the reference packages (default: those of --N up to 40; "
                         "up to 20 with --quick)")
    ap.add_argument("--timeout", type=float, default=None, help="seconds allowed per run")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a variable of this package's deck (repeatable), e.g. --var transport 1 "
                         "or --var shifting sun: the optional terms of pair sphgrid")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    Ns = a.N or ([10, 20, 40] if a.quick else [10, 20, 40, 80])
    kernels = a.kernels or (["wendland/c2"] if a.quick else list(KERNELS))
    codes = a.codes or available_codes(a.flow)
    deckdir = validate.FLOWS[a.flow]["decks"]["sphgrid"].split("/")[0]
    out = Path(a.out or validate.repo_root() / "examples" / deckdir / "output")
    out.mkdir(parents=True, exist_ok=True)
    # RHEO costs ~80x this package per run (N = 40: 80 s against 1 s), so the
    # references stop at N = 40 unless asked for more
    Ns_ref = a.N_ref or [n for n in Ns if n <= (20 if a.quick else 40)]
    ncases = sum(len(kernels) * len(Ns) if c == "sphgrid" else len(Ns_ref) for c in codes)
    print(f"sphgrid-study: {a.flow}, codes {', '.join(codes)}, kernels {', '.join(kernels)}, N {Ns}, "
          f"to t nu/L^2 = {a.tend} on {a.np} ranks: {ncases} runs", flush=True)
    runs = run_study(out, a.flow, codes, kernels, Ns, a.tend, a.np, a.timeout,
                     log=lambda s: print(s, flush=True), Ns_ref=Ns_ref, hdx=a.hdx, deck_vars=dict(a.var))
    Ns_fit = [n for n in Ns if n >= 20] or Ns
    series, summary = summarise(runs, Ns_fit)
    (out / "study.json").write_text(json.dumps({"flow": a.flow, "tend": a.tend, "ranks": a.np, "deck_vars": dict(a.var),
                                                "runs": runs,
                                                "orders": summary}, indent=1))
    report(out, a.flow, runs, summary, a)
    if series:
        plots(out, a.flow, series, summary)
    print((out / "study.md").read_text().split("![")[0])
    print(f"sphgrid-study: report {out / 'study.md'} (plots profiles.png, convergence.png, front.png; "
          f"data study.json) in {out}")
    return 1 if any("failed" in r for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
