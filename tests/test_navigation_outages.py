"""A sensor lost for stretches of a run (docs/navigation.md §7.3): ``[sensors] velocity_outages`` (bottom lock
lost) and ``position_outages`` (the fix lost). The sensor error is NaN there, and the loop takes no sample: the
controller holds the last one, the filter fuses none and predicts through the gap.
"""

import math

import numpy as np
import pytest

import auvsim
from auvsim.exceptions import ScenarioError
from auvsim.navigation import replay as R
from auvsim.signals import environment
from derivation.layout import NAV_STATES

OUTAGE = (30.0, 60.0)


def _scenario(t_final=80.0, **navigation):
    return auvsim.load_scenario("paper_remedied_navigated").updated({
        "sensors": {"velocity_outages": [list(OUTAGE)], "position_outages": [[10.0, 15.0], [70.0, 75.0]]},
        "navigation": {"filter": "model_aided", **navigation}, "integrator": {"t_final": t_final}})


@pytest.fixture(scope="module")
def lost():
    sc = _scenario()
    return sc, auvsim.simulate(sc, record_every=1, progress=False)


def test_the_sensor_errors_are_nan_where_the_sensor_is_lost():
    sc = _scenario()
    names = sc.layouts.exo.group_names("noise")
    t = np.arange(0.0, 80.0, sc.integrator.h / 2)
    rows = environment.noise_process(sc.sensors, 0, sc.integrator.h / 2, names).rows(0, t)
    inside = (t >= OUTAGE[0]) & (t < OUTAGE[1])
    for n in ("u", "v", "w"):
        column = rows[:, names.index(f"noise_{n}")]
        assert np.isnan(column[inside]).all() and np.isfinite(column[~inside]).all(), n
    x = rows[:, names.index("noise_x")]
    assert np.isnan(x[(t >= 10) & (t < 15)]).all() and np.isnan(x[(t >= 70) & (t < 75)]).all()
    assert np.isfinite(rows[:, names.index("noise_z")]).all()
    # the sections' own test of a time
    assert sc.sensors.lost("velocity", [29.99, 30.0, 59.99, 60.0]).tolist() == [False, True, True, False]
    assert not sc.sensors.lost("depth", [30.0]).any()


def test_no_sample_and_no_update_while_lost(lost):
    sc, ds = lost
    t = ds["time"].values
    inside = (t >= OUTAGE[0]) & (t < OUTAGE[1])
    nis = ds["nis_velocity"].values
    assert not np.isfinite(nis[inside]).any()
    assert np.isfinite(nis[(t >= 1.0) & (t < OUTAGE[0])]).sum() == 5 * 29
    assert np.isfinite(nis[(t >= OUTAGE[1]) & (t < 70.0)]).sum() == 5 * 10  # it resumes
    # the held sample: the last one before the gap
    raw = ds["raw_u"].values
    assert len(np.unique(raw[inside])) == 1 and raw[inside][0] == raw[np.flatnonzero(inside)[0] - 1]
    # the velocity's variance grows through the gap (slowly: the model-aided process carries the velocity, and the
    # fixes bound it through their correlation) and falls at the first sample after it
    sd = np.sqrt(ds["nav_var_u"].values)
    assert sd[inside][-1] > 1.5 * sd[np.flatnonzero(inside)[0] - 1]
    assert sd[np.flatnonzero(t >= OUTAGE[1])[0]] < 0.9 * sd[inside][-1]
    nis_x = ds["nis_position"].values
    assert not np.isfinite(nis_x[(t >= 10) & (t < 15)]).any() and not np.isfinite(nis_x[(t >= 70) & (t < 75)]).any()


def test_the_loop_filter_is_the_replayed_filter_through_the_gaps(lost):
    sc, ds = lost
    r = R.replay(ds, sc, sc.navigation.noise(sc.sensors))
    estimate = np.column_stack([ds[f"nav_{n}"].values for n in NAV_STATES])[::5][:len(r.time)]
    np.testing.assert_allclose(estimate, r.estimate, rtol=0, atol=1e-9)
    assert len(r.nis["velocity"]) == np.isfinite(ds["nis_velocity"].values).sum()


def test_the_compiled_loop_is_the_casadi_loop_through_a_gap():
    sc = _scenario(t_final=31.0).updated({"sensors": {"velocity_outages": [[30.5, 40.0]]}})
    compiled, casadi = (auvsim.simulate(sc, record_every=1, backend=b, progress=False) for b in ("compiled", "casadi"))
    for name in ("x", "u", "raw_u", "nav_u", "nav_var_u", "nis_velocity", "tau_u"):
        np.testing.assert_allclose(compiled[name].values, casadi[name].values, rtol=1e-12, atol=1e-12, err_msg=name)


def test_no_outage_changes_nothing():
    base = auvsim.load_scenario("paper_remedied_navigated").updated({"integrator": {"t_final": 20.0}})
    a = auvsim.simulate(base, record_every=1, progress=False)
    b = auvsim.simulate(base.updated({"sensors": {"velocity_outages": [[500.0, 600.0]]}}), record_every=1,
                        progress=False)
    for name in ("x", "nav_u", "tau_q"):
        np.testing.assert_array_equal(a[name].values, b[name].values)


@pytest.mark.parametrize("value, words", [
    ([[60.0, 30.0]], "[0]: starts at 60 and stops at 30"),
    ([[0.0, 50.0], [40.0, 60.0]], "[1]: starts at 40, before the pair before it stops (50)"),
    ([[0.0, math.inf]], "[0][1]"),
    ([30.0, 60.0], "[0]: expected a list of 2 numbers"),
    ("30-60", "expected a list of [start, stop] pairs"),
])
def test_bad_outages_name_the_key(value, words):
    with pytest.raises(ScenarioError) as info:
        auvsim.load_scenario("paper_remedied_navigated").updated({"sensors": {"velocity_outages": value}})
    assert "sensors.velocity_outages" in str(info.value) and words in str(info.value), str(info.value)


def test_the_navigation_figure_marks_the_gaps(lost):
    from auvsim.outputs import plots  # noqa: PLC0415

    sc, ds = lost
    fig = plots.navigation_figures(ds, sc)["navigation"]
    try:
        labels = [t.get_text() for t in fig.axes[0].texts]
        assert labels.count("DVL lost") == 1 and labels.count("fix lost") == 2
        spans = [p for p in fig.axes[-1].patches if p.get_facecolor()[:3] == (0.85, 0.85, 0.85)]
        assert len(spans) == 3
    finally:
        plots.plt.close(fig)


def test_an_outage_from_the_start_is_refused():
    """The controller and the filter start from the sensors' first samples (a hold of zeros otherwise)."""
    with pytest.raises(ScenarioError) as info:
        auvsim.load_scenario("paper_remedied_navigated").updated({"sensors": {"position_outages": [[0.0, 3.0]]}})
    assert "sensors.position_outages[0]" in str(info.value) and "at or before the run's start" in str(info.value)
