"""The navigation filter in the compiled loop (docs/navigation.md §5): the controller reads its estimate.

Held against two references that share no code with the C loop: the filter replayed in-process over the
run's own raw samples (auvsim/navigation/replay.py, the CasADi functions of derivation/navigation.py called
one update at a time), and the CasADi backend's loop (auvsim/core/backend.py). With ``[navigation]`` off the
loop is the one it was: the stored references of the other tests hold it bit for bit.
"""

import numpy as np
import pytest

import auvsim
from auvsim.exceptions import ScenarioError
from auvsim.navigation import replay as R
from derivation.layout import NAV_STATES


def _scenario(t_final, seed=1, base="paper_remedied", **navigation):
    return auvsim.load_scenario(base).updated(
        {"sensors": {"enabled": True}, "navigation": {"enabled": True, **navigation},
         "integrator": {"t_final": t_final}, "scenario": {"seed": seed}})


@pytest.fixture(scope="module")
def navigated():
    sc = _scenario(120.0)
    return sc, auvsim.simulate(sc, record_every=1)


@pytest.fixture(scope="module")
def model_aided():
    sc = _scenario(120.0, filter="model_aided")
    return sc, auvsim.simulate(sc, record_every=1)


@pytest.fixture(scope="module")
def remus100():
    """The paper's law on the REMUS 100's fins with the sensors and the filter: roll and its rate pass through."""
    sc = _scenario(120.0, base="remus100_fins")
    return sc, auvsim.simulate(sc, record_every=1)


@pytest.fixture(scope="module")
def remus100_model_aided():
    """The same with the model-aided process, whose model error is the paper vehicle's (it diverges there)."""
    sc = _scenario(120.0, base="remus100_fins", filter="model_aided")
    return sc, auvsim.simulate(sc, record_every=1)


@pytest.mark.parametrize("run", ["navigated", "model_aided", "remus100", "remus100_model_aided"])
def test_the_loop_filter_is_the_replayed_filter(run, request):
    """At every filter instant the loop's estimate, covariance and NIS are the replay's over the same samples, with
    either process model (the model-aided one with the surge forces the run applied)."""
    sc, ds = request.getfixturevalue(run)
    r = R.replay(ds, sc, sc.navigation.noise(sc.sensors))
    every = int(sc.run_inputs.setting("navigation_every"))
    # the last row is the end of the run, after the last instant, which the loop's record repeats
    assert every == 5 and len(r.time) == len(ds["time"][::every]) - 1
    estimate = np.column_stack([ds[f"nav_{n}"].values for n in NAV_STATES])[::every][:-1]
    variance = np.column_stack([ds[f"nav_var_{n}"].values for n in NAV_STATES])[::every][:-1]
    np.testing.assert_allclose(estimate, r.estimate, rtol=0, atol=1e-9)
    np.testing.assert_allclose(variance, r.P_diag, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ds["nees"].values[::every][:-1], r.nees, rtol=1e-7)
    for group in r.nis:
        nis = ds[f"nis_{group}"].values
        looped = nis[~np.isnan(nis)]
        assert len(looped) == len(r.nis[group]) > 100
        np.testing.assert_allclose(looped, r.nis[group], rtol=1e-7, atol=1e-12)
    # what the controller read is the estimate (the rates less the estimated gyro biases)
    for n in ("x", "y", "z", "theta", "psi", "u", "v", "w"):
        np.testing.assert_array_equal(ds[f"meas_{n}"].values, ds[f"nav_{n}"].values)
    np.testing.assert_array_equal(ds["meas_r"].values, ds["raw_r"].values - ds["nav_b_r"].values)
    if run.startswith("remus100"):  # the states the filter does not hold pass their samples, not the truth
        for n in ("phi", "p"):
            np.testing.assert_array_equal(ds[f"meas_{n}"].values, ds[f"raw_{n}"].values)
            assert np.std(ds[f"meas_{n}"].values - ds[n].values) > 0


@pytest.mark.parametrize(("base", "process"), [("paper_remedied", "kinematic"), ("paper_remedied", "model_aided"),
                                               ("remus100_fins", "kinematic"), ("remus100_fins", "model_aided")])
def test_the_compiled_loop_is_the_casadi_loop(base, process):
    sc = _scenario(1.0, base=base, filter=process)
    compiled, casadi = (auvsim.simulate(sc, record_every=1, backend=b) for b in ("compiled", "casadi"))
    for name in ("x", "psi", "u", "meas_x", "meas_psi", "nav_var_x", "nis_attitude", "tau_q"):
        np.testing.assert_allclose(compiled[name].values, casadi[name].values, rtol=1e-12, atol=1e-12,
                                   err_msg=name)


def test_the_filter_beats_the_raw_fixes(navigated):
    """The paper's law on the filter's estimate tracks far better than on the raw samples (docs/navigation.md)."""
    sc, ds = navigated
    raw = auvsim.simulate(sc.updated({"navigation": {"enabled": False}}), record_every=1)
    error = np.hypot(ds["meas_x"] - ds["x"], ds["meas_y"] - ds["y"])
    fix_error = np.hypot(raw["meas_x"] - raw["x"], raw["meas_y"] - raw["y"])
    assert float(np.sqrt((error ** 2).mean())) < 0.8 * float(np.sqrt((fix_error ** 2).mean()))
    assert float(ds["E"].max()) < float(raw["E"].max())


def test_the_record_names_its_units(navigated):
    _, ds = navigated
    assert ds["nav_var_psi"].attrs["units"] == "(rad)^2"
    assert ds["nis_position"].attrs["units"] == "1"
    assert "NaN: no update" in ds["innov_x"].attrs["long_name"]


@pytest.mark.parametrize("change, key, message", [
    ({"sensors": {"enabled": False}}, "navigation.enabled", "sensors.enabled is false"),
    ({"sensors": {"position_std": [0.0, 0.5]}}, "navigation.fuse", "singular"),
    ({"navigation": {"fuse": ["position", "gps"]}}, "navigation.fuse[1]", "'gps'"),
    ({"navigation": {"fuse": ["depth", "depth"]}}, "navigation.fuse", "twice"),
    ({"navigation": {"gate_probability": 0.0}}, "navigation.gate_probability", "> 0"),
    ({"navigation": {"velocity_walk": -1.0}}, "navigation.velocity_walk", "> 0"),
    ({"navigation": {"filter": "model"}}, "navigation.filter", "model_aided"),
    ({"sensors": {"position_rate_hz": 3.0}}, "sensors.position_rate_hz", "whole"),
])
def test_bad_navigation_settings_name_the_key(change, key, message):
    with pytest.raises(ScenarioError, match=message) as info:
        _scenario(1.0).updated(change)
    assert key in str(info.value)


def test_the_estimate_does_not_depend_on_the_truth():
    """The kernel's truth input reaches its record's NEES and nothing else (derivation/navigation.py)."""
    import casadi as ca

    from derivation import layout
    from derivation.navigation import build_loop_filter

    f = build_loop_filter("paper")
    F = layout.NAVIGATION_LAYOUTS["paper"]["filter"]
    nav, fresh, truth, p = (ca.SX.sym(n, f.numel_in(i)) for i, n in enumerate(("nav", "fresh", "truth", "np")))
    nav_next, measured = f(nav, fresh, truth, p)
    nees = F.index("last_nees")
    reads = ca.jacobian_sparsity(ca.vertcat(nav_next, measured), truth)
    rows = sorted(set(reads.T.get_col()))
    assert rows == [nees]


def test_a_50_m_outlier_fix_is_gated(navigated):
    """The issue's check: a 50 m USBL outlier is rejected and the estimate stays within its 3-sigma band of the
    truth. The run's own raw record with one fix moved 50 m north, replayed (the replay is the loop's filter:
    test_the_loop_filter_is_the_replayed_filter)."""
    sc, ds = navigated
    fixes = np.flatnonzero(np.diff(ds["raw_x"].values) != 0) + 1
    at = fixes[len(fixes) // 2]
    moved = ds.copy(deep=True)
    moved["raw_x"].values[at:at + int(round(1.0 / (sc.sensors.position_rate_hz * sc.integrator.h)))] += 50.0
    clean, r = R.replay(ds, sc, sc.navigation.noise(sc.sensors)), R.replay(moved, sc, sc.navigation.noise(sc.sensors))
    instant = np.flatnonzero(np.isclose(r.update_time["position"], ds["time"].values[at]))
    assert len(instant) == 1 and not r.accepted["position"][instant[0]] and clean.accepted["position"][instant[0]]
    assert r.nis["position"][instant[0]] > 1000
    j = NAV_STATES.index("x")
    step = np.flatnonzero(np.isclose(r.time, ds["time"].values[at]))[0]
    window = slice(step, step + 20)  # the outlier's instant and the second after it
    error = np.abs(r.estimate[window, j] - r.truth[window, j])
    assert np.all(error < 3 * np.sqrt(r.P_diag[window, j])), error
