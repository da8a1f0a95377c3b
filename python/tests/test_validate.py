"""The validation tools' own logic, without LAMMPS: file parsing, error
definitions, fitted order, and the refusals of the command line."""

import numpy as np
import pytest

from sphgrid import analytic, study, validate


def test_read_ave_chunk(tmp_path):
    f = tmp_path / "p.profile"
    f.write_text("# Chunk-averaged data for fix profile and group fluid\n"
                 "# Timestep Number-of-chunks Total-count\n# Chunk Coord1 Ncount vx\n"
                 "0 2 16\n  1 0.25 8 0\n  2 0.75 8 0\n"
                 "10 2 16\n  1 0.25 8 1.5\n  2 0.75 8 2.5\n")
    blocks = validate.read_ave_chunk(f)
    assert [b[0] for b in blocks] == [0, 10]
    np.testing.assert_array_equal(blocks[1][1], [0.25, 0.75])
    np.testing.assert_array_equal(blocks[1][2][:, 0], [1.5, 2.5])


def test_parse_log():
    text = "timestep        0.001\nLoop time of 1.5 on 2 procs for 300 steps with 192 atoms\n"
    assert validate.parse_log(text) == {"loop_time": 1.5, "ranks": 2, "steps": 300, "atoms": 192,
                                        "timestep": 0.001}
    with pytest.raises(RuntimeError, match="did not finish"):
        validate.parse_log("ERROR: something\n")


def test_profile_errors_of_the_exact_profile_vanish(tmp_path):
    # a profile file holding the analytic solution itself (to 17 digits) has zero error;
    # the same shifted by 1 % of u_max has L2 = Linf = 0.01 exactly
    L, nu = validate.PHYSICS["L"], validate.PHYSICS["nu"]
    umax = analytic.poiseuille_umax(L, nu, validate.PHYSICS["F"])
    y = (np.arange(10) + 0.5) * L / 10
    dt = 1.0e-3   # s; t nu/L^2 = step * dt
    lines = ["# a", "# b", "# c"]
    for step in (10, 20, 1000):
        u = validate._poiseuille(y, step * dt)    # seconds; L^2/nu = 1 s here
        lines.append(f"{step} 10 80")
        lines += [f"  {k + 1} {float(y[k])!r} 8 {float(u[k] + 0.01 * umax)!r}" for k in range(10)]
    f = tmp_path / "x.profile"
    f.write_text("\n".join(lines) + "\n")
    errs = validate.profile_errors(f, dt)
    labels = [e["label"] for e in errs]
    assert labels == ["0.01", "0.02", "end"]
    for e in errs:
        assert e["L2"] == pytest.approx(0.01, rel=1e-9) and e["Linf"] == pytest.approx(0.01, rel=1e-9)


def test_fitted_order():
    assert study.fitted_order([20, 40, 80], [4e-3, 1e-3, 2.5e-4]) == pytest.approx(2.0)
    assert study.fitted_order([20], [1e-3]) is None


def test_cli_refuses_a_code_without_deck():
    with pytest.raises(SystemExit) as e:
        validate.main(["--code", "sph", "--flow", "couette"])
    assert e.value.code == 2
    with pytest.raises(SystemExit):
        validate.main(["--engine", "python", "--code", "rheo"])
    with pytest.raises(ValueError, match="no rheo deck for the poiseuille3d flow"):
        validate.run_case("/tmp", flow="poiseuille3d", code="rheo")
