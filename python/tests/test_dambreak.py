"""The surge-front analysis of sphgrid-dambreak (sphgrid.dambreak) against known answers:
the experimental points it keeps, the errors of a synthetic front, and the table of
examples/dambreak/README.md, which was read off the reference run's front file."""

import math

import numpy as np
import pytest

from sphgrid import dambreak as db


def test_experiments_keep_the_points_a_column_width_short_of_the_far_wall():
    exp = db.experiments()
    mm, ko = exp["martin_moyce"], exp["koshizuka_oka"]
    # Martin & Moyce's n^2 = 2, a = 2.25 in record: Z = 1.217, 1.474, 2.292, 2.995 at
    # T = 0.832 ... 2.547; the next point (Z = 4.134) is past the tank's far wall at 4 a
    assert mm["T"].tolist() == [0.832, 1.219, 1.997, 2.547]
    assert mm["Z"].tolist() == [1.217, 1.474, 2.292, 2.995]
    # Koshizuka & Oka: T = 0.381 ... 2.323 (their T = 0 point is the start; Z = 3.002 at 2.719 is out)
    assert ko["T"].tolist() == [0.381, 0.769, 1.153, 1.537, 1.935, 2.323]
    # a shorter tank keeps fewer points
    assert len(db.experiments(tankL=3.0)["martin_moyce"]["T"]) == 2


def test_front_errors_of_a_synthetic_front():
    ref = {"T": np.array([0.5, 1.0, 2.0]), "Z": np.array([1.2, 1.5, 2.5])}
    T = np.linspace(0.0, 3.0, 301)
    exact = {"T": T, "Z": np.interp(T, ref["T"], ref["Z"])}
    e = db.front_errors(exact, ref)
    assert e["rms"] == pytest.approx(0.0, abs=1e-12) and e["points"] == 3
    ahead = {"T": T, "Z": exact["Z"] + 0.1}
    e = db.front_errors(ahead, ref)
    assert e["rms"] == pytest.approx(0.1) and e["max"] == pytest.approx(0.1)
    # a run that ends before the last point is compared where it ran
    short = {"T": T[T <= 1.5], "Z": exact["Z"][T <= 1.5] - 0.2}
    e = db.front_errors(short, ref)
    assert e["points"] == 2 and math.isnan(e["Z"][2]) and e["rms"] == pytest.approx(0.2)


def test_front_of_the_reference_run_is_the_readme_table():
    # examples/dambreak/README.md, "this deck, N = 24", at T = 0.77 ... 3.10, to its two
    # decimals (the table read the nearest samples, 0.02 T apart, where this interpolates)
    fr = db.read_front(db.example_dir() / "reference.front")
    z = db.front_at(fr, [0.77, 1.22, 1.54, 2.00, 2.55, 2.72, 3.10])
    assert z == pytest.approx([1.29, 1.67, 1.99, 2.49, 3.18, 3.40, 3.92], abs=0.01)
