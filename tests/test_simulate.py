"""Simulation loop: accuracy, staying on the track, regulator bounds, recording."""

import numpy as np
import pytest

import auvsim
from auvsim.core import metrics, simulation
from auvsim.manifest import STATE


def test_stays_on_the_spiral(on_spiral):
    ds = auvsim.simulate(on_spiral.updated({"integrator": {"t_final": 200.0}}))
    assert ds.attrs["completed"] == 1
    E = ds["E"].values
    assert E.size == 20001 and ds["time"].values[-1] == pytest.approx(200.0)
    assert E.max() < 0.01
    assert E[ds["time"].values >= 100.0].max() < 1e-4
    # the reference really is the spiral: position error is measured against it
    np.testing.assert_allclose(ds["x_d"].values, 100 * np.sin(0.01 * ds["time"].values), atol=1e-9)


def _final_plant_state(sc, h, t_final):
    ds = auvsim.simulate(sc.updated({"integrator": {"h": h, "t_final": t_final}}), record_every=10**9)
    assert ds.attrs["completed"] == 1
    return np.array([ds[n].values[-1] for n in STATE.group_names("plant")])


def test_rk4_fourth_order(on_spiral):
    # Linear regulation keeps the right-hand side smooth along this run (the
    # shunting model's max(e, 0) has kinks where an error changes sign).
    sc = on_spiral.updated({"controller": {"regulator": "linear"}})
    reference = _final_plant_state(sc, 0.0025, 20.0)
    errors = [np.linalg.norm(_final_plant_state(sc, h, 20.0) - reference) for h in (0.04, 0.02, 0.01)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    for ratio in ratios:
        assert 13.0 < ratio < 19.0, (errors, ratios)


def test_regulator_outputs_stay_inside_bounds(paper_exact):
    # A hard start (paper_exact initial condition, saturated inputs) drives e_u, e_q,
    # e_r far beyond B_j; S must still stay within (-D_j, B_j).
    sc = paper_exact.updated({"limits": {"tau_max": [500.0, 100.0, 100.0]},
                        "events": {"det_threshold": 0.0, "det_sign_change": False},
                        "integrator": {"t_final": 4.0}})
    ds = auvsim.simulate(sc)
    for axis, bound in zip("uqr", sc.controller.B):
        S = ds[f"S_{axis}"].values
        assert np.all(S < bound) and np.all(S > -bound)
    assert np.max(np.abs(ds["e_q"].values)) > sc.controller.B[1]  # the error exceeded the bound
    assert np.max(np.abs(ds["S_q"].values)) > 0.4 * sc.controller.B[1]


def test_regulator_boundary_is_invariant(paper_exact):
    # At S_j = B_j the shunting rate points inward whatever the error (Eq. 28):
    # S' = -A B - 2 B max(-e, 0) < 0, and symmetrically at -D_j.
    rng = np.random.default_rng(5)
    names = auvsim.STATE_NAMES
    for _ in range(200):
        x = paper_exact.initial_state()
        x[STATE.slice("plant")] += rng.normal(0, [5, 5, 5, 0.5, 3, 1, 0.3, 0.3, 0.5, 0.5])
        for sign in (1.0, -1.0):
            x[STATE.slice("regulator")] = sign * np.array(paper_exact.controller.B)
            xdot = auvsim.evaluate(paper_exact, rng.uniform(0, 1600), x)["xdot"]
            for axis in "uqr":
                assert sign * xdot[names.index(f"S_{axis}")] < 0


def test_record_every(on_spiral):
    sc = on_spiral.updated({"integrator": {"t_final": 10.05}})
    ds = auvsim.simulate(sc, record_every=100, chunk_steps=333)
    t = ds["time"].values
    # every 100th step, and the final state at 10.05 s
    np.testing.assert_allclose(t, np.r_[np.arange(0.0, 10.01, 1.0), 10.05], atol=1e-9)
    full = auvsim.simulate(sc)
    np.testing.assert_array_equal(ds["x"].values[:-1], full["x"].values[::100])
    assert ds["x"].values[-1] == full["x"].values[-1]


def test_chunking_does_not_change_the_result(on_spiral):
    sc = on_spiral.updated({"integrator": {"t_final": 5.0}})
    a = auvsim.simulate(sc, chunk_steps=7)
    b = auvsim.simulate(sc, chunk_steps=5000)
    for name in ("x", "psi", "S_r", "tau_u", "decoupling_det"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


def test_evaluate_reports_named_quantities(paper_exact):
    out = auvsim.evaluate(paper_exact, 0.0, paper_exact.initial_state())
    # docs/law.md §5: from the paper_exact's initial condition the exact law asks for q_d, r_d
    # near 10 rad/s and tau_u near -2100 N.
    assert 9.0 < out["q_d"] < 11.5 and 9.0 < out["r_d"] < 11.5
    assert -2300 < out["tau"][0] < -1900
    assert out["tau"].shape == (3,) and out["tau_applied"].shape == (3,)
    assert out["xdot"].shape == (len(auvsim.STATE_NAMES),)
    # xdot of the estimates is e_i / c_i (docs/law.md §4)
    i = auvsim.STATE_NAMES.index("what_q")
    assert out["xdot"][i] == pytest.approx(out["e_q"] / paper_exact.controller.c[1])
    for key in ("e_x", "e_y", "e_z", "e_theta", "e_psi", "e_u", "e_q", "e_r", "e_alpha", "e_beta", "u_d"):
        assert np.isfinite(out[key])
    with pytest.raises(ValueError, match="entries"):
        auvsim.evaluate(paper_exact, 0.0, [0.0, 1.0])


@pytest.mark.parametrize("name, changes", [
    ("paper_remedied", {"integrator": {"t_final": 120.0}}),  # completes; the shaped start, then split rows
    ("paper_exact", {}),  # ends with an event
    ("paper_remedied", {"sensors": {"enabled": True}, "integrator": {"t_final": 50.0}}),
    ("remus100", {"integrator": {"t_final": 150.0}}),  # the REMUS 100's channels: roll, speed, actuators
])
def test_metrics_without_a_dataset_equal_the_metrics_of_the_dataset(name, changes):
    sc = auvsim.load_scenario(name).updated(changes)
    want = metrics.compute(auvsim.simulate(sc), sc)
    got = simulation.simulate_metrics(sc)
    assert want["completed"] == (name != "paper_exact")
    assert got == want | {"wall_time_s": got["wall_time_s"]}


def test_a_metrics_only_monitor_keeps_what_the_metrics_need_and_refuses_the_rest():
    from auvsim.core import monitor  # noqa: PLC0415

    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 20.0}})
    full = monitor.Monitor(sc)
    part = monitor.Monitor(sc, metrics.MONITOR_STATISTICS)
    assert part.accumulated.sum() < full.accumulated.sum() == full.accumulated.size
    run = simulation._execute(sc, None, simulation.MAX_RECORD_EVERY, False, "auto", 1000,
                              statistics=metrics.MONITOR_STATISTICS)
    mon, ds = run.state.monitor, auvsim.simulate(sc)
    dense = monitor.Monitor.from_dataset(ds)
    # where both accumulate, the statistics are the full monitor's; elsewhere they are NaN
    np.testing.assert_array_equal(mon.stats[:, mon.accumulated], dense.stats[:, mon.accumulated])
    assert np.isnan(mon.stats[:, ~mon.accumulated]).all()
    assert mon.maximum("E") == dense.maximum("E")
    with pytest.raises(ValueError, match="did not accumulate the sum of E"):
        mon.total("E")
    with pytest.raises(ValueError, match="unknown monitor statistics"):
        monitor.statistic_ranges(mon.aux.names, {"median": ("E",)})
    np.testing.assert_array_equal(monitor.statistic_ranges(("a", "b_1", "c", "b_2"), {"max": ("b_*",), "sum": ("c",)}),
                                  [[1, 4], [0, 0], [2, 3], [0, 0]])
