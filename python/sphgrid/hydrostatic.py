"""Water at rest in a tank (examples/hydrostatic): the hydrostatic pressure
and how far the particles drift.

Runs examples/hydrostatic/in.hydrostatic (or reads a finished run with
--from; --study runs the optional terms of issue #17 one after the other) and
measures, from the dumps of the fluid and the deck's .ke file:

- the pressure against the exact hydrostatic pressure of the discrete column,
  the weight of the water above each particle (below), in units of rho0 g H:
  RMS, largest and mean error over the particles deeper than the kernel's
  support below the surface, p_exact / (rho0 g) > kappa h (within it the
  kernel is cut off by the surface), over the row next to the floor (the
  start's bottom row), and over all particles; per row of the start; at the
  last dump and with each particle's error averaged over the last ``tavg``
  sqrt(H/g) (the deck's window dump, every ``windt``: the column's acoustic
  oscillation averages out). The old reference rho0 g (H - y) is kept as a
  second, labelled figure;
- the kinetic energy over the potential energy rho0 g W H^2 / 2 of the layer:
  sqrt of it is the RMS speed over sqrt(g H); at the end, the largest over
  the last window and over the run;
- the displacement of each particle from its start, mean and largest, in
  units of dx (along x with the minimum image when the layer is periodic);
- the free-surface height: the mean of y + dx/2 over the particles of the top
  row of the start, and the highest particle + dx/2, against H and against
  the height H_c of the compressed column.

The exact hydrostatic pressure of the discrete system
------------------------------------------------------

Take the water above a horizontal line y = const, across the whole layer. At
rest nothing accelerates, so the forces on it balance: its weight, g times
its mass, is carried by what acts across the line. A fluid at rest has no
shear stress, so the side walls carry none of it (in SPH: a pair across a
vertical line pushes along the line joining the two, and at rest the pairs
above and below its midpoint cancel), and what acts across the line is the
pressure. So, per unit width,

    p_exact(y) = g mu(y),   mu(y) = the mass above y per unit width
                                  = int_y^surface rho dy'.

For the particles, mu at a particle i is the mass of the particles above it
plus half its own, each particle's mass spread over a cell of height dx
centred on it:

    mu_i = (1/W) sum_j m_j F((y_j - y_i) / dx),   F(u) = min(max(u + 1/2, 0), 1),

W the width of the fluid (a periodic layer: the period; a tank: the width
between the walls), the sum over the fluid particles. On the rows of a
lattice (any row spacing of at least dx/2) it is exact: the rows above count
fully, i's own row half, the rows below not at all. ``--strip S`` takes mu per
column instead, the sum weighted by a hat window of half-width S dx in x
(normalised over the fluid's width): the same for a layer at rest, noisier.

In this deck every particle has the mass m = rho0 dx^2 of its cell of the
start lattice, so on the start mu_i = rho0 (H - y0_i) exactly: p_exact is
rho0 g s_i with s_i = H - y0_i the particle's *mass coordinate*, the depth
of uncompressed water above it. That does not change when the column
compresses or the surface moves: the mass above a particle stays while the
particles keep their rows (mu is evaluated at the current positions, so a
particle that changes rows gets the weight of its new place). The old
reference rho0 g (H - y) with the current y differs from it by
rho0 g (y0 - y), the amount the particle has sunk; where the free surface is
(the top row + dx/2 = H) does not enter.

What the old reference got wrong is therefore only the sinking, and with
*density continuity* the water need not sink: the deck gives each particle
the density of the Tait law at p_exact, rho_i = rho0 (1 + rho0 g s_i / B)^(1/gamma),
which is the compressed density, while the positions stay on the square
lattice (``start lattice``). The positions and the densities then disagree:
the particles' volumes m / rho_i are smaller than the dx^2 they fill, by
rho0 / rho_i. SPH's pressure force, sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2)
grad_i W_ij, on a lattice of spacing dx is (m / dx^2) grad(p / rho^2) =
rho0 grad(p / rho^2), so the column is at rest when

    p_i = p_exact,i (rho_i / rho_n,i)^2 / (1 - eps),

rho_n = m / (the area per particle) the number density (rho0 on the start
lattice) and eps the lattice error of the kernel's gradient moment,
sum_j (y_j - y_i) dW_ij/dy_j V_j = 1 - eps (for Wendland C2 on a square
lattice eps = 0.0026 at h = 1.5 dx, 0.0023 g of downward acceleration
measured at the start, and 0.0008 at the deck's default h = 2 dx). With continuity density rho and rho_n change by the same
divergence, so rho / rho_n keeps its start value rho_start / rho0: with the
lattice start the pressure settles at p_exact (1 + 2 g s / c0^2 + eps), i.e.
2 (g H / c0^2) (s/H)^2 + eps (s/H) of rho0 g H above p_exact: 2.2 % at the
floor, +0.85 % on average over the deep particles at c0 = 10 sqrt(g H) and
H/dx = 40 (measured: +2.2 to 2.4 % and +0.87 to 0.90 %), at any resolution
and any alpha. With ``start compressed`` (the deck's default) every row,
fluid and walls, is lowered to the vertical spacing dx rho0 / rho of its
density, y(s) = int_s^H rho0 / rho(s') ds' (the exact hydrostatic state of
the compressible column, its top at H_c = y(0) = H - g H^2 / (2 c0^2) + ...,
:func:`column_height`), so that rho_n = rho: the offset is then eps (s/H)
only, 0.26 % at the floor at h = 1.5 dx and 0.08 % at h = 2 dx
(examples/hydrostatic/README.md, "The start").
"""

import argparse
import json
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from . import logs, runner
from .particles import read_dumps, support

# the cases of --study: the optional terms of issue #17 (the deck's variables)
CASES = {
    "off": {},
    "fourtakas": {"diffusion": "fourtakas", "delta": 0.1},
    "antuono": {"diffusion": "antuono", "delta": 0.1},
    "molteni": {"diffusion": "molteni", "delta": 0.1},
    "sun": {"shifting": "sun", "A": 1.0},
    "fourtakas-sun4": {"diffusion": "fourtakas", "delta": 0.1, "shifting": "sun", "A": 4.0},
}
STUDY = ("off", "fourtakas", "antuono", "molteni", "fourtakas-sun4")     # --study without --cases
UNKNOWN_KEYWORD = re.compile(r"Unknown pair_style sphgrid keyword '([^']+)'")


def read_ke(path):
    """The deck's ${prefix}.ke file: dict of arrays t (s), tH (t / sqrt(H/g)), Ek (E_kin over
    rho0 g W H^2 / 2), vmax (over sqrt(g H)), dmean, dmax (over dx), ytop (over H)."""
    a = np.loadtxt(path, comments="#", ndmin=2)
    return dict(zip(("t", "tH", "Ek", "vmax", "dmean", "dmax", "ytop"), a.T))


def _ramp_sums(a, m, y):
    """sum_j m_j max(a_j - y, 0) at each y (sorted a, suffix sums: n log n)."""
    order = np.argsort(a)
    a, m = a[order], m[order]
    s0 = np.concatenate([np.cumsum(m[::-1])[::-1], [0.0]])
    s1 = np.concatenate([np.cumsum((m * a)[::-1])[::-1], [0.0]])
    k = np.searchsorted(a, y, side="right")
    return s1[k] - y * s0[k]


def weight_pressure(y, mass, width, dx, g, x=None, strip=None, periodic=False, chunk=2_000_000):
    """The exact hydrostatic pressure at each particle: g times the mass above it per unit
    width, each particle's mass spread over a cell of height dx centred on it (the module's
    docstring derives it): p_i = (g / width) sum_j m_j F((y_j - y_i) / dx),
    F(u) = min(max(u + 1/2, 0), 1). mass: a number or one per particle. With strip (in dx) the
    mass per width of the column around x_i: the sum weighted by the hat window
    max(1 - |x_j - x_i| / w, 0) / w, w = strip dx, normalised by its sum over the columns of
    the start lattice, x = (c + 1/2) dx in 0 < x < width, times dx (periodic: the minimum
    image; exact on the lattice, also where a side wall cuts the window)."""
    y = np.asarray(y, float)
    m = np.broadcast_to(np.asarray(mass, float), y.shape).astype(float)
    if strip is None:
        mu = (_ramp_sums(y + 0.5 * dx, m, y) - _ramp_sums(y - 0.5 * dx, m, y)) / dx / width
        return g * mu
    x = np.asarray(x, float)
    w = strip * dx
    cols = (np.arange(int(round(width / dx))) + 0.5) * dx

    def hat(xa, xb):
        d = xa[None, :] - xb[:, None]
        if periodic:
            d -= width * np.round(d / width)
        return np.maximum(1.0 - np.abs(d) / w, 0.0) / w

    out = np.empty(y.size)
    step = max(1, chunk // max(y.size, 1))
    for s in range(0, y.size, step):
        i = slice(s, min(s + step, y.size))
        f = np.clip((y[None, :] - y[i, None]) / dx + 0.5, 0.0, 1.0)
        out[i] = g * (hat(x, x[i]) * f) @ m / (dx * hat(cols, x[i]).sum(axis=1))
    return out


def pressure_errors(y, p, H, rho0, g, depth_min, ref=None, depth=None):
    """(p - ref) / (rho0 g H) per particle, ref the reference pressure of each particle
    (default the old rho0 g (H - y)); RMS, largest and mean over the particles with
    depth > depth_min ("deep"; depth default H - y) and over all.
    Returns (errors, {"deep": .., "all": ..})."""
    y, p = np.asarray(y, float), np.asarray(p, float)
    ref = rho0 * g * (H - y) if ref is None else np.asarray(ref, float)
    depth = H - y if depth is None else np.asarray(depth, float)
    e = (p - ref) / (rho0 * g * H)
    return e, {"deep": _stats(e[depth > depth_min]), "all": _stats(e)}


def _stats(d):
    d = np.asarray(d, float)
    return {"rms": float(np.sqrt(np.mean(d ** 2))) if d.size else None,
            "max": float(np.max(np.abs(d))) if d.size else None,
            "mean": float(np.mean(d)) if d.size else None, "particles": int(d.size)}


def column_height(H, g, rho0, B, gamma):
    """The height of the water of uncompressed depth H at rest under the Tait law (the
    compressed column of the deck's start compressed): int_0^H rho0 / rho(s) ds,
    rho(s) = rho0 (1 + rho0 g s / B)^(1/gamma)."""
    a, k = rho0 * g / B, 1.0 - 1.0 / gamma
    return ((1.0 + a * H) ** k - 1.0) / (a * k)


def displacements(x0, y0, x, y, W=None):
    """|r - r0| of each particle; with W the period along x (minimum image)."""
    dxv = np.asarray(x, float) - np.asarray(x0, float)
    if W:
        dxv -= W * np.round(dxv / W)
    return np.hypot(dxv, np.asarray(y, float) - np.asarray(y0, float))


def top_row(y0, dx):
    """The particles of the top row of the start (within a quarter spacing of the highest)."""
    y0 = np.asarray(y0, float)
    return y0 > y0.max() - 0.25 * dx


def bottom_row(y0, dx):
    """The particles of the row next to the floor at the start (within a quarter spacing of
    the lowest)."""
    y0 = np.asarray(y0, float)
    return y0 < y0.min() + 0.25 * dx


def analyse(log_text, dump_path, ke_path=None, tavg=5.0, win_path=None, strip=None):
    p = logs.printed_values(log_text, "hydrostatic-params:")
    H, g, rho0, dx, h = p["H"], p["g"], p["rho0"], p["dx"], p["h"]
    W = p["W"]
    mass = p.get("mass", rho0 * dx * dx)           # the deck's mass (older logs: rho0 dx^2)
    periodic = str(p.get("periodic")) == "yes"
    kappa = support(str(p.get("kernel", "wendland/c2")))
    tunit = math.sqrt(H / g)
    snaps = read_dumps(dump_path)
    if len(snaps) < 2:
        raise ValueError(f"{dump_path}: {len(snaps)} snapshot(s); the start and at least one more are needed")
    s0, last = snaps[0], snaps[-1]
    if not np.array_equal(s0["id"], last["id"]):
        raise ValueError("the last dump has other particles than the first (particles lost?)")
    depth_min = kappa * h
    bottom = bottom_row(s0["y"], dx)

    def errors(s):
        """(error against p_exact, against rho0 g (H - y), depth s_i = p_exact / (rho0 g))."""
        pw = weight_pressure(s["y"], mass, W, dx, g, s.get("x"), strip, periodic)
        depth = pw / (rho0 * g)
        e_w, st_w = pressure_errors(s["y"], s["d_p"], H, rho0, g, depth_min, ref=pw, depth=depth)
        e_o, st_o = pressure_errors(s["y"], s["d_p"], H, rho0, g, depth_min, depth=depth)
        return e_w, e_o, depth, st_w, st_o

    e_w, e_o, depth_last, p_last, p_last_old = errors(last)
    p_last["floor"] = _stats(e_w[bottom])
    p_last_old["floor"] = _stats(e_o[bottom])
    times = np.array([s.get("time", np.nan) for s in snaps]) / tunit
    win = read_dumps(win_path) if win_path is not None and Path(win_path).exists() else []
    win = [s for s in win if np.array_equal(s["id"], s0["id"])]
    if len(win) >= 2:
        source, samples = "snapshots of the window dump", win
    else:
        slack = 0.5 * float(np.median(np.diff(times)))
        source = "dumps"
        samples = [snaps[k] for k in range(1, len(snaps)) if times[k] >= times[-1] - tavg - slack]
    wtimes = [s.get("time", np.nan) / tunit for s in samples]
    ew, eo, dd = zip(*[errors(s)[:3] for s in samples])
    ew, eo, dd = np.mean(ew, axis=0), np.mean(eo, axis=0), np.mean(dd, axis=0)
    deep = dd > depth_min
    p_avg = {"deep": _stats(ew[deep]), "all": _stats(ew), "floor": _stats(ew[bottom])}
    p_avg_old = {"deep": _stats(eo[deep]), "all": _stats(eo), "floor": _stats(eo[bottom])}
    # where the error sits: the window's mean error per row of the start, from the floor up
    # (the rows of the start by their heights: those of the compressed start are closer than dx)
    rows = np.unique(np.round(s0["y"] / dx, 4), return_inverse=True)[1].ravel()
    nrow = int(rows.max()) + 1
    row_profile = [{"row": int(k), "depth": float(np.mean(dd[rows == k]) / H),
                    "mean": float(np.mean(ew[rows == k])), "sd": float(np.std(ew[rows == k])),
                    "mean_old": float(np.mean(eo[rows == k]))} for k in range(nrow) if np.any(rows == k)]
    disp = displacements(s0["x"], s0["y"], last["x"], last["y"], W if periodic else None) / dx
    top = top_row(s0["y"], dx)
    surface = [(float(times[k]), float((np.mean(snaps[k]["y"][top]) + 0.5 * dx) / H)) for k in range(len(snaps))]
    Hc = column_height(H, g, rho0, p["B"], p["gamma"]) if "B" in p and "gamma" in p else None
    ke = None
    if ke_path is not None and Path(ke_path).exists():
        k = read_ke(ke_path)
        sel = k["tH"] >= k["tH"][-1] - tavg - 1e-9
        ke = {"Ek_end": float(k["Ek"][-1]), "Ek_max": float(k["Ek"].max()),
              "Ek_max_at": float(k["tH"][int(np.argmax(k["Ek"]))]),
              "Ek_window_max": float(k["Ek"][sel].max()), "Ek_window_mean": float(k["Ek"][sel].mean()),
              "vrms_end": float(math.sqrt(max(k["Ek"][-1], 0.0))),
              "vmax_end": float(k["vmax"][-1]), "vmax_max": float(k["vmax"].max()),
              "ytop_end": float(k["ytop"][-1]), "ytop_max": float(k["ytop"].max()), "ytop_min": float(k["ytop"].min())}
    return {
        "params": p, "H": H, "W": W, "dx": dx, "h": h, "mass": mass, "periodic": periodic, "strip": strip,
        "start": str(p.get("start", "lattice")), "t_end": float(times[-1]),
        "window": [float(wtimes[0]), float(wtimes[-1])], "dumps_averaged": len(samples), "window_source": source,
        "depth_min": depth_min, "depth_min_over_H": depth_min / H,
        "pressure_last": p_last, "pressure_avg": p_avg,
        "pressure_last_old": p_last_old, "pressure_avg_old": p_avg_old, "row_profile": row_profile,
        "displacement": {"mean": float(disp.mean()), "max": float(disp.max()),
                         "p99": float(np.percentile(disp, 99)), "particles": int(disp.size)},
        "surface": {"mean_top_row_end": surface[-1][1], "history": surface,
                    "change_dx": (surface[-1][1] - surface[0][1]) * H / dx,
                    "column_height": Hc / H if Hc is not None else None},
        "ke": ke,
        "profile": {"y": last["y"].tolist(), "p": last["d_p"].tolist(),
                    "y_avg": np.mean([s["y"] for s in samples], axis=0).tolist(), "e_avg": ew.tolist(),
                    "e_avg_old": eo.tolist()},
    }


def run_info(log_text, wall):
    """Steps and loop time summed over the deck's runs (to the window, the window)."""
    loops = logs.loop_times(log_text)
    m = re.findall(r"([0-9.]+)% CPU use with", log_text)
    return {"steps": sum(l["steps"] for l in loops) if loops else None,
            "atoms": loops[-1]["atoms"] if loops else None,
            "loop_time": round(sum(l["loop_time"] for l in loops), 3) if loops else None,
            "ranks": loops[-1]["ranks"] if loops else None,
            "cpu_use_percent": float(m[-1]) if m else None, "wall_time": wall}


def plots(out, result, ke_path=None, prefix="hydrostatic"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p = result["params"]
    H, rho0, g = result["H"], p["rho0"], p["g"]
    y, pr = np.array(result["profile"]["y"]), np.array(result["profile"]["p"])
    pw = weight_pressure(y, result["mass"], result["W"], result["dx"], g)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    a1.plot(pr / (rho0 * g * H), y / H, ".", ms=1.5, label="SPH particles (last dump)")
    o = np.argsort(y)
    a1.plot(pw[o] / (rho0 * g * H), y[o] / H, "k-", lw=1, label="p_exact = g (mass above) / W")
    a1.axhline(1.0 - result["depth_min_over_H"], color="0.6", lw=0.8, ls="--", label="one support below H")
    a1.set_xlabel("p / (rho0 g H)")
    a1.set_ylabel("y / H")
    a1.legend(fontsize=8)
    ya = np.array(result["profile"]["y_avg"])
    a2.plot(result["profile"]["e_avg_old"], ya / H, ".", ms=1.0, color="0.7", label="against rho0 g (H - y)")
    a2.plot(result["profile"]["e_avg"], ya / H, ".", ms=1.5, label="against p_exact")
    a2.axvline(0.0, color="k", lw=0.8)
    a2.set_xlabel(f"pressure error / (rho0 g H), averaged over {result['dumps_averaged']} dumps")
    a2.set_ylabel("y / H")
    a2.legend(fontsize=8)
    fig.suptitle(f"Hydrostatic tank, H/dx = {p['N']:.0f}, start {result['start']}, "
                 f"t = {result['t_end']:.1f} sqrt(H/g)", fontsize=10)
    fig.tight_layout()
    fig.savefig(Path(out) / f"{prefix}_pressure.png", dpi=110)
    plt.close(fig)
    if ke_path and Path(ke_path).exists():
        k = read_ke(ke_path)
        fig, (b1, b2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
        b1.semilogy(k["tH"][1:], np.maximum(k["Ek"][1:], 1e-30))
        b1.set_ylabel("E_kin / (rho0 g W H^2 / 2)")
        b2.plot(k["tH"], k["dmean"], label="mean |dr| / dx")
        b2.plot(k["tH"], k["dmax"], label="max |dr| / dx")
        b2.set_xlabel("t / sqrt(H/g)")
        b2.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(Path(out) / f"{prefix}_history.png", dpi=110)
        plt.close(fig)


def _fmt(v, f="{:.3e}"):
    return "-" if v is None else f.format(v)


def _rmm(s):
    return f"{_fmt(s['rms'])} / {_fmt(s['max'])} / {_fmt(s['mean'], '{:+.3e}')}"


def summary_rows(result):
    """The quantities of the report: (name, value) pairs."""
    pl, pa, d, k = result["pressure_last"], result["pressure_avg"], result["displacement"], result["ke"] or {}
    plo, pao = result["pressure_last_old"], result["pressure_avg_old"]
    dm = f"{result['depth_min_over_H']:.3f} H"
    hc = result["surface"].get("column_height")
    return [
        (f"pressure error against p_exact (the weight above), deeper than the support ({dm}), last dump: "
         f"RMS / max / mean (rho0 g H)", f"{_rmm(pl['deep'])} ({pl['deep']['particles']} particles)"),
        (f"pressure error against p_exact, deeper than the support, averaged over the window "
         f"({result['dumps_averaged']} dumps): RMS / max / mean", _rmm(pa["deep"])),
        ("pressure error against p_exact, the row next to the floor: window RMS / max / mean; last dump mean",
         f"{_rmm(pa['floor'])}; {_fmt(pl['floor']['mean'], '{:+.3e}')}"),
        ("pressure error against p_exact, all particles, last dump: RMS / max",
         f"{_fmt(pl['all']['rms'])} / {_fmt(pl['all']['max'])}"),
        ("old reference rho0 g (H - y), deeper than the support: last dump RMS / max / mean; window RMS / max / mean",
         f"{_rmm(plo['deep'])}; {_rmm(pao['deep'])}"),
        ("old reference rho0 g (H - y), the row next to the floor: window mean", _fmt(pao["floor"]["mean"], "{:+.3e}")),
        ("kinetic energy / (rho0 g W H^2 / 2): end / largest over the window / over the run (at t)",
         f"{_fmt(k.get('Ek_end'))} / {_fmt(k.get('Ek_window_max'))} / {_fmt(k.get('Ek_max'))} "
         f"(t = {_fmt(k.get('Ek_max_at'), '{:.2f}')} sqrt(H/g))"),
        ("RMS speed at the end / largest speed at the end (sqrt(g H))",
         f"{_fmt(k.get('vrms_end'))} / {_fmt(k.get('vmax_end'))}"),
        ("displacement from the start: mean / 99th percentile / max (dx)",
         f"{d['mean']:.4f} / {d['p99']:.4f} / {d['max']:.4f}"),
        ("free surface: mean of the start's top row + dx/2, at the end (H); change (dx); compressed column H_c (H)",
         f"{result['surface']['mean_top_row_end']:.6f}; {result['surface']['change_dx']:+.4f}; "
         f"{_fmt(hc, '{:.6f}')}"),
        ("highest particle + dx/2: end / range over the run (H)",
         f"{_fmt(k.get('ytop_end'), '{:.5f}')} / {_fmt(k.get('ytop_min'), '{:.5f}')} to "
         f"{_fmt(k.get('ytop_max'), '{:.5f}')}"),
    ]


def report(out, result, info, prefix="hydrostatic"):
    p = result["params"]
    ref = "the whole width" if result.get("strip") is None else f"a hat window of half-width {result['strip']} dx"
    lines = ["# Hydrostatic tank", "",
             f"H = {result['H']} m, W = {result['W']} m ({'periodic along x' if result['periodic'] else 'a tank'}), "
             f"H/dx = {p['N']:.0f}, start {result['start']}, to t = {result['t_end']:.2f} sqrt(H/g); averages over the "
             f"{result['dumps_averaged']} {result['window_source']} of t = {result['window'][0]:.2f} to "
             f"{result['window'][1]:.2f} sqrt(H/g). p_exact = g (mass above per unit width), over {ref}.",
             "", f"Deck parameters: {' '.join(f'{k}={v}' for k, v in p.items())}.", "",
             "| quantity | value |", "|---|---|"]
    lines += [f"| {a} | {b} |" for a, b in summary_rows(result)]
    lines += [f"| steps, particles | {info.get('steps')}, {info.get('atoms')} |",
              f"| loop time (s), ranks, CPU use | {info.get('loop_time')}, {info.get('ranks')}, "
              f"{info.get('cpu_use_percent')} % |", "",
              "Window-averaged error against p_exact per row of the start (row 0 next to the floor; "
              "depth = p_exact / (rho0 g H)):", "",
              "| row | depth (H) | mean | SD in the row | mean, old reference |", "|---|---|---|---|---|"]
    prof = result["row_profile"]
    pick = sorted(set(list(range(min(4, len(prof)))) + list(range(0, len(prof), max(1, len(prof) // 10)))
                      + list(range(max(0, len(prof) - 5), len(prof)))))
    lines += [f"| {prof[i]['row']} | {prof[i]['depth']:.4f} | {prof[i]['mean']:+.4f} | {prof[i]['sd']:.4f} | "
              f"{prof[i]['mean_old']:+.4f} |" for i in pick]
    lines += ["", f"![pressure]({prefix}_pressure.png)", "", f"![history]({prefix}_history.png)", ""]
    Path(out, f"{prefix}.md").write_text("\n".join(lines))
    slim = {k: v for k, v in result.items() if k != "profile"}
    Path(out, f"{prefix}.json").write_text(json.dumps(dict(slim, run=info), indent=1))


def run_case(out, variables, np_=1, timeout=3600, prefix="hydrostatic"):
    """Run the deck in out; (log text, wall time, None) or (log text, wall, the reason it did not run)."""
    lmp, plugin = runner.tools()
    deck = runner.repo_root() / "examples" / "hydrostatic" / "in.hydrostatic"
    t0 = time.time()
    r = runner.run(deck, {"plugin": plugin, "prefix": prefix, **variables}, out, timeout=timeout, lmp=lmp,
                   log=f"{prefix}.log", screen="none", np_=np_)
    wall = time.time() - t0
    text = r.log or r.output
    if r.rc != 0 or r.timed_out:
        m = UNKNOWN_KEYWORD.search(text)
        why = (f"not in this build of the plugin (Unknown pair_style sphgrid keyword '{m.group(1)}')" if m else
               "timed out" if r.timed_out else (logs.messages(text, "ERROR") or [f"exit {r.rc}"])[0])
        return text, wall, why
    return text, wall, None


def analyse_folder(out, src, tavg, wall=None, prefix="hydrostatic", strip=None):
    log_text = (src / f"{prefix}.log").read_text()
    result = analyse(log_text, src / f"{prefix}.dump", src / f"{prefix}.ke", tavg, src / f"{prefix}.win.dump", strip)
    info = run_info(log_text, wall)
    plots(out, result, src / f"{prefix}.ke", prefix)
    report(out, result, info, prefix)
    return result, info


def study(out, base_vars, np_, timeout, tavg, cases=None, log=print, strip=None):
    rows = []
    for name in cases or STUDY:
        folder = out / name
        log(f"sphgrid-hydrostatic: case {name} in {folder} ...")
        text, wall, why = run_case(folder, {"tavg": tavg, **base_vars, **CASES[name]}, np_, timeout)
        if why:
            log(f"  {name}: {why}")
            rows.append({"case": name, "variables": CASES[name], "failed": why})
            continue
        result, info = analyse_folder(folder, folder, tavg, wall, strip=strip)
        rows.append({"case": name, "variables": CASES[name], "summary": summary_rows(result), "run": info,
                     "pressure_avg": result["pressure_avg"], "pressure_last": result["pressure_last"],
                     "pressure_avg_old": result["pressure_avg_old"], "displacement": result["displacement"],
                     "ke": result["ke"], "surface": {k: v for k, v in result["surface"].items() if k != "history"},
                     "row_profile": result["row_profile"]})
    write_study(out, rows, base_vars)
    return rows


def write_study(out, rows, base_vars, name="study"):
    """study.md (one column per case) and study.json of the rows of :func:`study` (also of rows
    merged from several studies)."""
    lines = ["# Hydrostatic tank: the optional terms of issue #17", "",
             f"Base variables: {base_vars or 'the deck defaults'}; each case's report in its folder.", ""]
    names = [a for a, _ in next((r["summary"] for r in rows if "summary" in r), [])]
    lines += ["| quantity | " + " | ".join(r["case"] for r in rows) + " |", "|---|" + "---|" * len(rows)]
    for i, n in enumerate(names):
        lines.append(f"| {n} | " + " | ".join(r["summary"][i][1] if "summary" in r else "-" for r in rows) + " |")
    lines.append("| loop time (s), CPU use | " + " | ".join(
        f"{r['run']['loop_time']}, {r['run']['cpu_use_percent']} %" if "run" in r else "-" for r in rows) + " |")
    failed = [r for r in rows if "failed" in r]
    if failed:
        lines += [""] + [f"- {r['case']}: {r['failed'][:300]}" for r in failed]
    (Path(out) / f"{name}.md").write_text("\n".join(lines) + "\n")
    (Path(out) / f"{name}.json").write_text(json.dumps(rows, indent=1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="hydrostatic-output", help="folder for the run(s) and the report")
    ap.add_argument("--from", dest="source", help="a folder holding a finished run (hydrostatic.log, .dump, .ke)")
    ap.add_argument("--study", action="store_true", help="run the cases " + ", ".join(STUDY) + " in sub-folders")
    ap.add_argument("--cases", nargs="+", choices=sorted(CASES), help="with --study: these cases (also: sun)")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a deck variable (repeatable), e.g. --var N 20")
    ap.add_argument("--tavg", type=float, default=5.0, help="average over the last TAVG sqrt(H/g) (default 5)")
    ap.add_argument("--strip", type=float, default=None,
                    help="p_exact per column, over a hat window of half-width STRIP dx (default: the whole width)")
    ap.add_argument("--timeout", type=float, default=3600)
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.study:
        study(out, dict(a.var), a.np, a.timeout, a.tavg, a.cases, strip=a.strip)
        print((out / "study.md").read_text())
        return 0
    wall = None
    src = Path(a.source) if a.source else out
    if not a.source:
        print(f"sphgrid-hydrostatic: running in.hydrostatic on {a.np} rank(s) in {out} ...", flush=True)
        text, wall, why = run_case(out, {"tavg": a.tavg, **dict(a.var)}, a.np, a.timeout)
        if why:
            print(text[-3000:], file=sys.stderr)
            print(f"sphgrid-hydrostatic: {why}", file=sys.stderr)
            return 1
    analyse_folder(out, src, a.tavg, wall, strip=a.strip)
    print((out / "hydrostatic.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
