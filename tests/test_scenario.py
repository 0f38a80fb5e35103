"""Scenario files: the built-in one, the examples, and bad files with clear errors."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.commands import cli
from auvsim.exceptions import ScenarioError
from auvsim.manifest import EXO

REPO = Path(__file__).resolve().parent.parent

BAD = {
    # name: (TOML text, key named in the message, words of the message)
    "unknown_key": ("[controller]\nkk = 1.0\n", "controller.kk", "unknown key"),
    "unknown_section": ("[gains]\nk = 1.0\n", "gains", "unknown section"),
    "wrong_type": ('[integrator]\nh = "0.01"\n', "integrator.h", "expected a number"),
    "wrong_length": ("[controller]\nk = [1.0, 2.0]\n", "controller.k", "list of 5 numbers"),
    "B_not_D": ("[controller]\nD = [10.0, 9.0, 9.0]\n", "controller.D[2]", "B_j = D_j"),
    "negative_gain": ("[controller]\nk = [2.0, -0.5, 1.0, 0.5, 0.5]\n", "controller.k[1]", "is -0.5"),
    "nan": ("[vehicle]\nm11 = nan\n", "vehicle.m11", "NaN"),
    "theta0_90": ("[initial]\nattitude_deg = [90.0, 0.0]\n", "initial.attitude_deg[0]", "abs(theta) < 90"),
    "theta0_minus_95": ("[initial]\nattitude_deg = [-95.0, 0.0]\n", "initial.attitude_deg[0]", "pitch -95"),
    "zero_speed_waypoints": ('[reference]\ntype = "waypoints"\npoints = [[0, 0, 0], [10, 0, 0]]\nspeed = 0.0\n',
                             "reference.speed", "is 0"),
    "zero_speed_expression": ('[reference]\ntype = "expression"\nx = "5"\ny = "3"\nz = "t"\n',
                              "reference.type", "horizontal reference speed"),
    "vertical_waypoints": ('[reference]\ntype = "waypoints"\npoints = [[0, 0, 0], [0, 0, 10]]\n',
                           "reference.type", "v_t"),
    "key_of_other_type": ('[reference]\ntype = "section5"\nradius = 5.0\n', "reference.radius", "not used"),
    "bad_expression": ('[reference]\ntype = "expression"\nx = "sin(s)"\ny = "t"\nz = "0"\n',
                       "reference.x", "the name 's' is not allowed"),
    "bad_choice": ('[controller]\nvirtual_rates = "xu2014"\n', "controller.virtual_rates", "eq23, eq47"),
    "old_law_key": ('[controller]\nlaw = "xu"\n', "controller.law", "unknown key"),
    "model_key": ("[controller.model]\nm11 = -1.0\n", "controller.model.m11", "is -1"),
    "bad_base": ('[scenario]\nbase = "nope"\n', "scenario.base", "no such file or built-in scenario"),
    "not_toml": ("[controller\n", "", "not valid TOML"),
    "t_final_before_start": ("[integrator]\nt_final = -1.0\n", "integrator.t_final", "not after"),
    "sample_period": ("[integrator]\nsample_period = 0.015\n", "integrator.sample_period", "multiple"),
    "bool_for_number": ("[vehicle]\nm22 = true\n", "vehicle.m22", "expected a number"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_file_gives_one_clear_error(tmp_path, capsys, case):
    text, key, words = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        auvsim.load_scenario(path)
    message = str(info.value)
    assert message.startswith(str(path))
    assert key in message and words in message
    status = cli.main(["run", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip() == f"auvsim: error: {message}"
    assert not (tmp_path / "out" / "result.nc").exists()


def test_no_traceback_from_the_command(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[controller]\nk = [2.0, -0.5, 1.0, 0.5, 0.5]\n")
    proc = subprocess.run([sys.executable, "-m", "auvsim", "run", str(path)], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "controller.k[1]" in proc.stderr
    assert proc.stdout == ""


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="no such file or built-in scenario"):
        auvsim.load_scenario(tmp_path / "nope.toml")


def test_paper_exact_is_the_papers_law(paper_exact):
    assert paper_exact.variant == "exact_bio"
    p = dict(zip(auvsim.PARAM_NAMES, paper_exact.param_vector()))
    assert p["plant_m33"] == 265.0 and p["model_m33"] == 265.0  # m - Z_wdot (docs/model.md §3)
    assert (p["k1"], p["k2"], p["k3"], p["k4"], p["k5"]) == (2.0, 0.5, 1.0, 0.5, 0.5)
    assert (p["A_q"], p["B_q"], p["D_q"]) == (14.5, 9.0, 9.0)
    assert np.isinf(p["tau_max_u"])
    x0 = dict(zip(auvsim.STATE_NAMES, paper_exact.initial_state()))
    assert (x0["x"], x0["y"], x0["z"], x0["theta"], x0["u"]) == (10.0, 90.0, 10.0, 0.0, 0.0)
    np.testing.assert_array_equal(paper_exact.exo([5.0])[0, EXO.slice("disturbance")], [0.5, 0.0, 0.0, 0.1, 0.1])
    assert paper_exact.departures() == []


def test_model_mismatch_is_a_runtime_input(paper_exact):
    sc = paper_exact.updated({"controller": {"model": {"m11": 230.0}}})
    p = dict(zip(auvsim.PARAM_NAMES, sc.param_vector()))
    assert p["plant_m11"] == 215.0 and p["model_m11"] == 230.0 and p["model_m22"] == 265.0
    a = auvsim.evaluate(paper_exact, 0.0, paper_exact.initial_state())["tau"]
    b = auvsim.evaluate(sc, 0.0, paper_exact.initial_state())["tau"]
    assert abs(a[0] - b[0]) > 1.0


@pytest.mark.parametrize("path", sorted((REPO / "examples").glob("*.toml")), ids=lambda p: p.name)
def test_examples_load(path):
    sc = auvsim.load_scenario(path)
    assert sc.variant in auvsim.manifest.variant_names()


def test_defaults_are_paper_exact_toml():
    """The schema defaults and the documented paper_exact.toml are one set of numbers."""
    import dataclasses  # noqa: PLC0415
    import tomllib  # noqa: PLC0415

    from auvsim import scenario as module  # noqa: PLC0415

    raw = tomllib.loads((REPO / "auvsim" / "scenario" / "builtin" / "paper_exact.toml").read_text())
    defaults = module.defaults()
    listed = set()
    for cls in module.SECTIONS:
        section = getattr(defaults, cls.SECTION)
        for f in dataclasses.fields(section):
            if f.default is None or not f.init:  # absent keys: [controller.model], base, sample_period, ...
                continue
            if cls.SECTION == "scenario":
                continue
            listed.add(f"{cls.SECTION}.{f.name}")
            value = raw[cls.SECTION][f.name]
            expected = getattr(section, f.name)
            assert (tuple(value) if isinstance(value, list) else value) == expected, f"{cls.SECTION}.{f.name}"
    given = {f"{s}.{k}" for s, table in raw.items() if s != "scenario" for k in table}
    assert given == listed, given ^ listed


def test_base_scenario_is_inherited_and_changed(tmp_path):
    path = tmp_path / "child.toml"
    path.write_text('[scenario]\nbase = "on_spiral"\nname = "child"\n[limits]\ntau_max = [500.0, 100.0, 100.0]\n')
    child = auvsim.load_scenario(path)
    spiral = auvsim.load_scenario("on_spiral")
    assert child.name == "child" and child.limits.tau_max == (500.0, 100.0, 100.0)
    np.testing.assert_array_equal(child.initial_state(), spiral.initial_state())
    grandchild = tmp_path / "grandchild.toml"
    grandchild.write_text('[scenario]\nbase = "child.toml"\n[integrator]\nt_final = 5.0\n')
    sc = auvsim.load_scenario(grandchild)
    assert sc.limits.tau_max == (500.0, 100.0, 100.0) and sc.integrator.t_final == 5.0
    assert "base" not in sc.raw["scenario"]
    loop = tmp_path / "loop.toml"
    loop.write_text('[scenario]\nbase = "loop.toml"\n')
    with pytest.raises(ScenarioError, match="cycle"):
        auvsim.load_scenario(loop)


def test_folder_named_like_a_builtin_does_not_hide_it(tmp_path, monkeypatch):
    (tmp_path / "paper_exact").mkdir()
    monkeypatch.chdir(tmp_path)
    assert auvsim.load_scenario("paper_exact").variant == "exact_bio"
    with pytest.raises(ScenarioError, match="is a folder"):
        auvsim.load_scenario("./paper_exact")


def test_updated_merges_nested_tables(paper_exact):
    sc = paper_exact.updated({"controller": {"model": {"m11": 230.0}}}).updated({"controller": {"model": {"m22": 300.0}}})
    assert sc.controller.model == {"m11": 230.0, "m22": 300.0}
    with pytest.raises(ScenarioError, match="integrator: expected a table"):
        paper_exact.updated({"integrator": 5})


def test_the_default_says_it_is_not_the_papers_law():
    sc = auvsim.load_scenario()
    assert sc.name == "paper_remedied" and sc.variant == "remedy_bio"
    text = sc.law_description()
    assert "NOT the paper's own law" in text and "derivatives=filtered" in text and "tau_max" in text
