"""The ocean around the vehicle: currents, disturbances, waves, sensors, actuators (docs/environment.md)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim import manifest
from auvsim.exceptions import ScenarioError
from auvsim.manifest import HOLD, STATE
from auvsim.signals import environment

REFERENCE = json.loads((Path(__file__).parent / "reference" / "pre_environment_states.json").read_text())


@pytest.mark.parametrize("name", sorted(REFERENCE["runs"]))
def test_still_water_is_bitwise_the_previous_loop(name):
    """Zero current, no noise, no lags: the trajectories of the build before the ocean loop (stored)."""
    ds = auvsim.simulate(name)
    want = REFERENCE["runs"][name]
    states = np.column_stack([ds[n].values for n in REFERENCE["state_names"]])
    assert len(states) == want["rows"]
    assert [v.hex() for v in states[-1]] == want["final_state"]
    assert [v.hex() for v in states[min(1000, len(states) - 1)]] == want["state_at_row_1000"]


def test_the_ocean_loop_with_everything_off_is_the_still_loop():
    a = auvsim.simulate("paper_remedied", t_final=300.0)
    sc = auvsim.load_scenario("paper_remedied").updated({"current": {"type": "constant", "speed": 0.0},
                                                          "integrator": {"t_final": 300.0}})
    b = auvsim.simulate(sc)
    assert b.attrs["variant"] == "remedy_bio_ocean" != a.attrs["variant"]
    for n in auvsim.STATE_NAMES:
        np.testing.assert_array_equal(a[n].values, b[n].values, err_msg=n)


def _drifting(current, heading_deg=30.0, t_final=100.0):
    """At rest relative to the water: level, no input, no disturbance, absolute velocity = current."""
    sc = auvsim.load_scenario("on_spiral")
    v_c = environment.direction_vector(current["speed"], current["direction_deg"], current["vertical_deg"])
    psi = math.radians(heading_deg)
    R = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]])
    nu = R.T @ v_c
    return sc.updated({
        "current": {"type": "constant", **current},
        "initial": {"attitude_deg": [0.0, heading_deg], "velocity": [*nu, 0.0, 0.0]},
        "disturbance": {"constant": [0.0] * 5}, "limits": {"tau_max": [1e-300] * 3},
        "events": {"det_threshold": 0.0, "det_sign_change": False}, "integrator": {"t_final": t_final}}), v_c


@pytest.mark.parametrize("current", [
    {"speed": 0.3, "direction_deg": 60.0, "vertical_deg": 0.0},
    {"speed": 0.5, "direction_deg": -135.0, "vertical_deg": 10.0},
])
def test_a_vehicle_at_rest_in_the_water_drifts_with_the_current(current):
    sc, v_c = _drifting(current)
    ds = auvsim.simulate(sc, record_every=1000)
    p0 = np.array(sc.initial.position)
    p = np.array([ds[n].values[-1] for n in "xyz"])
    np.testing.assert_allclose(p, p0 + v_c * 100.0, rtol=0, atol=1e-9)
    assert np.max(np.abs(ds["u_r"].values)) < 1e-12 and abs(ds["theta"].values[-1]) < 1e-12
    np.testing.assert_allclose([ds[f"current_{a}"].values[-1] for a in "ned"], v_c, atol=1e-15)


def test_a_neutrally_buoyant_hull_at_rest_in_accelerating_water_follows_it():
    """The Froude-Krylov force (issue 22): a current that accelerates uniformly, v_c = a t (north, east),
    and a hull at rest relative to the water.  The pressure gradient that accelerates the water pushes the
    hull with rho V a = m a (the paper's vehicle is neutrally buoyant), so it follows the water exactly:
    u'/a_c = 1 (it was 1 - m/m11 = 0.1395 and v'/a_c = 1 - m/m22 = 0.3019 without the force), and over
    60 s it stays at rest relative to the water and travels a t^2 / 2."""
    a = np.array([0.01, -0.004, 0.0])
    sc = auvsim.load_scenario("on_spiral").updated({
        "current": {"type": "expression", "n": f"{a[0]}*t", "e": f"{a[1]}*t"},
        "initial": {"attitude_deg": [0.0, 30.0], "velocity": [0.0] * 5},
        "disturbance": {"constant": [0.0] * 5}, "limits": {"tau_max": [1e-300] * 3},
        "events": {"det_threshold": 0.0, "det_sign_change": False}, "integrator": {"t_final": 60.0}})
    psi = math.radians(30.0)
    R = np.array([[math.cos(psi), -math.sin(psi), 0.0], [math.sin(psi), math.cos(psi), 0.0], [0.0, 0.0, 1.0]])
    a_body = R.T @ a
    xdot = auvsim.evaluate(sc, 0.0, sc.initial_state())["xdot"]
    names = list(auvsim.STATE_NAMES)
    assert xdot[names.index("u")] / a_body[0] == pytest.approx(1.0, rel=1e-12)
    assert xdot[names.index("v")] / a_body[1] == pytest.approx(1.0, rel=1e-12)
    ds = auvsim.simulate(sc, record_every=100)
    assert np.max(np.abs(ds["u_r"].values)) < 1e-12 and np.max(np.abs(ds["v_r"].values)) < 1e-12
    p0 = np.array(sc.initial.position)
    np.testing.assert_allclose([ds[n].values[-1] for n in "xyz"], p0 + a * 60.0**2 / 2, rtol=0, atol=1e-9)


@pytest.mark.parametrize("current, uniform", [
    ({"type": "gauss_markov", "speed": 0.3, "speed_std": 0.1, "speed_time_constant": 20.0}, True),
    ({"type": "expression", "n": "0.01*t", "e": "0.1*sin(0.05*t)"}, True),
    ({"type": "profile", "surface_speed": 0.5, "water_depth": 80.0}, False),
])
def test_the_waters_acceleration_is_its_rate_only_when_it_is_uniform(current, uniform):
    """The exogenous group current_acceleration (the Froude-Krylov force's): the rate of a current
    uniform in space; zero for a steady horizontal depth profile, whose rate along the dive is not."""
    sc = auvsim.load_scenario("paper_remedied").updated({"current": current, "integrator": {"t_final": 200.0}})
    t = np.linspace(0.0, 200.0, 401)
    exo = sc.exo(t)
    rate, acceleration = exo[:, manifest.EXO.slice("current_rate")], exo[:, manifest.EXO.slice("current_acceleration")]
    if uniform:
        np.testing.assert_array_equal(acceleration, rate)
    else:
        assert np.max(np.abs(rate)) > 1e-4 and np.max(np.abs(acceleration)) == 0.0


def test_gauss_markov_statistics():
    """Sample mean, variance and correlation time of the exactly discretised process."""
    dt, T, std = 0.05, 20.0, 0.4
    g = environment.GaussMarkov(np.random.default_rng(7), dt, [1.0], [std], [T])
    x = g.samples(0, 400_000)[:, 0]  # 20 000 s, a thousand correlation times
    assert abs(x.mean() - 1.0) < 4 * std * math.sqrt(2 * T / (len(x) * dt))
    assert x.std() == pytest.approx(std, rel=0.05)
    lag = int(T / dt)
    rho = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert rho == pytest.approx(math.exp(-1.0), abs=0.05)


def test_gauss_markov_chunks_give_the_same_realisation():
    whole = environment.GaussMarkov(np.random.default_rng(3), 0.005, [0.0, 2.0], [1.0, 0.1], [5.0, 50.0])
    parts = environment.GaussMarkov(np.random.default_rng(3), 0.005, [0.0, 2.0], [1.0, 0.1], [5.0, 50.0])
    a = whole.samples(0, 3001)
    b = np.concatenate([parts.samples(0, 1001), parts.samples(1000, 1001)[1:], parts.samples(2000, 1001)[1:]])
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("spectrum", ["pierson_moskowitz", "jonswap"])
def test_wave_spectrum_variance_is_its_zeroth_moment(spectrum):
    hs, tp = 2.0, 8.0
    waves = environment.WaveField(np.random.default_rng(1), spectrum, hs, tp, 30.0, 400)
    m0 = hs**2 / 16
    assert waves.variance() == pytest.approx(m0, rel=0.03)  # the components hold the spectrum's m0
    t = np.arange(0.0, 20_000.0, 0.5)
    eta = waves.elevation(t)
    assert eta.var() == pytest.approx(waves.variance(), rel=0.05)  # and a realisation samples it
    assert 4 * eta.std() == pytest.approx(hs, rel=0.05)


def test_wave_loads_decay_with_depth():
    """Each component's orbital acceleration decays as exp(-k z); the loads of a spectrum between the
    decay of its longest and of its shortest component."""
    one = environment.WaveField(np.random.default_rng(1), "pierson_moskowitz", 2.0, 8.0, 0.0, 1)
    t = np.linspace(0.0, 50.0, 20001)
    a2 = one.orbital_acceleration(t, np.zeros_like(t), np.zeros_like(t), np.full_like(t, 2.0))
    a30 = one.orbital_acceleration(t, np.zeros_like(t), np.zeros_like(t), np.full_like(t, 30.0))
    for shallow, deep in zip(a2, a30):
        np.testing.assert_allclose(deep, shallow * math.exp(-one.k[0] * 28.0), rtol=1e-12, atol=1e-15)
    sc = auvsim.load_scenario("paper_remedied")
    section = sc.disturbance.__class__(waves="jonswap", significant_height=2.0, peak_period=8.0,
                                       constant=(0.0,) * 5)
    loads = environment.disturbance_process(section, 1, 0.005, sc)
    t = np.linspace(0.0, 400.0, 8001)
    jet = np.zeros((len(t), 12))
    jet[:, 3] = 1.0  # heading north at 1 m/s
    std = {}
    for z in (2.0, 30.0):
        jet[:, 2] = z
        std[z] = loads.deterministic(t, jet)[:, 0].std()
    ratio = std[30.0] / std[2.0]
    k = loads.waves.k
    assert math.exp(-k.max() * 28.0) < ratio < math.exp(-k.min() * 28.0)
    assert std[2.0] > 10.0  # surge loads of tens of newtons near the surface in Hs = 2 m


def _step_response(T, rate=math.inf):
    sc = auvsim.load_scenario("on_spiral").updated({
        "actuators": {"enabled": True, "time_constant": [T, T, T], "rate_limit": [rate, rate, rate]},
        "integrator": {"t_final": 5 * T}})
    # a held demand: the zero-order hold at the first step, then held for the whole run
    return sc


def test_actuator_lag_follows_one_minus_exp():
    """A step demand through the lag gives 1 - exp(-t/T) to RK4 accuracy."""
    from auvsim import manifest  # noqa: PLC0415
    from auvsim.core import backend  # noqa: PLC0415

    T = 0.5
    sc = _step_response(T)
    be = backend.get_backend("compiled")
    x = sc.initial_state()
    hold = np.zeros(len(HOLD))
    hold[HOLD.index("hold")] = 1.0
    hold[HOLD.slice("tau")] = [100.0, 10.0, -20.0]  # the demand: a step at t = 0
    p = sc.param_vector()
    p[auvsim.manifest.PARAM.slice("limits")] = 1e9
    rows = auvsim.core.exogenous.ExoRows(sc, 250)
    exo = rows.rows(0, 250)
    rec_x, rec_y = np.empty((251, len(STATE))), np.empty((251, len(manifest.OUTPUT)))
    settings = sc.run_inputs.settings.copy()  # no event but the model's domain
    for name, value in (("theta_limit", 1.5), ("det_threshold", 0.0), ("det_sign_change", 0.0)):
        settings[sc.layouts.loop.index(name)] = value
    done, code, n = be.rollout(variant=sc.run_inputs.variant_index, settings=settings, p=p, x=x, hold=hold,
                               det_prev=np.zeros(1), n_steps=250, step0=0, record_every=1, rec_x=rec_x, rec_y=rec_y,
                               rows=exo)
    t = np.arange(n) * 0.01
    got = rec_x[:n, STATE.slice("actuator")]
    want = np.outer(1 - np.exp(-t / T), [100.0, 10.0, -20.0])
    assert done == 250 and np.max(np.abs(got - want)) < 1e-8 * 100


def test_actuator_rate_limit_holds():
    sc = auvsim.load_scenario("paper_remedied").updated({
        "actuators": {"enabled": True, "time_constant": [0.2, 0.2, 0.2], "rate_limit": [50.0, 20.0, 40.0]},
        "integrator": {"t_final": 60.0}})
    ds = auvsim.simulate(sc)
    for a, rate in zip("uqr", (50.0, 20.0, 40.0)):
        slope = np.abs(np.diff(ds[f"tau_act_{a}"].values)) / 0.01
        assert slope.max() <= rate * (1 + 1e-9) and slope.max() > 0.9 * rate  # the limit is reached and held


def test_sensors_sample_hold_and_add_their_errors():
    sc = auvsim.load_scenario("paper_remedied").updated({"sensors": {"enabled": True}, "integrator": {"t_final": 10.0},
                                                    "scenario": {"seed": 11}})
    ds = auvsim.simulate(sc)
    assert ds.attrs["variant"].endswith("_ocean")
    # the position fix is held for a second (1 Hz), the DVL for 0.2 s
    meas_x = ds["meas_x"].values
    assert np.all(meas_x[1:100] == meas_x[0]) and meas_x[100] != meas_x[99]
    assert len(np.unique(ds["meas_u"].values[:100])) == 5
    err = ds["meas_x"].values[::100] - ds["x"].values[::100]
    assert 0.1 < np.std(err) < 2.0  # white 0.5 m + bias 0.5 m
    assert ds.attrs["completed"] == 1
    assert "meas_err_x" in ds["channel"].values


def test_same_seed_same_run_another_seed_another():
    base = auvsim.load_scenario("paper_remedied").updated({
        "sensors": {"enabled": True}, "current": {"type": "gauss_markov", "speed": 0.3},
        "disturbance": {"gauss_markov_std": [2.0, 1.0, 1.0, 0.2, 0.2], "waves": "jonswap"},
        "integrator": {"t_final": 200.0}})
    a = auvsim.simulate(base.updated({"scenario": {"seed": 5}}))
    b = auvsim.simulate(base.updated({"scenario": {"seed": 5}}), chunk_steps=777)
    c = auvsim.simulate(base.updated({"scenario": {"seed": 6}}))
    for n in ("x", "psi", "tau_r", "current_n", "omega_u", "meas_x"):
        np.testing.assert_array_equal(a[n].values, b[n].values, err_msg=n)
    assert not np.array_equal(a["x"].values, c["x"].values)
    assert not np.array_equal(a["current_n"].values, c["current_n"].values)


@pytest.mark.parametrize("changes, key", [
    ({"actuators": {"time_constant": [-0.1, 0.1, 0.1]}}, "actuators.time_constant[0]"),
    ({"sensors": {"position_std": [-1.0, 0.5]}}, "sensors.position_std[0]"),
    ({"disturbance": {"waves": "jonswap", "peak_period": 0.0}}, "disturbance.peak_period"),
    ({"sensors": {"enabled": True, "velocity_rate_hz": 3.0}}, "sensors.velocity_rate_hz"),
    ({"current": {"type": "constant", "speed": -0.2}}, "current.speed"),
    ({"current": {"type": "gauss_markov", "speed": 2.0, "speed_max": 1.0}}, "current.speed"),
    ({"current": {"type": "whirlpool"}}, "current.type"),
    ({"current": {"type": "constant", "radius": 3.0}}, "current.radius"),
    ({"current": {"type": "expression", "n": "__import__('os')"}}, "current.n"),
])
def test_bad_environment_settings_give_one_line(changes, key):
    with pytest.raises(ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
        auvsim.load_scenario("paper_remedied").updated(changes)


def test_metrics_report_the_current_and_the_measurement_error():
    sc = auvsim.load_scenario("paper_remedied").updated({
        "current": {"type": "constant", "speed": 0.2}, "sensors": {"enabled": True},
        "integrator": {"t_final": 100.0}})
    ds = auvsim.simulate(sc)
    from auvsim.core import metrics  # noqa: PLC0415

    m = metrics.compute(ds, sc)
    assert m["environment"]["current_speed_mean"] == pytest.approx(0.2, rel=1e-9)
    assert 0.1 < m["environment"]["measurement_error_rms"]["x"] < 2.0
    # the error the controller sees includes the staleness of a held sample (DVL at 5 Hz), not only noise
    assert 0.01 < m["environment"]["measurement_error_rms"]["u"] < m["environment"]["measurement_error_rms"]["x"] / 2
