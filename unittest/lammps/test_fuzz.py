"""Fuzzing the example decks (sphgrid.fuzz): mutated input ends in a clean
ERROR or a clean run, never in a crash, a hang, a nan or a silent exit."""

from sphgrid import fuzz

from conftest import LMP, PLUGIN

CASES = 80    # 30 s on 2 idle cores, 60 s while other jobs load them
SEED = 1


def test_mutated_decks_fail_cleanly(tmp_path):
    summary = fuzz.run_fuzz(CASES, SEED, 20.0, tmp_path, LMP, PLUGIN, log=lambda s: None)
    failures = "\n".join(f"case {f['case']}: {f['outcome']} (exit {f['exit']}) for examples/{f['deck']}: "
                         f"{'; '.join(f['mutations'])}\n  deck {f['folder']}/in.case"
                         for f in summary["failures"])
    assert not summary["failures"], f"{len(summary['failures'])} failing decks:\n{failures}"
    # a mutator that changed nothing, or broke every deck the same way, would pass the check above
    counts = summary["counts"]
    assert counts["error"] >= 0.5 * CASES, counts
    assert counts["ran"] >= 0.05 * CASES, counts
    refusals = [msg for msg, _ in summary["common_errors"]]
    assert len(refusals) >= 5, refusals
    assert any(r["error"] and "sphgrid" in r["error"] for r in summary["results"]), \
        "no refusal came from the plugin's styles"


def test_outcomes_of_real_runs(tmp_path):
    """Each outcome of classify() from an lmp that really ends that way."""
    cases = {
        "ran": ("print hello\n", 20.0),
        "error": ("unknown_command 1\n", 20.0),
        "signal": ("shell 'kill -SEGV $PPID'\n", 20.0),
        "silent failure": ("quit 3\n", 20.0),
        "hang": ("shell sleep 60\n", 1.0),
    }
    for expected, (deck, timeout) in cases.items():
        rc, out, timed_out, _ = fuzz.run_deck(LMP, deck, timeout)
        assert fuzz.classify(rc, out, timed_out) == expected, f"{expected}: exit {rc}\n{out[-2000:]}"


def test_nan_in_thermo_rows():
    header = "   Step          Time          KinEng\n"
    assert fuzz.thermo_has_nan(header + "         0   0   -nan\n")
    assert fuzz.thermo_has_nan(header + "         5   0.05   inf\n")
    assert not fuzz.thermo_has_nan(header + "         0   0   1.5e-300\n")
    assert not fuzz.thermo_has_nan("WARNING: limit inf for atom 3\n")
    assert fuzz.classify(0, header + "         1   0.01   nan\n", False) == "nan"
