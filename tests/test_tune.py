"""auvsim tune: parameters, bounds, the optimiser, robust conditions and the command's outputs."""

import json
import math

import numpy as np
import pytest
import tomli_w

import auvsim
from auvsim import manifest
from auvsim.commands import cli
from auvsim.exceptions import ArgumentError
from auvsim.tune import objectives
from auvsim.tune import optimize as tune


@pytest.fixture(scope="module")
def short_file(tmp_path_factory, short_corners):
    raw = short_corners.raw
    path = tmp_path_factory.mktemp("tune") / "short.toml"
    path.write_text(tomli_w.dumps(raw))
    return path


def test_parameters_and_bounds_are_checked():
    assert tune.parse_params("k1, k2,B_u") == ("k1", "k2", "B_u")
    for text, message in (("k9", "unknown parameter"), ("D_q", "tied"), ("plant_m11", "not a tunable"),
                          ("k1,k1", "twice"), ("", "expected")):
        with pytest.raises(ArgumentError, match=message):
            tune.parse_params(text)
    assert tune.parse_bounds("k1=1:3", ("k1", "k2"), np.array([2.0, 0.5])) == {"k1": (1.0, 3.0), "k2": (0.125, 2.0)}
    for text, message in (("k3=1:2", "not one of"), ("k1=1", "two numbers"), ("k1=3:1", "below"),
                          ("k1=3:4", "outside"), ("k1=__import__('os'):2", "two numbers")):
        with pytest.raises(ArgumentError, match=message):
            tune.parse_bounds(text, ("k1",), np.array([2.0]))


def test_tied_parameters_go_into_the_scenario_together():
    sc = auvsim.load_scenario("paper_remedied")
    changes = tune.scenario_changes(("B_q", "k2", "model_m11"), (7.5, 0.6, 230.0), sc)
    tuned = sc.updated(changes)
    assert tuned.controller.B[1] == tuned.controller.D[1] == 7.5
    assert tuned.controller.k[1] == 0.6 and tuned.model_vehicle["m11"] == 230.0 and tuned.vehicle.m11 == 215.0
    p = tuned.param_vector()
    for name, value in (("B_q", 7.5), ("D_q", 7.5), ("k2", 0.6), ("model_m11", 230.0)):
        assert p[manifest.PARAM.index(name)] == value


def test_optimiser_lowers_the_objective(short_file):
    sc = auvsim.load_scenario(str(short_file))
    objective = objectives.parse("tracking=1,input_energy=0.1")
    result = tune.tune(sc, ("k1", "k2"), objective, maxiter=3, threads=1)
    assert result.best.value < result.start.value
    assert [h["iteration"] for h in result.history] == list(range(len(result.history)))
    assert result.history[0]["value"] == result.start.value
    assert all(result.bounds[n][0] <= t <= result.bounds[n][1] for n, t in zip(result.names, result.theta))


def test_the_adjoint_gradient_takes_the_same_steps(short_file):
    """Tuning with the adjoint gradient follows the forward-mode path (the same gradient to rounding)."""
    sc = auvsim.load_scenario(str(short_file))
    objective = objectives.parse("corner_pnorm")
    forward = tune.tune(sc, ("k1", "k2", "c_u"), objective, maxiter=2, threads=1)
    adjoint = tune.tune(sc, ("k1", "k2", "c_u"), objective, maxiter=2, threads=1, gradient="adjoint")
    np.testing.assert_allclose(adjoint.theta, forward.theta, rtol=1e-8)
    assert adjoint.best.value == pytest.approx(forward.best.value, rel=1e-10)
    with pytest.raises(ArgumentError, match="gradient"):
        tune.tune(sc, ("k1",), objective, maxiter=1, gradient="reverse")


def test_command_writes_a_scenario_that_runs(short_file, tmp_path, capsys):
    campaign = tmp_path / "conditions.toml"
    campaign.write_text('[campaign]\nsamples = 2\nseed = 3\n[vary."vehicle.m11"]\ndistribution = "uniform"\n'
                        'scale = "relative"\nlow = 0.9\nhigh = 1.1\n')
    out = tmp_path / "out"
    code = cli.main([
        "tune", str(short_file), "--params", "k1,A_u", "--objective", "corner_pnorm=1,input_energy=0.1",
        "--bounds", "k1=1:4", "--maxiter", "2", "--conditions", str(campaign), "--validation-samples", "3",
        "--gradient", "adjoint", "--out", str(out)])
    assert code == 0
    assert {p.name for p in out.iterdir() if not p.name.startswith(".")} == {
        "tuned.toml", "history.json", "metrics.json", "metrics.md", "convergence.png"}
    history = json.loads((out / "history.json").read_text())
    tuned = auvsim.load_scenario(str(out / "tuned.toml"))
    assert tuned.name == "short_corners_tuned"
    assert tuned.controller.k[0] == pytest.approx(history["theta"][0], rel=1e-15)
    assert tuned.controller.A[0] == pytest.approx(history["theta"][1], rel=1e-15)
    summary = json.loads((out / "metrics.json").read_text())
    assert summary["training"]["before"]["metrics"]["completed"]["runs"] == 2
    assert summary["validation"]["after"]["metrics"]["completed"]["runs"] == 3
    assert math.isfinite(summary["validation"]["after"]["objective"])
    text = (out / "metrics.md").read_text()
    assert "## validation (3 runs)" in text and "\\|tau_u\\|" in text
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--objective", "tracking;rm"], "unknown term"),
    (["--params", "k1,kx"], "unknown parameter"),
    (["--maxiter", "0"], "positive integer"),
    # nonsense that exited 0 with a tuned.toml (issue 22)
    (["--objective", "corner_pnorm=1e400"], "not a finite non-negative number"),
    (["--objective", "corner_pnorm="], "not a finite non-negative number"),
    (["--objective", "corner_pnorm=0"], "nothing to minimise"),
    (["--p-norm", "nan"], "p_norm must be in [2, 64]"),
    (["--p-norm", "inf"], "p_norm must be in [2, 64]"),
    (["--p-norm", "1e308"], "p_norm must be in [2, 64]"),
    (["--det-margin", "inf"], "det_margin must be a finite number > 0"),
    (["--lse-beta", "1e308"], "lse_beta must be at most 1000"),
    (["--ftol", "inf"], "--ftol must be a number in (0, 1)"),
    (["--ftol", "1e308"], "--ftol must be a number in (0, 1)"),
    (["--bounds", "k1=0:1e999"], "must be finite numbers"),
    (["--validation-seed", "-1"], "--validation-seed must be >= 0"),
])
def test_command_user_errors_are_one_line(short_file, tmp_path, capsys, argv, message):
    args = ["tune", str(short_file), "--params", "k1", "--out", str(tmp_path / "o"), *argv]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.mark.parametrize("call, message", [
    (dict(names="k1"), "sequence of parameter names"),
    (dict(names=("k1", "kx")), "unknown parameter"),
    (dict(names=("k1",), maxiter=-1), "maxiter must be a positive integer"),
    (dict(names=("k1",), ftol=math.inf), "ftol must be a number in"),
])
def test_the_python_call_checks_its_arguments(short_file, call, message):
    sc = auvsim.load_scenario(str(short_file))
    names = call.pop("names")
    with pytest.raises(ArgumentError, match=message):
        tune.tune(sc, names, objectives.parse("corner_pnorm"), **call)


def test_a_zero_objective_at_the_start_is_drawn_not_divided(tmp_path, capsys):
    """det_margin with a horizon of 5 s: the barrier is 0 everywhere (it divided by zero after the tuning)."""
    out = tmp_path / "o"
    assert cli.main(["tune", "paper_remedied", "--params", "k1", "--objective", "det_margin", "--t-final", "5",
                     "--maxiter", "2", "--out", str(out)]) == 0
    history = json.loads((out / "history.json").read_text())
    assert history["history"][0]["value"] == 0
    assert (out / "convergence.png").stat().st_size > 0


def test_an_unknown_objective_setting_is_named():
    """A misspelt setting is an ArgumentError naming it and the settings there are (it was a TypeError)."""
    with pytest.raises(ArgumentError, match=r"'pnorm' does not exist; allowed: p_norm, lse_beta"):
        objectives.parse("corner_pnorm", pnorm=4.0)
    assert objectives.parse("corner_pnorm", p_norm=4.0).p_norm == 4.0
