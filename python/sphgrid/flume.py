"""The wave flume (examples/flume) against linear wave-maker theory.

Runs examples/flume/in.flume (or reads a finished run with --from), fits the
steady part of each gauge's elevation with its first harmonics, and compares

- the wave height with the piston wave-maker's transfer function of linear
  theory (Biesel & Suquet 1951; Dean & Dalrymple, Water Wave Mechanics for
  Engineers and Scientists, 1991, eq. 6.19):
      H / S = 2 (cosh 2kd - 1) / (sinh 2kd + 2kd),
  S the full stroke of the piston, d the water depth;
- the wavelength from the phase along the gauges with the dispersion
  relation omega^2 = g k tanh(k d) (Dean & Dalrymple eq. 3.40).

The transfer function gives the height of the wave the piston makes; on its
way along the flume a numerical (or real) wave loses height, so the heights
at the gauges are also fitted with H(x) = H0 exp(-mu x) (least squares of
ln H over the gauges): H0, the height the piston made, is compared with the
transfer function, and mu is the loss along the flume, reported per
wavelength, 1 - exp(-mu L). The gauges start at 0.5 L, past the evanescent
modes of the piston: the first decays as exp(-k1 x), k1 d in (pi/2, pi) the
root of omega^2 = -g k1 tan(k1 d) (Dean & Dalrymple sec. 6.3), for the
deck (2.796), so that at 0.5 L (2.6 d) it is 7e-4 of its size at the piston.

Bounds (issue #19): the generated height H0 within 5 % of the transfer
function, the wavelength within 2 %; each gauge's height against the 5 % is
reported beside them (it includes the loss along the flume).
Writes flume.json, flume.md, flume_gauges.png and flume_snapshot.png.

    sphgrid-flume --np 2 --out examples/flume/output
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import logs, runner

HEIGHT_BOUND = 0.05
LENGTH_BOUND = 0.02


def wavenumber(omega, d, g=9.81):
    """k of omega^2 = g k tanh(k d), by Newton's method from the deep-water guess."""
    s = omega ** 2 * d / g
    kd = s / math.sqrt(math.tanh(s))    # Eckart (1952), within ~5 %
    for _ in range(50):
        t = math.tanh(kd)
        step = (kd * t - s) / (t + kd * (1.0 - t * t))
        kd -= step
        if abs(step) < 1e-15 * kd:
            break
    return kd / d


def biesel(kd):
    """Wave height over piston stroke, H / S, of linear theory for a piston wave-maker."""
    return 2.0 * (math.cosh(2 * kd) - 1.0) / (math.sinh(2 * kd) + 2 * kd)


def read_gauges(path):
    """t, piston x, and the elevations (one column per gauge)."""
    data = np.loadtxt(path, comments="#", ndmin=2)
    return data[:, 0], data[:, 1], data[:, 2:]


def harmonic_fit(t, y, omega, nharm=3):
    """Least-squares fit y = c + sum_n a_n cos(n w t) + b_n sin(n w t); returns the
    first harmonic's amplitude and phase (y ~ A cos(w t - phase)) and the rms residual."""
    cols = [np.ones_like(t)]
    for n in range(1, nharm + 1):
        cols += [np.cos(n * omega * t), np.sin(n * omega * t)]
    M = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(M, y, rcond=None)
    a, b = coef[1], coef[2]
    return math.hypot(a, b), math.atan2(b, a), float(np.sqrt(np.mean((M @ coef - y) ** 2)))


def analyse(log_text, gauges_path, window_periods=4.0):
    p = logs.printed_values(log_text, "flume-params:")
    d, T, S = p["d"], p["T"], p["S"]
    xg = [float(v) for v in str(p["gauges"]).split(",")]
    omega = 2 * math.pi / T
    k = wavenumber(omega, d)
    L = 2 * math.pi / k
    ratio = biesel(k * d)
    t, xp, eta = read_gauges(gauges_path)
    t_end = t[-1]
    sel = t >= t_end - window_periods * T
    stroke, _, _ = harmonic_fit(t[sel], xp[sel], omega)
    rows = []
    for i, x in enumerate(xg):
        amp, phase, resid = harmonic_fit(t[sel], eta[sel, i], omega)
        rows.append({"x": x, "x_over_L": x / L, "H": 2 * amp, "phase": phase, "residual": resid})
    # the phase grows by k per unit length: eta ~ cos(w t - k x)
    ph = np.unwrap([r["phase"] for r in rows])
    k_fit = float(np.polyfit(xg, ph, 1)[0])
    H_theory = ratio * 2 * stroke    # with the piston's measured stroke (2 x its fitted amplitude)
    H_mean = float(np.mean([r["H"] for r in rows]))
    for r in rows:
        r["H_error"] = r["H"] / H_theory - 1.0
    # H(x) = H0 exp(-mu x): the height the piston made and the loss along the flume
    slope, intercept = np.polyfit(xg, np.log([r["H"] for r in rows]), 1)
    H0, mu = float(math.exp(intercept)), float(-slope)
    L_fit = 2 * math.pi / k_fit
    return {
        "d": d, "T": T, "S_deck": S, "S_measured": 2 * stroke, "kd": k * d, "L_theory": L,
        "H_over_S_theory": ratio, "H_theory": H_theory, "gauges": rows, "H_mean": H_mean,
        "H_mean_error": H_mean / H_theory - 1.0, "L_fit": L_fit, "L_error": L_fit / L - 1.0,
        "c_theory": L / T, "c_fit": L_fit / T, "window": [float(t_end - window_periods * T), float(t_end)],
        "steepness_H_over_L": H_theory / L, "H_over_d": H_theory / d,
        "H0": H0, "H0_error": H0 / H_theory - 1.0, "mu": mu, "loss_per_wavelength": 1.0 - math.exp(-mu * L),
        "dx": p.get("dx"), "c0": p.get("c0"),
    }


def plots(out, result, gauges_path, dump_path=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, xp, eta = read_gauges(gauges_path)
    T, L, H = result["T"], result["L_theory"], result["H_theory"]
    omega = 2 * math.pi / T
    k = 2 * math.pi / L
    g0 = result["gauges"][0]
    n = len(result["gauges"])
    fig, axes = plt.subplots(n, 1, figsize=(9, 1.8 * n + 0.6), sharex=True)
    for i, (ax, r) in enumerate(zip(axes, result["gauges"])):
        e = eta[:, i] - np.mean(eta[t >= result["window"][0], i])
        ax.plot(t / T, 100 * e, lw=1.0, label="SPH (this package)")
        # theory: the Biesel height, the phase of gauge 1 carried by the linear k
        ts = t[t >= result["window"][0]]
        ax.plot(ts / T, 100 * 0.5 * H * np.cos(omega * ts - g0["phase"] - k * (r["x"] - g0["x"])), "k--", lw=1.0,
                label="linear theory")
        ax.axvspan(result["window"][0] / T, result["window"][1] / T, color="0.9", zorder=0)
        ax.set_ylabel(f"eta (cm)\nx = {r['x_over_L']:.2f} L")
        ax.text(0.01, 0.8, f"H = {100 * r['H']:.3f} cm ({100 * r['H_error']:+.1f} %)", transform=ax.transAxes, fontsize=8)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t / T")
    axes[0].set_title(f"Wave flume: d = {result['d']} m, T = {T} s, kd = {result['kd']:.3f}, "
                      f"H/S theory {result['H_over_S_theory']:.3f}; fitted window shaded")
    fig.tight_layout()
    fig.savefig(out / "flume_gauges.png", dpi=110)
    plt.close(fig)
    if dump_path and Path(dump_path).exists():
        lines = Path(dump_path).read_text().splitlines()
        start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
        tstep = lines[max(i for i, l in enumerate(lines) if l.startswith("ITEM: TIMESTEP")) + 1]
        cols = lines[start].split()[2:]
        a = np.array([[float(v) for v in l.split()] for l in lines[start + 1:]])
        c = {name: a[:, j] for j, name in enumerate(cols)}
        fig, ax = plt.subplots(figsize=(12, 2.6))
        fl = c["type"] == 1
        sc = ax.scatter(c["x"][fl], c["y"][fl], c=c["vx"][fl], s=0.4, cmap="coolwarm",
                        vmin=-np.abs(c["vx"][fl]).max(), vmax=np.abs(c["vx"][fl]).max())
        ax.scatter(c["x"][~fl], c["y"][~fl], s=0.4, c="0.4")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"The flume at step {tstep} (colour: horizontal velocity, m/s); sponge from x = "
                     f"{result.get('xs', float('nan')):.2f} m")
        fig.colorbar(sc, ax=ax, fraction=0.02)
        fig.tight_layout()
        fig.savefig(out / "flume_snapshot.png", dpi=130)
        plt.close(fig)


def report(out, result, wall):
    ok_h = abs(result["H0_error"]) <= HEIGHT_BOUND
    ok_each = all(abs(r["H_error"]) <= HEIGHT_BOUND for r in result["gauges"])
    ok_l = abs(result["L_error"]) <= LENGTH_BOUND
    lines = ["# Wave flume against linear wave-maker theory", "",
             f"Depth d = {result['d']} m, period T = {result['T']} s, kd = {result['kd']:.4f} (intermediate depth), "
             f"dx = {result['dx']:.5g} m, c0 = {result['c0']:.4g} m/s; run time {wall:.0f} s.",
             f"Piston stroke S = {100 * result['S_measured']:.4f} cm (measured; the deck's {100 * result['S_deck']:.4f} cm).",
             f"Wave steepness H/L = {result['steepness_H_over_L']:.4f}, H/d = {result['H_over_d']:.3f}.", "",
             f"Fitted over t = {result['window'][0]:.2f} to {result['window'][1]:.2f} s (the last periods, steady waves).", "",
             "| gauge x (m) | x / L | H (cm) | H theory (cm) | error | fit residual (cm) |",
             "|---|---|---|---|---|---|"]
    for r in result["gauges"]:
        lines.append(f"| {r['x']:.4f} | {r['x_over_L']:.2f} | {100 * r['H']:.4f} | {100 * result['H_theory']:.4f} | "
                     f"{100 * r['H_error']:+.2f} % | {100 * r['residual']:.4f} |")
    lines += ["",
              f"- Wave height the piston made, H0 of H(x) = H0 exp(-mu x) fitted to the gauges: {100 * result['H0']:.4f} cm "
              f"against {100 * result['H_theory']:.4f} cm (H/S = {result['H_over_S_theory']:.4f}, Biesel & Suquet 1951): "
              f"{100 * result['H0_error']:+.2f} %; bound {100 * HEIGHT_BOUND:.0f} %: {'met' if ok_h else 'NOT met'}.",
              f"- Loss along the flume: mu = {result['mu']:.4f} /m, {100 * result['loss_per_wavelength']:.2f} % of the "
              f"height per wavelength.",
              f"- Wave height, mean of the gauges: {100 * result['H_mean']:.4f} cm against {100 * result['H_theory']:.4f} cm "
              f"(H/S = {result['H_over_S_theory']:.4f}, Biesel & Suquet 1951): {100 * result['H_mean_error']:+.2f} %; "
              f"within {100 * HEIGHT_BOUND:.0f} % at every gauge (the loss along the flume included): "
              f"{'yes' if ok_each else 'no'}.",
              f"- Wavelength from the phase along the gauges: {result['L_fit']:.4f} m against {result['L_theory']:.4f} m "
              f"(omega^2 = g k tanh kd): {100 * result['L_error']:+.2f} %; phase speed {result['c_fit']:.4f} m/s against "
              f"{result['c_theory']:.4f} m/s; bound {100 * LENGTH_BOUND:.0f} %: {'met' if ok_l else 'NOT met'}.",
              "", "![gauges](flume_gauges.png)", "", "![snapshot](flume_snapshot.png)", ""]
    (out / "flume.md").write_text("\n".join(lines))
    result = dict(result, height_bound_met=ok_h, height_within_bound_at_every_gauge=ok_each,
                  length_bound_met=ok_l, wall_time=wall)
    (out / "flume.json").write_text(json.dumps(result, indent=1))
    return ok_h and ok_l


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="flume-output", help="folder for the run and the report")
    ap.add_argument("--from", dest="source", help="a folder holding a finished run (flume.log, flume.gauges)")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a deck variable (repeatable), e.g. --var tend 12")
    ap.add_argument("--timeout", type=float, default=3600)
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    src = Path(a.source) if a.source else out
    wall = float("nan")
    if not a.source:
        lmp, plugin = runner.tools()
        deck = runner.repo_root() / "examples" / "flume" / "in.flume"
        variables = {"plugin": plugin, "dumpevery": 0.5, **dict(a.var)}
        print(f"sphgrid-flume: running {deck.name} on {a.np} rank(s) in {out} ...", flush=True)
        t0 = time.time()
        r = runner.run(deck, variables, out, timeout=a.timeout, lmp=lmp, log="flume.log", screen="none", np_=a.np)
        wall = time.time() - t0
        if r.rc != 0 or r.timed_out:
            print((r.log or r.output)[-3000:], file=sys.stderr)
            return 1
    log_text = (src / "flume.log").read_text()
    loops = logs.loop_times(log_text)
    if loops and not math.isfinite(wall):
        wall = loops[-1]["loop_time"]
    result = analyse(log_text, src / "flume.gauges")
    result["xs"] = logs.printed_values(log_text, "flume-params:").get("xs")
    plots(out, result, src / "flume.gauges", src / "flume.dump")
    ok = report(out, result, wall)
    print((out / "flume.md").read_text())
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
