"""The figure of every performance target of bench/, read from the committed
results in bench/results/*.json (so the summary can only quote measured data),
and the machine and build each figure came from (the provenance a benchmark
records: common.provenance(); "not recorded" for results written before it).

    .venv/bin/python bench/summary.py

Writes bench/results/summary.md.
"""

import json

import common


def load(name):
    p = common.RESULTS / f"{name}.json"
    return json.loads(p.read_text()) if p.exists() else None


NOT_RECORDED = "not recorded"


def machine(src):
    """Which machine and build a result came from: CPU model, vector ISA, commit."""
    p = load(src).get("provenance")
    if not p:
        return NOT_RECORDED
    commit = (p.get("commit") or "?")[:7] + (" + changes" if p.get("uncommitted_changes") else "")
    return f"{p.get('cpu_model') or '?'}, {p.get('cores') or '?'} cores, {p.get('isa') or '?'}, {commit}"


def this_tree(result):
    """The labels of the builds of this tree a comparison ran: not those of another commit that
    it ran beside them (--baseline, marked "baseline" in its provenance)."""
    b = (result.get("provenance") or {}).get("builds") or {}
    return lambda label: not (isinstance(b.get(label), dict) and b[label].get("baseline"))


def per_build(result):
    """The loop speed-ups over the SPH package of each build a comparison ran (bench/speed.py,
    bench/channel.py: rows[...]["ours"]), and those of the CPU time where recorded; "" for
    results with one build."""
    rows = result["rows"]
    if not rows or "ours" not in rows[0]:
        return ""
    parts = []
    for label in filter(this_tree(result), rows[0]["ours"]):
        got = [r["ours"][label] for r in rows if isinstance(r["ours"].get(label), dict)]
        if not got:
            parts.append(f"{label} not available")
            continue
        lo, hi = min(o["ratio_loop"] for o in got), max(o["ratio_loop"] for o in got)
        cpu = [o["ratio_cpu"] for o in got if "ratio_cpu" in o]
        parts.append(f"{label} {lo:.2f}x to {hi:.2f}x" +
                     (f" (CPU time {min(cpu):.2f}x to {max(cpu):.2f}x)" if len(cpu) == len(got) else ""))
    return " (native build; per build, loop time: " + ", ".join(parts) + ")"


def slowest_build(result):
    """The smallest loop speed-up over the SPH package of any build the comparison ran, with
    that build's name (issue #18: the target holds on every vector ISA); the native rows' own
    ratio for results with one build."""
    rows = result["rows"]
    if not rows or "ours" not in rows[0]:
        return min(r["ratio_loop"] for r in rows), "native"
    mine = this_tree(result)
    got = [(o["ratio_loop"], label) for r in rows for label, o in r["ours"].items()
           if isinstance(o, dict) and mine(label)]
    return min(got)


def builds(sources):
    """One line per distinct build of the sources that recorded one: compiler and flags."""
    seen = {}
    for src in sources:
        p = (load(src) or {}).get("provenance")
        if not p:
            continue
        ran = {k: b for k, b in (p.get("builds") or {}).items() if isinstance(b, dict)}
        if not ran:
            seen.setdefault((p.get("compiler"), p.get("compiler_flags")), []).append(src)
        for k, b in ran.items():
            seen.setdefault((b.get("compiler"), b.get("compiler_flags")), []).append(f"{src} ({k})")
    return [f"- {', '.join(s)}: {c or 'compiler not recorded'}, `{f or 'flags not recorded'}`"
            for (c, f), s in seen.items()]


def main():
    lines = ["# Performance targets and measured figures", "",
             "bench/summary.py, from bench/results/*.json (dates per file). Machine: the CPU model, its cores, "
             "the vector ISA the plugin was built for and the commit, as the benchmark recorded them "
             f"({NOT_RECORDED}: a result written before benchmarks recorded them).", "",
             "| target | measured | met | source | machine |", "|---|---|---|---|---|"]
    sources = []

    def row(target, measured, met, src):
        sources.append(src)
        lines.append(f"| {target} | {measured} | {'yes' if met else 'no'} | {src} ({load(src)['date']}) | "
                     f"{machine(src)} |")

    g = load("grid")
    if g:
        r = min(g["rows"], key=lambda r: abs(r["atoms"] - 5e4))
        row("grid against brute force >= 60x near N = 5e4 (search every step)",
            f"{r['speedup_paper']:.0f}x at N = {r['atoms']}", r["speedup_paper"] >= 60, "grid")
    for dim in (2, 3):
        s = load(f"scaling_{dim}d")
        if s:
            row(f"O(N) in {dim}D: log-log slope <= 1.05", f"{s['slope']:.3f} ({s['rows'][0]['atoms']} to "
                f"{s['rows'][-1]['atoms']} particles)", s["slope"] <= 1.05, f"scaling_{dim}d")
    # issue #18: at least 2x with every build (AVX2 and AVX-512), in bulk and in the channel
    for name, label in (("speed_vs_sph", "periodic 2D"), ("speed_vs_sph_3d", "periodic 3D"),
                        ("channel_vs_sph", "2D channel with walls, Adami against frozen walls"),
                        ("channel_vs_sph_3d", "3D channel with walls, Adami against frozen walls")):
        s = load(name)
        if s:
            ratios = [r["ratio_loop"] for r in s["rows"]]
            worst, which = slowest_build(s)
            row(f"at least 2x faster than the SPH package per step with every build ({label})",
                f"{min(ratios):.2f}x to {max(ratios):.2f}x{per_build(s)}; slowest: {which} {worst:.2f}x",
                worst >= 2.0, name)
    s = load("speed_vs_rheo")
    if s:
        per = [r["ratio_per_particle_step"] for r in s["rows"]]
        same = [r["ratio_same_time"] for r in s["rows"]]
        sources.append("speed_vs_rheo")
        lines.append(f"| against RHEO: report the ratio | {min(per):.1f}x to {max(per):.1f}x per particle-step, "
                     f"{min(same):.0f}x to {max(same):.0f}x to the same simulated time | - | speed_vs_rheo | "
                     f"{machine('speed_vs_rheo')} |")
    t, f = load("throughput"), load("floor")
    if t:
        bound = f" (this loop's machine limit {f['bound_pairs_per_s']:.3g}, bench/floor.py)" if f else ""
        fl = t["row"].get("pairs_per_s_force_loop")
        # the target names the force loop; the Pair time holds both passes (rate and forces)
        best = fl if fl else t["row"]["pairs_per_s"]
        what = (f"force loop {fl:.3g}, Pair time (both passes) {t['row']['pairs_per_s']:.3g}" if fl
                else f"{t['row']['pairs_per_s']:.3g}")
        row("pair throughput >= 2e8 pairs/s per core in 3D", f"{what}{bound}", best >= 2e8, "throughput")
    m = load("mpi")
    if m:
        r = min(m["rows"], key=lambda r: abs(r["atoms"] - 2e5))
        extra = (f"; the machine's own 2-core efficiency {100 * r['machine_efficiency']:.0f} %"
                 if "machine_efficiency" in r else "")
        row("MPI efficiency >= 90 % at 2e5 particles on 2 ranks",
            f"{100 * r['efficiency']:.0f} %{extra}", r["efficiency"] >= 0.9, "mpi")
    b = load("balance")
    if b:
        rcb = [r for r in b["rows"] if r["mode"] == "rcb"]
        brick = [r for r in b["rows"] if r["mode"] == "brick"]
        worst = max(r["imbalance"] for r in rcb)
        brick_txt = ", ".join(f"{r['imbalance']:.2f}" for r in brick)
        row("particle imbalance <= 1.1 with comm_style tiled + fix balance rcb (dam break)",
            f"{worst:.3f} with rcb (brick: {brick_txt})", worst <= 1.1, "balance")
    mem = load("memory")
    if mem:
        bp = mem["bytes_per_particle"]
        sources.append("memory")
        lines.append(f"| memory: bytes per particle against the SPH package | {bp['sphgrid']:.0f} against "
                     f"{bp['sph']:.0f} (ratio {bp['sphgrid'] / bp['sph']:.2f}) | - | memory ({mem['date']}) | "
                     f"{machine('memory')} |")
    if f:
        sources.append("floor")
    built = builds(sources)
    if built:
        lines += ["", "Builds (compiler and flags of the plugin) of the results that recorded them:", ""] + built
    (common.RESULTS / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
