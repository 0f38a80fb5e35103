"""The baseline controller families (docs/baselines.md): LOS closed forms, the scenarios, bad input.

The SymPy twin of every baseline variant is held against the generated code in
tests/test_crosscheck.py; here the closed loop is held against what LOS guidance must do on a
straight line (docs/baselines.md §6): the cross-track (vertical-track) error of plain LOS in a
constant current across (along) the path settles at Delta V_c / U, and integral and adaptive LOS
remove it.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.exceptions import ScenarioError

REPO = Path(__file__).resolve().parent.parent
U = 1.0  # m/s, the reference's speed
T_FINAL = 1500.0


def _straight_line(family, current=None, lookahead=(10.0, 10.0)):
    """A run of ``family`` along a straight line north at depth 10 m, started on it at speed, in a constant
    ``current`` (the [current] keys) and no disturbance force."""
    sc = auvsim.load_scenario("paper_los_pid").updated({
        "controller": {"family": family, "lookahead": list(lookahead)},
        "reference": {"type": "waypoints", "points": [[0.0, 0.0, 10.0], [5000.0, 0.0, 10.0]], "speed": U,
                      "initial_blend_time": 0.0},
        "initial": {"position": [0.0, 0.0, 10.0], "attitude_deg": [0.0, 0.0], "velocity": [U, 0.0, 0.0, 0.0, 0.0]},
        "disturbance": {"constant": [0.0] * 5},
        "current": {"type": "constant", **current} if current else {"type": "none"},
        "integrator": {"t_final": T_FINAL},
        "output": {"record_every": 100},
    })
    ds = auvsim.simulate(sc)
    assert ds.attrs["completed"], ds.attrs.get("event")
    return ds


def _settled(ds, name):
    """The last value of ``name``, checked to have stopped moving (the steady state the closed form is of)."""
    values = ds[name].values
    assert abs(values[-1] - values[-51]) < 1e-6, f"{name} still moves: {values[-51]} -> {values[-1]}"
    return values[-1]


@pytest.mark.parametrize("family", ["los_pid", "ilos_pid", "alos_smc"])
def test_in_still_water_every_los_law_converges_to_the_line(family):
    ds = _straight_line(family)
    for name in ("e_cross", "e_vertical", "e_along"):
        assert abs(_settled(ds, name)) < 1e-6, name


@pytest.mark.parametrize("speed, lookahead", [(0.3, 10.0), (0.2, 6.0)])
def test_plain_los_keeps_the_cross_current_offset_delta_vc_over_u(speed, lookahead):
    """A current V_c across the path: in the steady state the heading crabs by atan(V_c / U) against it,
    and LOS holds that heading only at e_cross = Delta_h V_c / U (docs/baselines.md §6)."""
    ds = _straight_line("los_pid", {"speed": speed, "direction_deg": 90.0}, (lookahead, 10.0))
    assert _settled(ds, "e_cross") == pytest.approx(lookahead * speed / U, rel=1e-6)
    assert _settled(ds, "psi") == pytest.approx(-math.atan(speed / U), rel=1e-6)
    assert abs(_settled(ds, "e_along")) < 1e-6  # the speed law keeps the reference's timing


def test_plain_los_keeps_the_vertical_current_offset():
    ds = _straight_line("los_pid", {"speed": 0.1, "direction_deg": 0.0, "vertical_deg": 90.0}, (10.0, 8.0))
    assert _settled(ds, "e_vertical") == pytest.approx(8.0 * 0.1 / U, rel=1e-6)
    assert _settled(ds, "theta") == pytest.approx(math.atan(0.1 / U), rel=1e-6)


@pytest.mark.parametrize("family", ["ilos_pid", "alos_smc"])
def test_integral_and_adaptive_los_remove_the_current_offset(family):
    ds = _straight_line(family, {"speed": 0.3, "direction_deg": 90.0, "vertical_deg": 10.0})
    for name in ("e_cross", "e_vertical", "e_along"):
        assert abs(_settled(ds, name)) < 1e-5, name
    if family == "alos_smc":  # the crab-angle estimate is the heading's offset from the path
        assert _settled(ds, "crab_h") == pytest.approx(math.atan2(0.3 * math.cos(math.radians(10.0)), U), rel=1e-5)


@pytest.mark.parametrize("name", ["paper_los_pid", "paper_ilos_pid", "paper_alos_smc", "remus100_fins_los_pid",
                                  "remus100_fins_ilos_pid", "remus100_fins_alos_smc"])
def test_the_builtin_baselines_fly_the_paper_scenario(name):
    sc = auvsim.load_scenario(name)
    ds = auvsim.simulate(sc.updated({"integrator": {"t_final": 300.0}}))
    assert ds.attrs["completed"]
    assert ds.attrs["variant"].endswith(sc.controller.family)
    assert "a baseline, not the paper's law" in ds.attrs["law"]
    assert np.all(np.isnan(ds["V5"].values))  # no Lyapunov function of the paper's errors
    assert np.all(ds["decoupling_det"].values == 1.0)  # an explicit law


def test_a_baseline_ignores_the_paper_laws_options_and_says_so():
    """So that ``[compare] "controller.family"`` pairs every family over paper_remedied's conditions."""
    sc = auvsim.load_scenario("paper_remedied").updated({"controller": {"family": "ilos_pid"}})
    assert sc.variant == "ilos_pid"
    assert "the paper's law's options derivatives=filtered, position_coupling=normalized" in sc.law_description()
    assert sc.variant == auvsim.load_scenario("paper_ilos_pid").variant


@pytest.mark.parametrize("changes, message", [
    ({"family": "pid"}, r"controller\.family: is 'pid' \(allowed: paper, los_pid, ilos_pid, alos_smc, pvs_autopilots\)"),
    ({"family": "los_pid", "lookahead": [10.0]}, r"controller\.lookahead: "),
    ({"family": "los_pid", "pid_heading": [1.0, 2.0]}, r"controller\.pid_heading: "),
    ({"family": "los_pid", "lookahead": [0.0, 10.0]}, r"controller\.lookahead"),
])
def test_bad_baseline_input_names_the_key(changes, message):
    with pytest.raises(ScenarioError, match=message):
        auvsim.load_scenario("paper_exact").updated({"controller": changes})


def test_the_paired_figures_name_each_metrics_declared_units():
    """The paired figure of a family comparison labels its axes with the metrics' declared units (the time
    beyond a limit was labelled N by the prefix of its name)."""
    from auvsim.campaign import analysis, report  # noqa: PLC0415

    units = {name: report._unit(name) for name in analysis.PAIRED_METRICS}
    assert units["tau_u_time_beyond_limit_s"] == "s" and units["tau_q_peak_commanded"] == "N m"
    assert units["cross_track_rms"] == units["corner_E_max_worst"] == "m"
    assert all(units.values()), units


def test_each_baseline_reads_exactly_the_gains_the_manifest_names():
    """``layout.BASELINE_GAINS_USED`` against the CasADi closed loop and against the baseline gains of every
    generated variant's ``params_read`` (what ``auvsim tune`` accepts); the paper's law reads no baseline gain
    and a baseline none of the paper's."""
    import casadi as ca  # noqa: PLC0415

    from derivation import closed_loop, layout  # noqa: PLC0415
    from derivation.controller import LawOptions  # noqa: PLC0415

    def read(family, names):
        if family == "pvs_autopilots":  # the REMUS 100's fins only (docs/baselines.md §2.5)
            cl = closed_loop.remus100_closed_loop(LawOptions(family=family, plant="remus100", inputs="fins"))
            param = layout.REMUS100_PARAM
        else:
            cl, param = closed_loop.build_closed_loop(LawOptions(family=family)), layout.PARAM
        return {n for n in names if ca.depends_on(cl.x_dot, cl.p[param.index(n)])}

    for family, used in layout.BASELINE_GAINS_USED.items():
        assert read(family, layout.BASELINE_PARAMS) == set(used), family
        assert read(family, layout.CONTROLLER_PARAMS) == set(), family
    assert read("paper", layout.BASELINE_PARAMS) == set()
    for variant, options in layout.GENERATED_VARIANTS.items():
        family = LawOptions(**options).family
        read_by_tune = set(auvsim.manifest.params_read(variant)) & set(layout.BASELINE_PARAMS)
        assert read_by_tune == set(layout.BASELINE_GAINS_USED.get(family, ())), variant


@pytest.mark.parametrize("scenario, name", [("paper_los_pid", "k4"), ("paper_los_pid", "smc_lambda_psi"),
                                            ("paper_remedied", "los_delta_h")])
def test_tune_refuses_a_gain_the_family_does_not_read(scenario, name):
    from auvsim.exceptions import ArgumentError  # noqa: PLC0415
    from auvsim.tune import objectives, optimize  # noqa: PLC0415

    with pytest.raises(ArgumentError, match=rf"--params: {name} is not used by the '\w+' family"):
        optimize.tune(auvsim.load_scenario(scenario), (name,), objectives.parse("corner_pnorm"))


def test_a_baseline_on_the_remus_ideal_forces_names_the_key():
    with pytest.raises(ScenarioError, match=r"plant\.inputs: is 'forces', but a baseline family \(los_pid\) flies "
                                            r"the REMUS 100 through its fins only"):
        auvsim.load_scenario("remus100").updated({"controller": {"family": "los_pid"}})


@pytest.mark.parametrize("name, bound_deg, bound_cos", [("paper_alos_smc", 5.72, 0.005),
                                                        ("remus100_fins_alos_smc", 8.95, 0.0122)])
def test_the_sliding_modes_neglected_cos_theta_is_small_after_the_start(name, bound_deg, bound_cos):
    """docs/baselines.md §2.3 keeps PVS's yaw-rate error r - psi_ref' (no 1 / cos(theta)) on the strength of
    |theta| after the shaped start: below the bounds stated there (degrees, and 1 - cos(theta))."""
    ds = auvsim.simulate(auvsim.load_scenario(name))
    peak = np.max(np.abs(ds["theta"].values[ds["time"].values > 100.0]))
    assert np.degrees(peak) < bound_deg
    assert 1 - math.cos(peak) < bound_cos
    assert f"below {bound_deg:g} deg on `{name}`" in " ".join((REPO / "docs" / "baselines.md").read_text().split())


REMUS_FAMILIES = ("paper", "los_pid", "ilos_pid", "alos_smc", "pvs_autopilots")


@pytest.mark.parametrize("family", REMUS_FAMILIES)
def test_the_remus_tunings_hold_what_docs_baselines_says(family):
    """docs/baselines.md §7.4: each family's two tunings on the REMUS (auvsim tune's folder, the coordinate
    search's), the scenarios they wrote, and the one question 4's tuned campaign flies (summary.json)."""
    import json  # noqa: PLC0415

    from auvsim.tune import optimize  # noqa: PLC0415

    folder = REPO / "docs" / "baselines"
    lbfgsb = json.loads((folder / f"tuned_remus100_{family}" / "history.json").read_text())
    scan = json.loads((folder / f"scanned_remus100_{family}" / "scan.json").read_text())
    assert scan["params"] == lbfgsb["params"] and scan["start_objective"] == lbfgsb["history"][0]["value"]
    best = min(scan["evaluations"], key=lambda e: e["objective"])
    assert best["k"] == scan["best"] and best["objective"] == scan["best_objective"]
    assert len(scan["evaluations"]) <= scan["budget"] + 1
    for name, theta in ((f"tuned_remus100_{family}/tuned.toml", lbfgsb["theta"]),
                        (f"scanned_remus100_{family}/scanned.toml", scan["best"])):
        sc = auvsim.load_scenario(str(folder / name))
        assert sc.controller.family == family and sc.plant.model == "remus100"
        p = sc.param_vector()
        np.testing.assert_allclose([p[sc.layouts.param.index(n)] for n in scan["params"]], theta, rtol=1e-15)
        assert all(optimize.family_uses(sc, n) for n in scan["params"])
    summary = json.loads((folder / "summary.json").read_text())["remus100_tunings"][family]
    flown = "lbfgsb" if lbfgsb["history"][-1]["value"] <= scan["best_objective"] else "scan"
    assert summary["flown"] == flown
    base = (REPO / "examples" / "campaigns" / f"baselines_remus100_tuned_{family}.toml").read_text()
    assert (f"tuned_remus100_{family}/tuned.toml" if flown == "lbfgsb" else f"scanned_remus100_{family}/scanned.toml") in base


def test_the_paper_laws_scanned_objective_reproduces():
    """The coordinate search's best point for the paper's law on the REMUS (examples/remus100_scan.py): its
    objective over the 6 training starts, recomputed."""
    import json  # noqa: PLC0415

    from auvsim.tune import objectives, optimize  # noqa: PLC0415

    scan = json.loads((REPO / "docs" / "baselines" / "scanned_remus100_paper" / "scan.json").read_text())
    sc = auvsim.load_scenario(str(REPO / "docs" / "baselines" / "scanned_remus100_paper" / "scanned.toml"))
    training = optimize.conditions(sc, REPO / scan["conditions"], samples=scan["samples"])
    objective = objectives.parse(scan["objective"])
    value = np.mean([objectives.value_and_gradient(objective, c, ("k4",)).value for c in training])
    assert value == pytest.approx(scan["best_objective"], rel=1e-9)
    assert scan["best_objective"] < 0.8 * scan["start_objective"]
