"""The lid-driven cavity (examples/cavity) against Ghia, Ghia & Shin (1982).

Runs examples/cavity/in.cavity (or the LAMMPS SPH package's in.cavity.sph on
the same scene with --engine sph, or reads a finished run with --from) and
compares the steady flow with the multigrid solution of U. Ghia, K. N. Ghia,
C. T. Shin, J. Comput. Phys. 48 (1982) 387: u on the vertical centreline
x = L/2 (their Table I) and v on the horizontal centreline y = L/2 (Table II).

- The SPH velocity at each tabulated point is the Shepard average
  sum_j v_j W_j / sum_j W_j of the fluid particles, with Wendland C2 and
  h = 1.5 dx whatever the run's kernel (the same instrument for both
  engines), averaged over the dumps of the last ``tavg`` L/U.
- The end points of the tables (the walls: u = 1 at the lid, 0 elsewhere)
  are the boundary conditions, not results: they are left out of the errors.
- Errors in units of U: RMS and largest over the u and the v points, each and
  together; the smallest u on the vertical centreline (on 201 points) against
  the table's.
- Steady state: the window's mean centreline samples against those of the
  window before it (drift) and the single dumps about the window's mean
  (noise), and the change of the fluid's mean kinetic energy from the window
  before (README, "Steady state"; steady_verdict).
- Voids and clusters: the nearest-neighbour distance of the fluid particles
  of the last dump, smallest and largest, in units of dx.

Writes cavity.json, cavity.md and cavity_profiles.png, cavity_snapshot.png.

    sphgrid-cavity --out examples/cavity/output                  # Re 100, N 50
    sphgrid-cavity --var Re 400 --var N 100 --var tend 40 --out out400
    sphgrid-cavity --engine sph --out examples/cavity/output-sph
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
from .particles import largest_gap, nearest_distances, read_dumps, shepard

DECKS = {"sphgrid": "in.cavity", "sph": "in.cavity.sph"}
# the interpolation of the SPH velocity at the reference points (the same for both engines)
INTERP_KERNEL = "wendland/c2"
INTERP_HDX = 1.5
# steady (steady_verdict): the window's mean within this RMS of the previous window's (units of U),
# or within twice the difference the dumps' noise alone gives; the mean kinetic energy within KE_DRIFT
STEADY_RMS = 0.005
KE_DRIFT = 0.01


def reference_path():
    return Path(__file__).resolve().parent / "reference" / "ghia1982.json"


# --- Ghia et al.'s tables ---------------------------------------------------------------------
#
# The loader reads python/sphgrid/reference/ghia1982.json. The layout it expects (and the one it
# was tested with, python/tests/test_cavity.py): a JSON object with one entry per table,
#
#   {"u_vertical_centreline":   {"y": [1.0, 0.9766, ...], "Re": {"100": [1.0, 0.84123, ...], ...}},
#    "v_horizontal_centreline": {"x": [1.0, 0.9688, ...], "Re": {"100": [0.0, -0.05906, ...], ...}},
#    ... other keys (source, notes) ignored}
#
# and, as the file may be written otherwise, the variants: the Reynolds numbers as keys of the
# table itself ("100", "Re100", "Re=100", "re_100") rather than under "Re"; the tables under a
# "tables" object; table names that say "u"/"vertical"/"table1"/"I" and "v"/"horizontal"/
# "table2"/"II"; a table given as a list of rows ({"y": 1.0, "Re100": 1.0, ...}). Coordinates and
# velocities are in units of L and U.

def _re_key(key):
    """The Reynolds number a key names ("100", "Re100", "Re=100", "re_100", "Re 100"), else None."""
    m = re.fullmatch(r"\s*(?:re\s*[=_ ]?\s*)?(\d+(?:\.\d*)?)\s*", str(key), flags=re.I)
    return int(round(float(m.group(1)))) if m else None


def _table(obj, coord):
    """One table -> (coordinate array, {Re: array}), sorted by the coordinate."""
    if isinstance(obj, list):                                  # rows
        rows = obj
        obj = {}
        for r in rows:
            for k, v in r.items():
                obj.setdefault(k, []).append(v)
    keys = {k.lower(): k for k in obj}
    ck = keys.get(coord) or keys.get(coord + "/l") or keys.get(coord + "_over_l")
    if ck is None:
        raise ValueError(f"reference table without its coordinate '{coord}': keys {sorted(obj)}")
    series = {}
    nested = next((obj[k] for k in obj if k.lower() in ("re", "reynolds", "values", "u", "v")
                   and isinstance(obj[k], dict)), None)
    for src in ([nested] if nested is not None else []) + [obj]:
        for k, v in src.items():
            re_ = _re_key(k)
            if re_ is not None and isinstance(v, list):
                series.setdefault(re_, np.asarray(v, float))
    if not series:
        raise ValueError(f"reference table without Reynolds-number columns: keys {sorted(obj)}")
    c = np.asarray(obj[ck], float)
    order = np.argsort(c)
    for re_, v in series.items():
        if len(v) != len(c):
            raise ValueError(f"reference table: Re {re_} has {len(v)} values for {len(c)} points")
    return c[order], {re_: v[order] for re_, v in series.items()}


def _which(name):
    n = name.lower().replace("-", "_").replace(" ", "_")
    if re.search(r"(^|_)(u|vertical|table_?1|table_?i)($|_)", n) or n.startswith("u_"):
        return "u"
    if re.search(r"(^|_)(v|horizontal|table_?2|table_?ii)($|_)", n) or n.startswith("v_"):
        return "v"
    return None


def load_ghia(path=None):
    """Ghia et al.'s Tables I and II: {"u": (y, {Re: u}), "v": (x, {Re: v})}, each coordinate
    ascending, in units of L and U (layouts: the comment above)."""
    data = json.loads(Path(path or reference_path()).read_text())
    if isinstance(data.get("tables"), dict):
        data = data["tables"]
    out = {}
    for name, obj in data.items():
        if not isinstance(obj, (dict, list)):
            continue
        kind = _which(name)
        if kind is None or kind in out:
            continue
        out[kind] = _table(obj, "y" if kind == "u" else "x")
    if set(out) != {"u", "v"}:
        raise ValueError(f"{path or reference_path()}: found the tables {sorted(out)} of u and v only")
    return out


# --- the comparison ---------------------------------------------------------------------------

def centreline_samples(snap, yu, xv, L, h, fluid_type=1):
    """u at (L/2, yu) and v at (xv, L/2) (coordinates in units of L), in the box's units, by the
    Shepard average of the fluid particles of one snapshot."""
    sel = inside(snap, L, fluid_type)
    xp = np.column_stack([snap["x"][sel], snap["y"][sel]])
    pu = np.column_stack([np.full(len(yu), 0.5 * L), np.asarray(yu) * L])
    pv = np.column_stack([np.asarray(xv) * L, np.full(len(xv), 0.5 * L)])
    u, _ = shepard(pu, xp, snap["vx"][sel], h, INTERP_KERNEL)
    v, _ = shepard(pv, xp, snap["vy"][sel], h, INTERP_KERNEL)
    return u, v


def inside(snap, L, fluid_type=1):
    """The fluid particles of a snapshot inside the cavity, 0 <= x, y <= L (fluid that leaked
    into a wall is not part of the flow)."""
    fl = snap["type"] == fluid_type if "type" in snap else np.ones(len(snap["x"]), bool)
    return fl & (snap["x"] >= 0.0) & (snap["x"] <= L) & (snap["y"] >= 0.0) & (snap["y"] <= L)


def error_stats(sph, ref, interior):
    d = (np.asarray(sph) - np.asarray(ref))[interior]
    return {"rms": float(np.sqrt(np.mean(d ** 2))), "max": float(np.max(np.abs(d))), "points": int(d.size)}


def interior_mask(coord):
    """The reference points off the walls (the tables' end points are the boundary values)."""
    c = np.asarray(coord)
    return (c > 1e-9) & (c < 1.0 - 1e-9)


def steady_verdict(drift, noise, n, ke):
    """Steady when the window's mean moved from the window before by no more than STEADY_RMS or
    than twice what the noise of n dumps per window alone gives (noise sqrt(2 / n)), and the mean
    kinetic energy by less than KE_DRIFT."""
    allowed = None if noise is None else max(STEADY_RMS, 2.0 * noise * math.sqrt(2.0 / n))
    ok = drift is not None and allowed is not None and drift <= allowed
    if ke is not None and ke.get("E_drift") is not None:
        ok = ok and abs(ke["E_drift"]) <= KE_DRIFT
    return {"drift_rms": drift, "noise_rms": noise, "allowed": allowed, "ke": ke, "steady": bool(ok)}


def read_ke(path):
    """t U/L and E_kin / (rho0 U^2 L^2 / 2) of the deck's ${prefix}.ke file."""
    a = np.loadtxt(path, comments="#", ndmin=2)
    return a[:, 1], a[:, 2]


def analyse(log_text, dump_path, reference=None, tavg=5.0, ke_path=None):
    """The comparison of one run with Ghia et al. at its Reynolds number (see the module doc)."""
    p = logs.printed_values(log_text, "cavity-params:")
    N, Re, L, U, dx = int(p["N"]), int(round(p["Re"])), p["L"], p["U"], p["dx"]
    ref = reference if reference is not None else load_ghia()
    yu, uref_all = ref["u"]
    xv, vref_all = ref["v"]
    if Re not in uref_all or Re not in vref_all:
        raise ValueError(f"Ghia et al.'s tables have Re {sorted(uref_all)}, not {Re}")
    uref, vref = uref_all[Re], vref_all[Re]
    snaps = [s for s in read_dumps(dump_path)]
    if not snaps:
        raise ValueError(f"{dump_path}: no snapshot")
    tunit = L / U
    times = np.array([s.get("time", np.nan) for s in snaps]) / tunit
    t_end = times[-1]
    # the dumps fall on the first step at or after each multiple of dumpdt: half an interval of slack
    slack = 0.5 * float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    window = [k for k in range(len(snaps)) if times[k] >= t_end - tavg - slack] or [len(snaps) - 1]
    h = INTERP_HDX * dx
    yline = np.linspace(0.5 * dx, L - 0.5 * dx, 201) / L
    us, vs, lines = [], [], []
    for k in window:
        u, v = centreline_samples(snaps[k], yu, xv, L, h)
        ul, _ = centreline_samples(snaps[k], yline, [], L, h)
        us.append(u / U)
        vs.append(v / U)
        lines.append(ul / U)
    us, vs, lines = np.array(us), np.array(vs), np.array(lines)
    u_mean, v_mean, line_mean = us.mean(axis=0), vs.mean(axis=0), lines.mean(axis=0)
    iu, iv = interior_mask(yu), interior_mask(xv)
    eu, ev = error_stats(u_mean, uref, iu), error_stats(v_mean, vref, iv)
    both = np.concatenate([(u_mean - uref)[iu], (v_mean - vref)[iv]])
    eu_last = error_stats(us[-1], uref, iu)
    ev_last = error_stats(vs[-1], vref, iv)
    both_last = np.concatenate([(us[-1] - uref)[iu], (vs[-1] - vref)[iv]])
    # steady: the window's mean against the mean of the window before it (drift), and the single
    # dumps about the window's mean (noise)
    samples = np.concatenate([us[:, iu], vs[:, iv]], axis=1)
    noise = float(np.sqrt(np.mean((samples - samples.mean(axis=0)) ** 2, axis=1)).max()) if len(window) > 1 else None
    before = [k for k in range(len(snaps)) if t_end - 2 * tavg - slack <= times[k] < times[window[0]] - 1e-9]
    drift = None
    if before:
        prev = []
        for k in before:
            u, v = centreline_samples(snaps[k], yu, xv, L, h)
            prev.append(np.concatenate([u[iu], v[iv]]) / U)
        drift = float(np.sqrt(np.mean((samples.mean(axis=0) - np.mean(prev, axis=0)) ** 2)))
    ke = None
    if ke_path is not None and Path(ke_path).exists():
        tk, ek = read_ke(ke_path)
        sel = tk >= tk[-1] - tavg - 1e-9
        prev = (tk >= tk[-1] - 2 * tavg - 1e-9) & ~sel
        ke = {"E_end": float(ek[-1]), "E_mean": float(ek[sel].mean()),
              "E_spread": float((ek[sel].max() - ek[sel].min()) / max(ek[sel].mean(), 1e-300)),
              "E_drift": (float(ek[sel].mean() / ek[prev].mean() - 1.0) if prev.any() else None)}
    last = snaps[-1]
    fluid = last["type"] == 1 if "type" in last else np.ones(len(last["x"]), bool)
    sel = inside(last, L)
    xl = np.column_stack([last["x"][sel], last["y"][sel]])
    nn = nearest_distances(xl) / dx
    gap, where = largest_gap(xl, (0.0, 0.0), (L, L), 0.25 * dx)
    kmin = int(np.argmin(line_mean))
    return {
        "N": N, "Re": Re, "L": L, "U": U, "dx": dx, "params": p,
        "t_end": float(t_end), "window": [float(times[window[0]]), float(t_end)], "dumps_averaged": len(window),
        "interp": {"kernel": INTERP_KERNEL, "h_over_dx": INTERP_HDX},
        "u": {"y": yu.tolist(), "sph": u_mean.tolist(), "ghia": uref.tolist(), "sph_last": us[-1].tolist()},
        "v": {"x": xv.tolist(), "sph": v_mean.tolist(), "ghia": vref.tolist(), "sph_last": vs[-1].tolist()},
        "u_error": eu, "v_error": ev,
        "error": {"rms": float(np.sqrt(np.mean(both ** 2))), "max": float(np.max(np.abs(both))), "points": int(both.size)},
        "error_last_dump": {"rms": float(np.sqrt(np.mean(both_last ** 2))), "max": float(np.max(np.abs(both_last))),
                            "u": eu_last, "v": ev_last},
        "u_min": {"sph": float(line_mean[kmin]), "y": float(yline[kmin]),
                  "ghia": float(uref.min()), "ghia_y": float(yu[int(np.argmin(uref))])},
        "line": {"y": yline.tolist(), "u": line_mean.tolist()},
        "steady": steady_verdict(drift, noise, len(window), ke),
        "spacing": {"nn_min": float(nn.min()), "nn_max": float(nn.max()),
                    "nn_p01": float(np.percentile(nn, 1)), "nn_p99": float(np.percentile(nn, 99)),
                    "over_1p5": int((nn > 1.5).sum()), "under_0p5": int((nn < 0.5).sum()),
                    "particles": int(sel.sum()), "outside": int(fluid.sum() - sel.sum()),
                    "expected": N * N, "gap": gap / dx, "gap_at": [float(where[0] / L), float(where[1] / L)]},
    }


def plots(out, result, dump_path=None, prefix="cavity"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    a1.plot(result["line"]["u"], result["line"]["y"], "-", lw=1.2, label="SPH (Shepard, averaged)")
    a1.plot(result["u"]["ghia"], result["u"]["y"], "ko", ms=4, mfc="none", label="Ghia et al. 1982")
    a1.set_xlabel("u / U on x = L/2")
    a1.set_ylabel("y / L")
    a1.legend(fontsize=8)
    xs = np.linspace(0.0, 1.0, 101)
    a2.plot(result["v"]["x"], result["v"]["sph"], "s", ms=3, label="SPH at the table's points")
    a2.plot(result["v"]["x"], result["v"]["ghia"], "ko", ms=4, mfc="none", label="Ghia et al. 1982")
    a2.set_xlabel("x / L")
    a2.set_ylabel("v / U on y = L/2")
    a2.set_xlim(xs[0], xs[-1])
    a2.legend(fontsize=8)
    fig.suptitle(f"Lid-driven cavity, Re = {result['Re']}, N = {result['N']}: RMS error "
                 f"{result['error']['rms']:.4f} U, max {result['error']['max']:.4f} U", fontsize=10)
    fig.tight_layout()
    fig.savefig(Path(out) / f"{prefix}_profiles.png", dpi=110)
    plt.close(fig)
    if dump_path and Path(dump_path).exists():
        s = read_dumps(dump_path)[-1]
        sel = s["type"] == 1 if "type" in s else np.ones(len(s["x"]), bool)
        fig, ax = plt.subplots(figsize=(5.4, 5))
        sp = np.hypot(s["vx"][sel], s["vy"][sel])
        sc = ax.scatter(s["x"][sel], s["y"][sel], c=sp, s=2.0, cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(f"t = {s.get('time', float('nan')):.4g}: |v| of the fluid particles", fontsize=9)
        fig.colorbar(sc, ax=ax, fraction=0.046)
        fig.tight_layout()
        fig.savefig(Path(out) / f"{prefix}_snapshot.png", dpi=120)
        plt.close(fig)


def run_info(log_text, wall):
    """Steps, particles, loop time and CPU use of the run's log."""
    loops = logs.loop_times(log_text)
    m = re.findall(r"([0-9.]+)% CPU use with", log_text)
    return {"steps": loops[-1]["steps"] if loops else None, "atoms": loops[-1]["atoms"] if loops else None,
            "loop_time": loops[-1]["loop_time"] if loops else None, "ranks": loops[-1]["ranks"] if loops else None,
            "cpu_use_percent": float(m[-1]) if m else None, "wall_time": wall}


def report(out, result, info, engine, prefix="cavity"):
    e, s = result["error"], result["spacing"]
    st = result["steady"]
    ke = st["ke"] or {}
    name = "this package (pair sphgrid)" if engine == "sphgrid" else "LAMMPS's SPH package (pair sph/taitwater/morris)"
    pr = result["params"]
    lines = [f"# Lid-driven cavity, Re = {result['Re']}, N = {result['N']}: {name}", "",
             f"Against Ghia, Ghia & Shin (1982), Tables I and II; {result['u_error']['points']} u and "
             f"{result['v_error']['points']} v points off the walls. The SPH velocity is the Shepard average "
             f"(Wendland C2, h = {INTERP_HDX} dx) of the fluid particles, averaged over the "
             f"{result['dumps_averaged']} dumps of t U/L = {result['window'][0]:.2f} to {result['window'][1]:.2f}.",
             "", f"Deck parameters: {' '.join(f'{k}={v}' for k, v in pr.items())}.", "",
             "| quantity | value |", "|---|---|",
             f"| RMS error, u and v (U) | {e['rms']:.4f} |",
             f"| largest error, u and v (U) | {e['max']:.4f} |",
             f"| u on x = L/2: RMS / max (U) | {result['u_error']['rms']:.4f} / {result['u_error']['max']:.4f} |",
             f"| v on y = L/2: RMS / max (U) | {result['v_error']['rms']:.4f} / {result['v_error']['max']:.4f} |",
             f"| the last dump alone: RMS / max (U) | {result['error_last_dump']['rms']:.4f} / "
             f"{result['error_last_dump']['max']:.4f} |",
             f"| min u on x = L/2 (U) | {result['u_min']['sph']:.4f} at y = {result['u_min']['y']:.3f} L "
             f"(table: {result['u_min']['ghia']:.4f} at {result['u_min']['ghia_y']:.4f} L) |",
             "| steady: the window's mean against the window before it, RMS over the points (U) | "
             + (f"{st['drift_rms']:.4f} (allowed {st['allowed']:.4f}: {'steady' if st['steady'] else 'NOT steady'})"
                if st["drift_rms"] is not None else "no earlier window") + " |",
             "| noise: largest RMS departure of one dump from the window's mean (U) | "
             + (f"{st['noise_rms']:.4f}" if st["noise_rms"] is not None else "one dump only") + " |",
             "| kinetic energy E/(rho0 U^2 L^2/2): window mean, spread, change from the window before | "
             + (f"{ke['E_mean']:.5f}, {100 * ke['E_spread']:.2f} %, "
                + (f"{100 * ke['E_drift']:+.2f} %" if ke["E_drift"] is not None else "-") if ke else "-") + " |",
             f"| nearest-neighbour distance of the fluid, min / max (dx) | {s['nn_min']:.3f} / {s['nn_max']:.3f} "
             f"(1st / 99th percentile {s['nn_p01']:.3f} / {s['nn_p99']:.3f}; {s['over_1p5']} particles above 1.5 dx, "
             f"{s['under_0p5']} below 0.5 dx, of {s['particles']}) |",
             f"| fluid particles outside the cavity (leaked into a wall) or lost | {s['outside']} outside, "
             f"{s['expected'] - s['outside'] - s['particles']} lost, of {s['expected']} |",
             f"| largest empty circle in the cavity (dx; 0.71 on the start lattice) | {s['gap']:.3f} at "
             f"({s['gap_at'][0]:.3f}, {s['gap_at'][1]:.3f}) L |",
             f"| steps, particles | {info.get('steps')}, {info.get('atoms')} |",
             f"| loop time (s), ranks, CPU use | {info.get('loop_time')}, {info.get('ranks')}, "
             f"{info.get('cpu_use_percent')} % |", "",
             "| y / L | u Ghia | u SPH | | x / L | v Ghia | v SPH |", "|---|---|---|---|---|---|---|"]
    for k in range(max(len(result["u"]["y"]), len(result["v"]["x"]))):
        a = (f"{result['u']['y'][k]:.4f} | {result['u']['ghia'][k]:+.5f} | {result['u']['sph'][k]:+.5f}"
             if k < len(result["u"]["y"]) else " | | ")
        b = (f"{result['v']['x'][k]:.4f} | {result['v']['ghia'][k]:+.5f} | {result['v']['sph'][k]:+.5f}"
             if k < len(result["v"]["x"]) else " | | ")
        lines.append(f"| {a} | | {b} |")
    lines += ["", f"![profiles]({prefix}_profiles.png)", "", f"![snapshot]({prefix}_snapshot.png)", ""]
    Path(out, f"{prefix}.md").write_text("\n".join(lines))
    Path(out, f"{prefix}.json").write_text(json.dumps(dict(result, run=info, engine=engine), indent=1))


# the cases of --study: the optional terms of issue #17 (the deck's variables); fourtakas needs a
# body acceleration, which the cavity has not (without accel it is molteni)
CASES = {
    "off": {},
    "molteni": {"diffusion": "molteni", "delta": 0.1},
    "antuono": {"diffusion": "antuono", "delta": 0.1},
    "sun": {"shifting": "sun", "A": 1.0},
    "antuono+sun": {"diffusion": "antuono", "delta": 0.1, "shifting": "sun", "A": 1.0},
    "transport": {"transport": 1.0},
    "antuono+transport": {"diffusion": "antuono", "delta": 0.1, "transport": 1.0},
}
UNKNOWN_KEYWORD = re.compile(r"Unknown pair_style sphgrid keyword '([^']+)'")


def run_case(out, variables, engine="sphgrid", np_=1, timeout=3600):
    """Run a deck in out: (log text, wall time, None), or the reason it failed in place of None."""
    prefix = "cavity" if engine == "sphgrid" else "cavity_sph"
    lmp, plugin = runner.tools(plugin=engine == "sphgrid")
    deck = runner.repo_root() / "examples" / "cavity" / DECKS[engine]
    variables = {**({"plugin": plugin} if engine == "sphgrid" else {}), "prefix": prefix, **variables}
    t0 = time.time()
    r = runner.run(deck, variables, out, timeout=timeout, lmp=lmp, log=f"{prefix}.log", screen="none", np_=np_)
    wall = time.time() - t0
    text = r.log or r.output
    if r.rc != 0 or r.timed_out:
        m = UNKNOWN_KEYWORD.search(text)
        why = (f"not in this build of the plugin (Unknown pair_style sphgrid keyword '{m.group(1)}')" if m else
               "timed out" if r.timed_out else (logs.messages(text, "ERROR") or [f"exit {r.rc}"])[0])
        return text, wall, why
    return text, wall, None


def analyse_folder(out, src, engine="sphgrid", tavg=5.0, reference=None, wall=None):
    prefix = "cavity" if engine == "sphgrid" else "cavity_sph"
    log_text = (Path(src) / f"{prefix}.log").read_text()
    result = analyse(log_text, Path(src) / f"{prefix}.dump", reference, tavg, Path(src) / f"{prefix}.ke")
    info = run_info(log_text, wall)
    plots(out, result, Path(src) / f"{prefix}.dump", prefix)
    report(out, result, info, engine, prefix)
    return result, info


def study_rows(result, info):
    e, st, sp = result["error"], result["steady"], result["spacing"]
    return [("RMS / max error (U)", f"{e['rms']:.4f} / {e['max']:.4f}"),
            ("u RMS / max, v RMS / max (U)", f"{result['u_error']['rms']:.4f} / {result['u_error']['max']:.4f}, "
             f"{result['v_error']['rms']:.4f} / {result['v_error']['max']:.4f}"),
            ("min u on x = L/2 (U)", f"{result['u_min']['sph']:.4f} (table {result['u_min']['ghia']:.4f})"),
            ("steady (drift / allowed, U)", ("steady" if st["steady"] else "NOT steady") +
             (f" ({st['drift_rms']:.4f} / {st['allowed']:.4f})" if st["drift_rms"] is not None else "")),
            ("noise of one dump (U)", f"{st['noise_rms']:.4f}" if st["noise_rms"] is not None else "-"),
            ("nearest neighbour min / max (dx)", f"{sp['nn_min']:.3f} / {sp['nn_max']:.3f}"),
            ("largest empty circle (dx)", f"{sp['gap']:.3f}"),
            ("fluid outside the cavity / lost", f"{sp['outside']} / {sp['expected'] - sp['outside'] - sp['particles']}"),
            ("loop time (s), CPU use", f"{info.get('loop_time')}, {info.get('cpu_use_percent')} %")]


def study(out, base_vars, np_, timeout, tavg, reference=None, cases=None, log=print):
    rows = []
    for name in cases or CASES:
        folder = Path(out) / name
        log(f"sphgrid-cavity: case {name} in {folder} ...")
        text, wall, why = run_case(folder, {**base_vars, **CASES[name]}, "sphgrid", np_, timeout)
        if why:
            log(f"  {name}: {why}")
            rows.append({"case": name, "variables": CASES[name], "failed": why})
            continue
        result, info = analyse_folder(folder, folder, "sphgrid", tavg, reference, wall)
        rows.append({"case": name, "variables": CASES[name], "summary": study_rows(result, info)})
    lines = ["# Lid-driven cavity: the optional terms of issue #17", "",
             f"Base variables: {base_vars or 'the deck defaults'}; each case's report in its folder.", ""]
    names = [a for a, _ in next((r["summary"] for r in rows if "summary" in r), [])]
    lines += ["| quantity | " + " | ".join(r["case"] for r in rows) + " |", "|---|" + "---|" * len(rows)]
    for i, n in enumerate(names):
        lines.append(f"| {n} | " + " | ".join(r["summary"][i][1] if "summary" in r else "-" for r in rows) + " |")
    failed = [r for r in rows if "failed" in r]
    if failed:
        lines += [""] + [f"- {r['case']}: {r['failed'][:300]}" for r in failed]
    (Path(out) / "study.md").write_text("\n".join(lines) + "\n")
    (Path(out) / "study.json").write_text(json.dumps(rows, indent=1))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="cavity-output", help="folder for the run and the report")
    ap.add_argument("--from", dest="source", help="a folder holding a finished run (cavity.log, cavity.dump, cavity.ke)")
    ap.add_argument("--engine", choices=sorted(DECKS), default="sphgrid",
                    help="sphgrid: in.cavity; sph: in.cavity.sph (LAMMPS's SPH package)")
    ap.add_argument("--study", action="store_true", help="run the cases " + ", ".join(CASES) + " in sub-folders")
    ap.add_argument("--cases", nargs="+", choices=list(CASES), help="with --study: these cases only")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                    help="a deck variable (repeatable), e.g. --var Re 400")
    ap.add_argument("--tavg", type=float, default=5.0, help="average the dumps of the last TAVG L/U (default 5)")
    ap.add_argument("--reference", help="Ghia et al.'s tables (default: sphgrid/reference/ghia1982.json)")
    ap.add_argument("--timeout", type=float, default=3600)
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    ref = load_ghia(a.reference) if a.reference else None
    prefix = "cavity" if a.engine == "sphgrid" else "cavity_sph"
    if a.study:
        study(out, dict(a.var), a.np, a.timeout, a.tavg, ref, a.cases)
        print((out / "study.md").read_text())
        return 0
    wall = None
    src = Path(a.source) if a.source else out
    if not a.source:
        print(f"sphgrid-cavity: running {DECKS[a.engine]} on {a.np} rank(s) in {out} ...", flush=True)
        text, wall, why = run_case(out, dict(a.var), a.engine, a.np, a.timeout)
        if why:
            print(text[-3000:], file=sys.stderr)
            print(f"sphgrid-cavity: {why}", file=sys.stderr)
            return 1
    analyse_folder(out, src, a.engine, a.tavg, ref, wall)
    print((out / f"{prefix}.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
