"""Dam break against a wall (examples/dambreak-pressure) against Lobovsky et al. 2014.

The scene is the H = 300 mm series of Lobovsky, Botia-Vera, Castellana,
Mas-Soler & Souto-Iglesias, J. Fluids Struct. 48 (2014) 407: a column H high and
600 mm long in a tank 1610 mm long, sensor 1 on the far wall 3 mm above the bed
(python/sphgrid/reference/lobovsky2014.json, which names the sources). For every
series (this package without density diffusion, with diffusion antuono or
fourtakas, ...) and every resolution N (particles across H) the tool runs
examples/dambreak-pressure/in.lobovsky through sphgrid.runner and measures

- the probe: the fluid pressure at the sensor by kernel interpolation of the
  fluid particles of the deck's probe dump (every 0.1 ms of simulated time),
  Shepard-normalised and with the hydrostatic term of Adami et al. (2012, eq. 27),
      p(s) = sum_f V_f W_sf [p_f + rho_f g (y_f - y_s)] / sum_f V_f W_sf,
  V_f = m / rho_f, W the deck's kernel with h of the deck, and averaged over the
  sensor's face (a disc of diameter D on the wall, whose 2D footprint is the
  segment y_s +- D/2 weighted by the disc's chord length; Gauss-Chebyshev
  quadrature of the second kind); the probe reads 0 (dry) where the kernel sum
  sum_f V_f W_sf is below WMIN;
- for comparison, the Adami pressure of the wall particles nearest the sensor
  (the first wall column, linear in y at y_s);
- the impact peak: the largest probe value within PEAK_SPAN of the arrival
  (the first sample above ARRIVAL of rho0 g H), its time, against Lobovsky's
  Table 2 (median and 2.5 / 97.5 % percentiles of the per-run peak over 100 runs)
  and the impact times of the two sensor-1 records in the JSON;
- the plateau: the time mean of the probe over PLATEAU = [3.5, 5.5] in
  t sqrt(g/H), the stretch of the experimental records between the decay of the
  impact (P* 0.72 at 3.42) and the rise to the second peak (0.79 at 5.90), against
  the same mean of the digitised sensor-1 curve and the range it spans there;
- the surge front x(t) (the rightmost fluid particle plus half a spacing): its
  mean speed for t sqrt(g/H) > 1 until it is within a support of the far wall,
  against Lobovsky's Table 1 (1.56 sqrt(gH)) and Martin & Moyce's columns as
  Lobovsky reduce them (1.48, 1.69), and the curve against Martin & Moyce's
  n^2 = 2 record in the H-based variables (x - a)/H against t sqrt(g/H);
- the run time (LAMMPS's loop time and its CPU use; the wall clock of a fresh run in the JSON).

Outputs in --out (default examples/dambreak-pressure/report): dambreak_pressure.json,
dambreak_pressure.md, pressure.png (P* against t* per series, every resolution, with
the experimental curve and the Table 2 band), pressure_impact.png (the impact),
front.png, and signals/SERIES-N.txt (the probe record of every run); the runs
themselves in --work (default examples/dambreak-pressure/output/).

    sphgrid-dambreak-pressure                                     # N 40 60 80, none and antuono
    sphgrid-dambreak-pressure --N 40 --series none antuono fourtakas
    sphgrid-dambreak-pressure --series none "shift:shifting=sun,A=4"   # a series of one's own
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import logs, runner
from .kernels import KERNELS, kernel_w

PARAMS_TAG = "lobovsky-params:"
PLATEAU = (3.5, 5.5)      # plateau window in t sqrt(g/H) (see the module docstring)
ARRIVAL = 0.05            # arrival: the first probe value above this fraction of rho0 g H
PEAK_SPAN = 1.0           # the impact peak is looked for within this many sqrt(H/g) of the arrival
WMIN = 0.05               # the Shepard probe is dry (reads 0) below this kernel sum (0.25 in a wet corner)
WET = 0.7                 # a sensor is wet when its kernel sum is at least this fraction of the start lattice's
FILTER_MS = 5.0           # running mean (ms) of the filtered peak: the impact's acoustic ringing (2-6 ms periods)
NQUAD = 5                 # quadrature points over the sensor face
SENSOR_D = 0.004          # sensor diameter (m): "several mm"; the exact size was not found (README.md)
SERIES = {
    "none": {},
    "antuono": {"diffusion": "antuono", "delta": 0.1},
    "fourtakas": {"diffusion": "fourtakas", "delta": 0.1},
    "molteni": {"diffusion": "molteni", "delta": 0.1},
}


def example_dir():
    return runner.repo_root() / "examples" / "dambreak-pressure"


def reference_dir():
    return Path(__file__).resolve().parent / "reference"


# --- the experiment ----------------------------------------------------------------------------

def lobovsky(path=None):
    """What the comparison needs from lobovsky2014.json: sensor 1's Table 2 peak (P*, rho 1000),
    the digitised sensor-1 curve and its peak, the single-run record's peak and onset, the
    Table 1 front speeds and the geometry."""
    d = json.loads(Path(path or reference_dir() / "lobovsky2014.json").read_text())
    s1 = d["peak_pressure_table2_H300"]["sensors"][0]
    curve = d["sensor1_curves"]["pysph_digitised_p1"]
    tnl = d["sensor1_curves"]["tnl_sph_single_run"]
    t, p = np.array(curve["t_star"]), np.array(curve["p_star"])
    plateau = curve_window_mean(t, p, *PLATEAU)
    # the single run around its peak, piecewise linear through the values the JSON records
    # (its onset, peak and after-peak samples), and the same under the FILTER_MS running mean
    tk = [2.426, 2.44061, 2.44090, 2.44318, 2.44461, tnl["peak"]["t_star"]] + \
        [a for a, _ in tnl["after_peak_t_star_p_star"]]
    pk = [0.0, 0.005, 0.0068, 0.0568, 0.5368, tnl["peak"]["p_star"]] + [b for _, b in tnl["after_peak_t_star_p_star"]]
    g, H = d["setup"]["fluid_used_by_AQUAgpusph_for_this_case"]["g_m_s2"], 0.3
    tt = np.linspace(tk[0], tk[-1], 20001)
    pf = running_mean(tt, np.interp(tt, tk, pk), FILTER_MS * 1e-3 / math.sqrt(H / g))
    factor = float(pf.max() / tnl["peak"]["p_star"])
    inwin = (t >= PLATEAU[0]) & (t <= PLATEAU[1])
    return {
        "peak_median": s1["median_over_rho_g_H_rho1000"], "peak_p2_5": s1["p2_5_over_rho_g_H_rho1000"],
        "peak_p97_5": s1["p97_5_over_rho_g_H_rho1000"], "peak_median_mbar": s1["median_mbar"],
        "peak_band_mbar": [s1["p2_5_mbar"], s1["p97_5_mbar"]],
        "curve_t": t, "curve_p": p, "curve_peak": curve["peak"],
        "single_run_peak": tnl["peak"], "single_run_onset_t": 2.44090,
        "single_run_key_t": tk, "single_run_key_p": pk, "single_run_filtered_peak": float(pf.max()),
        # the factor by which the filter lowers the single run's peak, applied to the Table 2 band
        "filter_factor": factor,
        "peak_band_filtered": [factor * s1["p2_5_over_rho_g_H_rho1000"], factor * s1["p97_5_over_rho_g_H_rho1000"]],
        "peak_median_filtered": factor * s1["median_over_rho_g_H_rho1000"],
        "plateau_mean": plateau,
        # the range of the digitised curve over the window, its samples and the window's ends
        "plateau_range": [float(min(p[inwin].min(), np.interp(PLATEAU, t, p).min())),
                          float(max(p[inwin].max(), np.interp(PLATEAU, t, p).max()))],
        "single_run_plateau_sample": [0.654, 0.707],
        "front_speed": d["front_speed_table1"]["H300"],
        "front_speed_mm": [1.48, 1.69],
        "impact_time_scatter_s": 0.012,
        "rho_g_H_mbar": d["nondimensionalisation"]["rho_g_H_for_H300"]["rho_1000_mbar"],
    }


def martin_moyce(path=None):
    """Martin & Moyce's n^2 = 2 record (a = 2.25 in) in the H-based variables of this scene:
    tau = t sqrt(g/H) = T / (n sqrt 2) and xi = (x - a)/H = (Z - 1)/n^2, with n^2 = 2."""
    d = json.loads(Path(path or reference_dir() / "martin_moyce1952.json").read_text())
    s = d["figure3_n2_2_a_2p25in"]
    T, Z = np.array(s["T"]), np.array(s["Z"])
    n2 = 2.0
    return {"tau": T / math.sqrt(2.0 * n2), "xi": (Z - 1.0) / n2, "T": T, "Z": Z}


_trapezoid = getattr(np, "trapezoid", None) or np.trapz   # numpy 2 renamed it


def curve_window_mean(t, p, t0, t1):
    """Time mean over [t0, t1] of the piecewise-linear curve through (t, p) (trapezoidal rule)."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    inner = (t > t0) & (t < t1)
    ts = np.concatenate([[t0], t[inner], [t1]])
    ps = np.interp(ts, t, p)
    return float(_trapezoid(ps, ts) / (t1 - t0))


# --- the probe ---------------------------------------------------------------------------------

def read_probe_dump(path):
    """The snapshots of the deck's probe dump (dump custom with TIME): a list of dicts
    with "time", "step" and arrays id, type, x, y, d_rho, d_p (sorted by id)."""
    text = Path(path).read_text()
    snaps = []
    for block in text.split("ITEM: TIME\n")[1:]:
        lines = block.split("\n")
        t = float(lines[0])
        step = int(lines[2])
        n = int(lines[4])
        cols = lines[9].split()[2:]
        if n:
            a = np.array(" ".join(lines[10:10 + n]).split(), dtype=float).reshape(n, len(cols))
        else:
            a = np.zeros((0, len(cols)))
        snap = {c: a[:, k] for k, c in enumerate(cols)}
        snap.update(time=t, step=step)
        snaps.append(snap)
    return snaps


def sensor_points(ys, D, n=NQUAD):
    """Heights and weights (summing to 1) that average a quantity over a disc of diameter D
    centred at height ys on a wall: the 2D footprint y in [ys - D/2, ys + D/2] weighted by the
    chord length sqrt(1 - u^2), u = 2 (y - ys)/D. Gauss-Chebyshev quadrature of the second
    kind, exact for polynomials of degree up to 2n - 1 in y; D = 0 gives the point ys."""
    if D <= 0.0 or n <= 1:
        return np.array([ys]), np.array([1.0])
    k = np.arange(1, n + 1)
    u = np.cos(k * np.pi / (n + 1))
    w = np.sin(k * np.pi / (n + 1)) ** 2
    return ys + 0.5 * D * u, w / w.sum()


def wet_kernel_sum(xs, ys, dx, h, kernel="wendland/c2", side=1.0):
    """The kernel sum sum_f V_f W_sf at a point (xs, ys) on a wall x = xs of a tank whose bed is
    y = 0, when the fluid at rest fills the tank's corner on the start lattice (particles at
    x = xs - side (i + 1/2) dx, y = (j + 1/2) dx, V_f = dx^2): what the probe's kernel sum is
    where the sensor is wet (about 1/4 in the corner, 1/2 on the wall high above the bed)."""
    kappa = KERNELS[kernel][0]
    n = int(math.ceil(kappa * h / dx)) + 2
    i, j = np.meshgrid(np.arange(n), np.arange(n + int(math.ceil(ys / dx)) + 2), indexing="ij")
    x = xs - side * (i + 0.5) * dx
    y = (j + 0.5) * dx
    r = np.hypot(x - xs, y - ys)
    return float((kernel_w(kernel, 2, r, h) * dx * dx).sum())


def interpolate(px, py, x, y, p, rho, mass, h, kernel="wendland/c2", g=9.81, hydrostatic=True, wmin=WMIN,
                wwet=None):
    """Kernel interpolation of the pressure at the points (px, py) from particles at (x, y)
    with pressure p and density rho,
        p(s) = sum_f V_f W_sf [p_f + rho_f g (y_f - y_s)] / max(sum_f V_f W_sf, wwet),
    V_f = mass / rho_f, the hydrostatic term (Adami et al. 2012, eq. 27) only with hydrostatic.
    With wwet None it is Shepard-normalised (the denominator is the kernel sum) and a point whose
    kernel sum is below wmin reads 0; with wwet (the kernel sum of a wet sensor,
    :func:`wet_kernel_sum`) it is normalised for the part of the support the wall cuts off but
    not for the part the air leaves empty, which counts as p = 0: a sensor half in the air reads
    about half the pressure of the water on its other half. Returns the values and the kernel
    sums sum_f V_f W_sf."""
    px, py = np.atleast_1d(np.asarray(px, float)), np.atleast_1d(np.asarray(py, float))
    x, y, p, rho = (np.asarray(a, float) for a in (x, y, p, rho))
    r = np.hypot(px[:, None] - x[None, :], py[:, None] - y[None, :])
    vw = kernel_w(kernel, 2, r, h) * (mass / rho)[None, :]
    wsum = vw.sum(axis=1)
    f = p[None, :] + (rho[None, :] * g * (y[None, :] - py[:, None]) if hydrostatic else 0.0)
    num = (vw * f).sum(axis=1)
    if wwet is not None:
        return num / np.maximum(wsum, wwet), wsum
    val = np.where(wsum >= wmin, num / np.where(wsum > 0.0, wsum, 1.0), 0.0)
    return val, wsum


def wall_pressure(snap, xs, ys, dx, fluid_type=1):
    """The Adami pressure of the wall particles at the sensor: the column of wall particles
    nearest the wall plane x = xs on the wall's side, linear in y at ys (nan if missing)."""
    wall = snap["type"] != fluid_type
    if not wall.any():
        return float("nan")
    xw, yw, pw = snap["x"][wall], snap["y"][wall], snap["d_p"][wall]
    col = np.abs(np.abs(xw - xs) - 0.5 * dx) < 0.25 * dx
    if col.sum() < 2:
        return float("nan")
    order = np.argsort(yw[col])
    return float(np.interp(ys, yw[col][order], pw[col][order]))


def probe_signal(snaps, params, D=SENSOR_D, nquad=NQUAD, hydrostatic=True, wmin=WMIN):
    """The probe record: arrays t (s); p (Pa), the sensor-face mean normalised for the wall and
    not for the air (the kernel sum of the wet sensor at each quadrature point,
    :func:`wet_kernel_sum`); p_shepard (Pa), the same Shepard-normalised (dry below wmin);
    p_point (Pa), as p at the sensor's centre alone; wsum, the kernel sum at the centre over that
    of the start lattice; p_wall (Pa), the Adami wall pressure at the sensor. The sensor counts as
    wet where its kernel sum is at least WET of the start lattice's, as the kernel sum of a wet
    but disordered support scatters about the lattice's by a few %."""
    xs, ys, h, dx = params["xs"], params["ys"], params["h"], params["dx"]
    kernel, g, mass = params["kernel"], params["g"], params["mass"]
    side = 1.0 if params.get("sensor", "far") == "far" else -1.0
    yq, wq = sensor_points(ys, D, nquad)
    px = np.append(np.full_like(yq, xs), xs)
    py = np.append(yq, ys)
    wlat = np.array([wet_kernel_sum(xs, y, dx, h, kernel, side) for y in py])
    wwet = WET * wlat
    out = {k: np.empty(len(snaps)) for k in ("t", "p", "p_shepard", "p_point", "wsum", "p_wall")}
    for i, s in enumerate(snaps):
        fl = s["type"] == 1
        args = (s["x"][fl], s["y"][fl], s["d_p"][fl], s["d_rho"][fl], mass, h, kernel, g, hydrostatic, wmin)
        vals, wsum = interpolate(px, py, *args, wwet=wwet)
        shep, _ = interpolate(px[:-1], py[:-1], *args)
        out["t"][i] = s["time"]
        out["p"][i] = float(np.dot(wq, vals[:-1]))
        out["p_shepard"][i] = float(np.dot(wq, shep))
        out["p_point"][i] = float(vals[-1])
        out["wsum"][i] = float(wsum[-1] / wlat[-1])
        out["p_wall"][i] = wall_pressure(s, xs, ys, dx)
    return out


# --- what the record says ----------------------------------------------------------------------

def arrival(t, p, level):
    """The first time p exceeds level (nan if never)."""
    above = np.nonzero(np.asarray(p) > level)[0]
    return float(t[above[0]]) if len(above) else float("nan")


def impact_peak(t, p, level, span):
    """(peak value, its time, the arrival time): the largest p within span of the first time
    p exceeds level; (nan, nan, nan) if it never does."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    ta = arrival(t, p, level)
    if not math.isfinite(ta):
        return float("nan"), float("nan"), float("nan")
    sel = (t >= ta) & (t <= ta + span)
    k = np.argmax(np.where(sel, p, -np.inf))
    return float(p[k]), float(t[k]), ta


def running_mean(t, p, width):
    """The centred running mean of the sampled record (t, p) over a window of the given width
    in t: the time mean of its piecewise-linear interpolant over [t - width/2, t + width/2]
    (the window clipped at the record's ends); the record itself for width 0."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    if width <= 0.0 or len(t) < 2:
        return p.copy()
    # the integral of the interpolant is piecewise quadratic: exact at the samples, and between
    # them from the trapezoid up to the point
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(t))])

    def integral(x):
        k = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
        dx = np.clip(x, t[0], t[-1]) - t[k]
        slope = (p[k + 1] - p[k]) / (t[k + 1] - t[k])
        return cum[k] + p[k] * dx + 0.5 * slope * dx * dx

    lo = np.clip(t - 0.5 * width, t[0], t[-1])
    hi = np.clip(t + 0.5 * width, t[0], t[-1])
    return (integral(hi) - integral(lo)) / (hi - lo)


def plateau_mean(t, p, t0, t1):
    """Time mean of the sampled record over [t0, t1] (trapezoidal rule on the samples, the
    window's ends linearly interpolated); nan if the record does not cover the window."""
    t = np.asarray(t, float)
    if len(t) < 2 or t[0] > t0 or t[-1] < t1:
        return float("nan")
    return curve_window_mean(t, p, t0, t1)


def plateau_rms(t, p, t0, t1):
    """The rms deviation of the samples within [t0, t1] from their mean: the noise of the record
    over the plateau (nan without samples there)."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    sel = (t >= t0) & (t <= t1)
    return float(np.std(p[sel])) if sel.any() else float("nan")


def read_front(path):
    """t (s), t*, x_front (m), y_top (m), E/E0 of the deck's front file."""
    a = np.loadtxt(path, comments="#", ndmin=2)
    return {"t": a[:, 0], "tstar": a[:, 1], "x": a[:, 2], "ytop": a[:, 3], "E": a[:, 4]}


def front_speed(tstar, x, H, Lcol, L, reach, t0=1.0):
    """Mean front speed over sqrt(g H) for t* >= t0 while the front is more than reach short of
    the far wall: the least-squares slope of x/H against t* (nan with fewer than 3 samples), and
    the t* at which the front first gets within reach of the wall."""
    tstar, x = np.asarray(tstar, float), np.asarray(x, float)
    near = np.nonzero(x >= L - reach)[0]
    t_wall = float(tstar[near[0]]) if len(near) else float("nan")
    sel = (tstar >= t0) & (x < L - reach)
    if near.size:
        sel &= tstar < t_wall
    if sel.sum() < 3:
        return float("nan"), t_wall
    return float(np.polyfit(tstar[sel], x[sel] / H, 1)[0]), t_wall


def front_table(tstar, x, H, Lcol, taus):
    """xi = (x_front - Lcol)/H of the run at the times taus (t*), linearly interpolated."""
    return [float(np.interp(tau, tstar, (np.asarray(x) - Lcol) / H)) for tau in taus]


# --- runs --------------------------------------------------------------------------------------

def parse_series(items):
    """Series names: a key of SERIES, or NAME:K=V,K=V (deck variables)."""
    out = []
    for item in items:
        if ":" in item:
            name, spec = item.split(":", 1)
            vars_ = dict(kv.split("=", 1) for kv in spec.split(",") if kv)
        elif item in SERIES:
            name, vars_ = item, dict(SERIES[item])
        else:
            raise SystemExit(f"unknown series '{item}': one of {', '.join(SERIES)} or NAME:K=V,...")
        out.append({"name": name, "vars": vars_})
    return out


def run_dir(work, series, N):
    return Path(work) / f"{series}-N{N}"


def analyse_run(folder, prefix="lobovsky", D=SENSOR_D, wmin=WMIN):
    """Everything measured from a finished run in folder (log.lammps, the probe dump and the
    front file): parameters, probe record, peak, plateau, front, run time."""
    folder = Path(folder)
    text = (folder / "log.lammps").read_text(errors="replace")
    params = logs.printed_values(text, PARAMS_TAG)
    snaps = read_probe_dump(folder / f"{prefix}.probe")
    sig = probe_signal(snaps, params, D=D, wmin=wmin)
    H, g, rho0 = params["H"], params["g"], params["rho0"]
    tu = math.sqrt(H / g)
    P = rho0 * g * H
    tstar = sig["t"] / tu
    pk, tpk, tar = impact_peak(tstar, sig["p"] / P, ARRIVAL, PEAK_SPAN)
    pkw, tpkw, _ = impact_peak(tstar, sig["p_wall"] / P, ARRIVAL, PEAK_SPAN)
    pks, tpks, _ = impact_peak(tstar, sig["p_shepard"] / P, ARRIVAL, PEAK_SPAN)
    filt = running_mean(tstar, sig["p"] / P, FILTER_MS * 1e-3 / tu)
    pkf, tpkf, _ = impact_peak(tstar, filt, ARRIVAL, PEAK_SPAN)
    sig["p_filtered"] = filt * P
    fr = read_front(folder / f"{prefix}.front")
    reach = params["kappa"] * params["h"]
    speed, t_wall = front_speed(fr["tstar"], fr["x"], H, params["Lcol"], params["L"], reach)
    loops = logs.loop_times(text)
    dt_samples = np.diff(sig["t"])
    return {
        "params": params, "signal": sig, "front": fr,
        "peak": pk, "t_peak": tpk, "t_arrival": tar, "peak_wall": pkw, "t_peak_wall": tpkw,
        "peak_shepard": pks, "t_peak_shepard": tpks, "peak_filtered": pkf, "t_peak_filtered": tpkf,
        "plateau": plateau_mean(tstar, sig["p"] / P, *PLATEAU),
        "plateau_rms": plateau_rms(tstar, sig["p"] / P, *PLATEAU),
        "plateau_wall": plateau_mean(tstar, sig["p_wall"] / P, *PLATEAU),
        "front_speed": speed, "t_front_at_wall": t_wall,
        "front_xi": front_table(fr["tstar"], fr["x"], H, params["Lcol"], [1.0, 1.5, 2.0]),
        "ytop_max": float(np.max(fr["ytop"])), "E_end": float(fr["E"][-1]),
        "samples": len(snaps), "sample_dt_max": float(dt_samples.max()) if len(dt_samples) else float("nan"),
        "loop_time": loops[-1]["loop_time"] if loops else float("nan"),
        "steps": loops[-1]["steps"] if loops else 0, "atoms": loops[-1]["atoms"] if loops else 0,
        "cpu_use": logs.cpu_use(text), "tend_reached": float(tstar[-1]),
    }


def run_case(work, series, N, extra=None, timeout=None, reuse=False):
    """Run the deck for one series at resolution N in work/SERIES-N (unless reuse and a finished
    run with the same variables is there) and analyse it. Returns the result (wall_time nan when reused)."""
    folder = run_dir(work, series["name"], N)
    variables = {"N": N, **series["vars"], **(extra or {})}
    stamp = folder / "variables.json"
    done = (folder / "log.lammps").exists() and "Loop time" in (folder / "log.lammps").read_text(errors="replace")
    if reuse and done and stamp.exists() and json.loads(stamp.read_text()) == {k: str(v) for k, v in
                                                                              variables.items()}:
        rec = folder / "run.json"
        wall = json.loads(rec.read_text()).get("wall_time", float("nan")) if rec.exists() else float("nan")
    else:
        lmp, plugin = runner.tools()
        deck = example_dir() / "in.lobovsky"
        folder.mkdir(parents=True, exist_ok=True)
        stamp.write_text(json.dumps({k: str(v) for k, v in variables.items()}))
        r = runner.run(deck, {"plugin": plugin, **variables}, folder, timeout=timeout, lmp=lmp, log="log.lammps",
                       screen="none")
        r.check(f"in.lobovsky N={N} {series['name']}")
        wall = r.wall_time
        (folder / "run.json").write_text(json.dumps({"wall_time": wall}))
    res = analyse_run(folder)
    res.update(series=series["name"], vars={k: str(v) for k, v in series["vars"].items()}, N=N, wall_time=wall,
               folder=str(folder))
    return res


def run_study(work, series_list, Ns, extra=None, timeout=None, reuse=False, log=print):
    cases = [(s, N) for s in series_list for N in Ns]
    results, t_start, known = [], time.time(), []
    for i, (s, N) in enumerate(cases):
        t0 = time.time()
        try:
            r = run_case(work, s, N, extra, timeout, reuse)
            results.append(r)
            if math.isfinite(r["wall_time"]):        # a fresh run: the cost of the ones left
                known.append((N, r["wall_time"]))
            status = (f"peak P* {r['peak']:.2f} at t* {r['t_peak']:.3f}, plateau {r['plateau']:.3f}, front "
                      f"{r['front_speed']:.3f} sqrt(gH), loop {r['loop_time']:.0f} s at {r['cpu_use']:.0f} % CPU")
        except Exception as exc:   # a failed run is reported, the study goes on
            results.append({"series": s["name"], "N": N, "failed": str(exc)[-2000:]})
            status = "FAILED: " + str(exc).splitlines()[0]
        left = cases[i + 1:]
        eta = None
        if known:
            n0, l0 = known[-1]
            eta = sum(l0 * (n / n0) ** 3 for _, n in left)   # particles N^2 x steps N
        log(f"[{i + 1}/{len(cases)}] {s['name']} N={N}: {status} ({time.time() - t0:.0f} s); {len(left)} left"
            + (f", about {eta:.0f} s to go" if eta is not None and left else "")
            + f" (elapsed {time.time() - t_start:.0f} s)")
    return results


# --- report ------------------------------------------------------------------------------------

def in_band(v, lo, hi):
    return bool(math.isfinite(v) and lo <= v <= hi)


def first_resolution_in_band(rows, key, lo, hi):
    """The smallest N from which this and every finer N of the series are in [lo, hi] (None)."""
    rows = sorted(rows, key=lambda r: r["N"])
    for k, r in enumerate(rows):
        if all(in_band(q[key], lo, hi) for q in rows[k:]):
            return r["N"]
    return None


def summarise(results, exp):
    """Per series: the smallest N from which the raw peak is in the Table 2 band, the filtered
    peak in the band scaled by the filter's factor, the plateau in the digitised curve's range
    (None: not even at the finest N), and the N at which the filtered peak and the plateau both are."""
    by = {}
    for r in results:
        if "failed" not in r:
            by.setdefault(r["series"], []).append(r)
    band, fband, prange = (exp["peak_p2_5"], exp["peak_p97_5"]), exp["peak_band_filtered"], exp["plateau_range"]
    out = {}
    for name, rows in by.items():
        rows = sorted(rows, key=lambda r: r["N"])
        out[name] = {
            "peak_in_band_from_N": first_resolution_in_band(rows, "peak", *band),
            "filtered_peak_in_band_from_N": first_resolution_in_band(rows, "peak_filtered", *fband),
            "plateau_in_range_from_N": first_resolution_in_band(rows, "plateau", *prange),
            "filtered_peak_and_plateau_at_N": [r["N"] for r in rows if in_band(r["peak_filtered"], *fband)
                                               and in_band(r["plateau"], *prange)],
            "raw_peak_and_plateau_at_N": [r["N"] for r in rows if in_band(r["peak"], *band)
                                          and in_band(r["plateau"], *prange)],
        }
    return out


def _f(v, fmt):
    return fmt.format(v) if isinstance(v, (int, float)) and math.isfinite(v) else "-"


def _yes(v, lo, hi):
    return "yes" if in_band(v, lo, hi) else "no"


def write_signals(out, results):
    """signals/SERIES-N.txt.gz: the probe record of every run (P* of the face mean, its running
    mean, the Shepard face mean, the Adami wall pressure, the kernel sum); logs/SERIES-N.log:
    the run's log.lammps."""
    d = Path(out) / "signals"
    d.mkdir(parents=True, exist_ok=True)
    (Path(out) / "logs").mkdir(exist_ok=True)
    for r in results:
        if "failed" in r:
            continue
        if r.get("folder"):
            (Path(out) / "logs" / f"{r['series']}-N{r['N']}.log").write_text(
                (Path(r["folder"]) / "log.lammps").read_text(errors="replace"))
        s, p = r["signal"], r["params"]
        P = p["rho0"] * p["g"] * p["H"]
        tu = math.sqrt(p["H"] / p["g"])
        a = np.column_stack([s["t"] / tu, s["p"] / P, s["p_filtered"] / P, s["p_shepard"] / P, s["p_wall"] / P,
                             s["wsum"]])
        np.savetxt(d / f"{r['series']}-N{r['N']}.txt.gz", a, fmt=["%.5f", "%.4f", "%.4f", "%.4f", "%.4f", "%.3f"],
                   header=f"{r['series']} N={r['N']} dx={p['dx']:.6g} h={p['h']:.6g}, sensor at x={p['xs']:.6g} "
                          f"y={p['ys']}, P* = p/(rho0 g H), rho0 g H = {P:.6g} Pa, t* = t sqrt(g/H), "
                          f"sqrt(H/g) = {tu:.6g} s\n"
                          f"t* P*_probe P*_probe_{FILTER_MS:g}ms_mean P*_shepard P*_wall_adami kernel_sum/lattice")


def martin_moyce_front(mm, taus=(1.0, 1.5, 2.0), t0=1.0, t1=2.5):
    """Martin & Moyce's n^2 = 2 front in the H variables at the times taus (linear between their
    points) and its mean speed over [t0, t1] (least squares of their points there)."""
    sel = (mm["tau"] >= t0) & (mm["tau"] <= t1)
    return [float(np.interp(t, mm["tau"], mm["xi"])) for t in taus], float(np.polyfit(mm["tau"][sel], mm["xi"][sel], 1)[0])


def report(out, results, summary, exp, args_text, mm=None):
    ok = sorted((r for r in results if "failed" not in r), key=lambda r: (r["series"], r["N"]))
    band, fband, prange = (exp["peak_p2_5"], exp["peak_p97_5"]), exp["peak_band_filtered"], exp["plateau_range"]
    tu = math.sqrt(0.3 / 9.81)
    L = ["# Dam break against a wall: sensor 1 against Lobovsky et al. 2014 (H = 300 mm)", "",
         f"Written by `{args_text}` (python/sphgrid/dambreak_pressure.py); the deck is "
         "examples/dambreak-pressure/in.lobovsky, the numbers of the experiment come from "
         "python/sphgrid/reference/lobovsky2014.json and martin_moyce1952.json. P* = p / (rho0 g H), "
         "t* = t sqrt(g/H).", "",
         "Probe: the fluid pressure at the far wall 3 mm above the bed, by kernel interpolation of the fluid "
         "particles with the hydrostatic term of Adami et al. (2012), normalised for the part of the support "
         f"the walls cut off but not for the air (wet: kernel sum >= {WET} of the start lattice's), averaged over "
         f"a sensor face of {1000 * SENSOR_D:.0f} mm, every 0.1 ms of simulated time. Raw peak: its largest value "
         f"within {PEAK_SPAN} of the arrival (first value above {ARRIVAL}); filtered peak: the same of its "
         f"{FILTER_MS:g} ms running mean. Plateau: its mean over t* in [{PLATEAU[0]}, {PLATEAU[1]}].", "",
         "Experiment: peak P* median {:.3f} ({} mbar), 2.5 to 97.5 % {:.2f} to {:.2f} (Table 2, 100 runs); the "
         "{:g} ms running mean lowers the single recorded run's peak from {:.3f} to {:.3f} (x {:.3f}), so the filtered "
         "peak is compared with the band times that: {:.2f} to {:.2f} (median {:.2f}). Impact at t* {} (digitised "
         "curve's peak) and {} (single run's peak; onset {}); the impact time scatters by 12 ms = {:.3f} in t* over "
         "the 100 runs. Plateau: the digitised curve's mean over the window {:.3f}, its range there {:.3f} to {:.3f} "
         "(the single run: {} to {} over t* 4.79 to 5.06). Front speed for t* > 1: {} sqrt(gH) (Table 1; Martin & "
         "Moyce's columns as Lobovsky reduce them: {}, {}).".format(
             exp["peak_median"], exp["peak_median_mbar"], *band, FILTER_MS, exp["single_run_peak"]["p_star"],
             exp["single_run_filtered_peak"], exp["filter_factor"], *fband, exp["peak_median_filtered"],
             exp["curve_peak"]["t_star"], exp["single_run_peak"]["t_star"], exp["single_run_onset_t"],
             exp["impact_time_scatter_s"] / tu, exp["plateau_mean"], *prange, *exp["single_run_plateau_sample"],
             exp["front_speed"], *exp["front_speed_mm"]), "",
         "| series | N = H/dx | particles | arrival t* | raw peak P* (t*) | in band | filtered peak P* (t*) | "
         "in scaled band | Shepard / Adami wall raw peak | plateau P* | in range | plateau rms | Adami wall plateau | "
         "front speed / sqrt(gH) | front within a support of the wall at t* | highest fluid (m) | steps | "
         "loop time (s) | CPU use |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in ok:
        L.append(f"| {r['series']} | {r['N']} | {r['atoms']} | {_f(r['t_arrival'], '{:.3f}')} | "
                 f"{_f(r['peak'], '{:.2f}')} ({_f(r['t_peak'], '{:.3f}')}) | {_yes(r['peak'], *band)} | "
                 f"{_f(r['peak_filtered'], '{:.2f}')} ({_f(r['t_peak_filtered'], '{:.3f}')}) | "
                 f"{_yes(r['peak_filtered'], *fband)} | {_f(r['peak_shepard'], '{:.2f}')} / "
                 f"{_f(r['peak_wall'], '{:.2f}')} | {_f(r['plateau'], '{:.3f}')} | {_yes(r['plateau'], *prange)} | "
                 f"{_f(r['plateau_rms'], '{:.3f}')} | "
                 f"{_f(r['plateau_wall'], '{:.3f}')} | {_f(r['front_speed'], '{:.3f}')} | "
                 f"{_f(r['t_front_at_wall'], '{:.3f}')} | {_f(r['ytop_max'], '{:.3f}')} | {r['steps']} | "
                 f"{_f(r['loop_time'], '{:.0f}')} | {_f(r['cpu_use'], '{:.0f}')} % |")
    for r in results:
        if "failed" in r:
            L.append(f"| {r['series']} | {r['N']} | FAILED: {r['failed'].strip().splitlines()[-1][:160]} |")
    L += ["", "Resolution at which the peak and the plateau fall within the experiment's spread "
          "(the smallest N from which every finer N run is inside; 'none': not even at the finest):", ""]
    for name, q in summary.items():
        L.append(f"- {name}: raw peak from N = {q['peak_in_band_from_N'] or 'none'}, filtered peak from "
                 f"N = {q['filtered_peak_in_band_from_N'] or 'none'}, plateau from "
                 f"N = {q['plateau_in_range_from_N'] or 'none'}; filtered peak and plateau both inside at N = "
                 f"{', '.join(map(str, q['filtered_peak_and_plateau_at_N'])) or 'none'}, raw peak and plateau at "
                 f"N = {', '.join(map(str, q['raw_peak_and_plateau_at_N'])) or 'none'}.")
    L += ["", "Arrival at the sensor against the experiment's onset (t* {}): ".format(exp["single_run_onset_t"]) +
          ", ".join(f"{r['series']} N = {r['N']} {r['t_arrival'] - exp['single_run_onset_t']:+.3f} "
                    f"({1000 * (r['t_arrival'] - exp['single_run_onset_t']) * tu:+.0f} ms)" for r in ok) + ".",
          "", "Surge front, (x_front - a)/H at t* = 1, 1.5, 2 (a = 0.6 m):", "",
          "| series | N | t* = 1 | 1.5 | 2 |", "|---|---|---|---|---|"]
    for r in ok:
        L.append(f"| {r['series']} | {r['N']} | " + " | ".join(f"{v:.3f}" for v in r["front_xi"]) + " |")
    if mm is not None:
        xi_mm, v_mm = martin_moyce_front(mm)
        L.append("| Martin & Moyce 1952, n^2 = 2 (a = 2.25 in), (Z - 1)/2 at T/2 | | " +
                 " | ".join(f"{v:.3f}" for v in xi_mm) + " |")
        L += ["", f"Martin & Moyce's n^2 = 2 front has a mean speed of {v_mm:.3f} sqrt(gH) over t* in [1, 2.5] "
              "(least squares of their points there); their column is twice as high as it is wide, this one half as "
              "high, so the early collapse differs and only the speed is compared (Lobovsky's Table 1 reduces "
              f"Martin & Moyce's columns to {exp['front_speed_mm'][0]} and {exp['front_speed_mm'][1]})."]
    L += ["", "![pressure](pressure.png)", "", "![impact](pressure_impact.png)", "", "![front](front.png)", ""]
    (Path(out) / "dambreak_pressure.md").write_text("\n".join(L))
    slim = [{k: v for k, v in r.items() if k not in ("signal", "front")} for r in results]
    doc = {"experiment": {k: v for k, v in exp.items() if k not in ("curve_t", "curve_p")},
           "plateau_window_tstar": PLATEAU, "arrival_level": ARRIVAL, "peak_span": PEAK_SPAN,
           "filter_ms": FILTER_MS, "sensor_diameter_m": SENSOR_D, "wet_fraction": WET, "wmin_shepard": WMIN,
           "runs": slim, "summary": summary, "command": args_text}
    (Path(out) / "dambreak_pressure.json").write_text(json.dumps(doc, indent=1, default=float))


def plots(out, results, exp, mm):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in results if "failed" not in r]
    series = list(dict.fromkeys(r["series"] for r in ok))
    Ns = sorted({r["N"] for r in ok})
    colours = dict(zip(Ns, plt.cm.viridis(np.linspace(0.0, 0.85, max(len(Ns), 1)))))

    def panel(ax, name, xlim):
        ax.plot(exp["curve_t"], exp["curve_p"], "k-", lw=1.6, label="Lobovsky 2014, sensor 1 (digitised curve)")
        ax.plot(exp["single_run_key_t"], exp["single_run_key_p"], "r-", lw=1.2, label="single run (its recorded values)")
        ax.errorbar([exp["single_run_peak"]["t_star"] + 0.01], [exp["peak_median"]],
                    yerr=[[exp["peak_median"] - exp["peak_p2_5"]], [exp["peak_p97_5"] - exp["peak_median"]]],
                    fmt="s", color="r", ms=5, capsize=4, label="Table 2 peak: median, 2.5-97.5 %")
        ax.errorbar([exp["single_run_peak"]["t_star"] + 0.03], [exp["peak_median_filtered"]],
                    yerr=[[exp["peak_median_filtered"] - exp["peak_band_filtered"][0]],
                          [exp["peak_band_filtered"][1] - exp["peak_median_filtered"]]],
                    fmt="D", color="m", ms=4, capsize=4, label=f"the same x {exp['filter_factor']:.2f} "
                                                                f"(for the {FILTER_MS:g} ms mean)")
        ax.axvspan(*PLATEAU, color="0.92", zorder=0)
        ax.hlines(exp["plateau_range"], *PLATEAU, colors="0.5", linestyles=":", lw=1)
        for r in sorted((r for r in ok if r["series"] == name), key=lambda r: r["N"]):
            p = r["params"]
            tu, P = math.sqrt(p["H"] / p["g"]), p["rho0"] * p["g"] * p["H"]
            c = colours[r["N"]]
            ax.plot(r["signal"]["t"] / tu, r["signal"]["p"] / P, color=c, lw=0.5, alpha=0.45)
            ax.plot(r["signal"]["t"] / tu, r["signal"]["p_filtered"] / P, color=c, lw=1.5,
                    label=f"N = {r['N']}: raw (thin) peak {r['peak']:.2f}, {FILTER_MS:g} ms mean (thick) peak "
                          f"{r['peak_filtered']:.2f}, plateau {r['plateau']:.3f}")
        ax.set_xlim(*xlim)
        ax.set_ylabel("P* = p / (rho0 g H)")
        v = next((r["vars"] for r in ok if r["series"] == name), {})
        what = "no density diffusion" if not v.get("diffusion") else f"density diffusion {v['diffusion']}"
        extra = ", ".join(f"{k} {x}" for k, x in v.items() if k != "diffusion")
        ax.set_title(f"sensor 1 (3 mm above the bed), {name}: {what}" + (f" ({extra})" if extra else ""),
                     fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")

    raw_top = max([6.0] + [r["peak"] for r in ok if math.isfinite(r["peak"])])
    for fname, xlim, top in (("pressure.png", (0.0, 6.5), min(raw_top * 1.05, 8.0)),
                             ("pressure_impact.png", (2.3, 3.3), min(raw_top * 1.05, 16.0))):
        fig, axes = plt.subplots(len(series), 1, figsize=(11, 3.9 * len(series)), sharex=True, squeeze=False)
        for ax, name in zip(axes[:, 0], series):
            panel(ax, name, xlim)
            ax.set_ylim(-2.0, top)
        axes[-1, 0].set_xlabel("t* = t sqrt(g/H)")
        fig.tight_layout()
        fig.savefig(Path(out) / fname, dpi=100)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 5))
    ax.plot(mm["tau"], mm["xi"], "ko", label="Martin & Moyce 1952, n^2 = 2 (Z - 1)/2 against T/2")
    tt = np.linspace(0, 3, 10)
    ax.plot(tt, 2 * tt, "k:", lw=1, label="Ritter: 2 sqrt(gH)")
    for name, ls in zip(series, ("-", "--", "-.", ":")):
        for r in sorted((r for r in ok if r["series"] == name), key=lambda r: r["N"]):
            p = r["params"]
            ax.plot(r["front"]["tstar"], (r["front"]["x"] - p["Lcol"]) / p["H"], ls, color=colours[r["N"]], lw=1,
                    label=f"{name} N = {r['N']}: {r['front_speed']:.2f} sqrt(gH)")
    p = ok[0]["params"] if ok else {"L": 1.61, "Lcol": 0.6, "H": 0.3}
    ax.axhline((p["L"] - p["Lcol"]) / p["H"], color="0.5", lw=1)
    ax.text(0.05, (p["L"] - p["Lcol"]) / p["H"] + 0.05, "far wall", fontsize=8)
    ax.errorbar([exp["single_run_onset_t"]], [(p["L"] - p["Lcol"]) / p["H"]],
                xerr=[[0.5 * exp["impact_time_scatter_s"] / math.sqrt(p["H"] / 9.81)]], fmt="r^", capsize=3,
                label="Lobovsky: impact on the wall (single run's onset, +- half the 12 ms scatter)")
    # Lobovsky's mean speed, drawn through the runs' mean position at t* = 1
    xi1 = np.mean([r["front_xi"][0] for r in ok]) if ok else 1.0
    ax.plot([1.0, 2.6], [xi1, xi1 + 1.6 * exp["front_speed"]], "r--", lw=1.2,
            label=f"Lobovsky Table 1 speed {exp['front_speed']} sqrt(gH) (from the runs' mean at t* = 1)")
    ax.set_xlim(0, 3.0)
    ax.set_ylim(0, 4.0)
    ax.set_xlabel("t* = t sqrt(g/H)")
    ax.set_ylabel("(x_front - a) / H")
    ax.set_title("Surge front over the dry bed (a = 0.6 m column length)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(Path(out) / "front.png", dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--N", type=int, nargs="+", default=[40, 60, 80], help="resolutions (particles across H)")
    ap.add_argument("--series", nargs="+", default=["none", "antuono"],
                    help=f"series: {', '.join(SERIES)} or NAME:K=V,K=V")
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a deck variable for every run (repeatable), e.g. --var tend 6")
    ap.add_argument("--out", default=None, help="report folder (default examples/dambreak-pressure/report)")
    ap.add_argument("--work", default=None, help="run folders (default examples/dambreak-pressure/output)")
    ap.add_argument("--reuse", action="store_true", help="analyse finished runs with the same variables again")
    ap.add_argument("--timeout", type=float, default=1800.0, help="time bound of one run (s)")
    a = ap.parse_args(argv)
    out = Path(a.out) if a.out else example_dir() / "report"
    work = Path(a.work) if a.work else example_dir() / "output"
    out.mkdir(parents=True, exist_ok=True)
    series = parse_series(a.series)
    exp, mm = lobovsky(), martin_moyce()
    print(f"sphgrid-dambreak-pressure: series {', '.join(s['name'] for s in series)}, N {a.N}, runs in {work}, "
          f"report in {out}", flush=True)
    results = run_study(work, series, a.N, dict(a.var), a.timeout, a.reuse, log=lambda s: print(s, flush=True))
    summary = summarise(results, exp)
    args_text = "sphgrid-dambreak-pressure " + " ".join(argv if argv is not None else sys.argv[1:])
    write_signals(out, results)
    plots(out, results, exp, mm)
    report(out, results, summary, exp, args_text, mm)
    print((out / "dambreak_pressure.md").read_text())
    return 0 if all("failed" not in r for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
