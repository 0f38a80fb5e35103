"""The paper's law on the REMUS 100 (docs/remus100.md, docs/remus100_study.md): the closed loop as run.

* The compiled REMUS variants equal the same CasADi functions in-process (relative 1e-12, 1000 steps).
* The law reads the 5-DOF part of the state only: roll and its rate change nothing it commands.
* Ideal forces: the actuator states stay put and the plant receives exactly the limited demand.
* Fins: the record keeps the demand, the allocation, the limited commands, the actuator outputs and
  the forces they produce; the allocation inverts the actuator maps (checked with the plant's own
  functions), commands stay within the limits, the actuators within their rate limits.
* Scenario files: what the REMUS family does not have is refused with one clear line; the
  controller's model is the derived 5-DOF one; the built-in limits are the actuators' at 1 m/s.
"""

import math

import casadi as ca
import numpy as np
import pytest

import auvsim
from auvsim.commands import cli
from auvsim.core import metrics
from auvsim.core.backend import CasadiBackend
from auvsim.exceptions import ScenarioError
from derivation import remus100 as R
from derivation import remus100_parameters as RP

BUILTINS = ("remus100", "remus100_fins", "remus100_exact", "remus100_fins_exact")


def short(name, t_final=10.0, **changes):
    return auvsim.load_scenario(name).updated({"integrator": {"t_final": t_final}, **changes})


def _close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.nanmax(np.abs(a), axis=0), 1e-3)
    worst = np.max(np.abs(a - b) / scale)
    assert worst <= rtol, f"largest relative difference {worst:.3g}"


@pytest.mark.parametrize("name", BUILTINS)
def test_compiled_rollout_equals_casadi_in_process(name):
    sc = short(name)
    assert sc.layouts.family == "remus100" and sc.variant.startswith("remus100_")
    compiled = auvsim.simulate(sc, backend="compiled", chunk_steps=300)
    reference = auvsim.simulate(sc, backend=CasadiBackend(), chunk_steps=1000)
    assert compiled.attrs["steps_done"] == reference.attrs["steps_done"] == 1000
    assert compiled.attrs["family"] == "remus100"
    for names in (sc.layouts.state.names, sc.layouts.output.names):
        _close(np.column_stack([compiled[n].values for n in names]), np.column_stack([reference[n].values for n in names]))
    plant = np.column_stack([compiled[n].values for n in sc.layouts.state.group_names("plant")])
    assert np.max(np.ptp(plant, axis=0)) > 0.5  # it moved
    np.testing.assert_allclose(compiled["monitor_stats"].values, reference["monitor_stats"].values, rtol=1e-11,
                               atol=1e-12)


@pytest.mark.parametrize("name", ("remus100", "remus100_fins_exact"))
def test_the_law_does_not_see_roll(name):
    """The paper's law reads x, y, z, theta, psi, u, v, w, q, r; phi and p are the plant's alone."""
    sc = auvsim.load_scenario(name)
    x = sc.initial_state() + 0.05
    a = auvsim.evaluate(sc, 3.0, x)
    rolled = x.copy()
    rolled[sc.layouts.state.indices(["phi", "p"])] = [0.4, -0.3]
    b = auvsim.evaluate(sc, 3.0, rolled)
    np.testing.assert_array_equal(a["tau"], b["tau"])
    assert not np.array_equal(a["xdot"], b["xdot"])  # but the plant does


def test_ideal_forces_apply_the_limited_demand():
    sc = short("remus100", t_final=1100.0)  # through corner b
    ds = auvsim.simulate(sc, record_every=10)
    limits = sc.limits.tau_max
    for j, axis in enumerate("uqr"):
        np.testing.assert_array_equal(ds[f"tau_{axis}"].values,
                                      np.clip(ds[f"tau_{axis}_demand"].values, -limits[j], limits[j]))
    for j in (1, 2):  # the fins' moments bind (the thrust does not)
        assert np.max(np.abs(ds[f"tau_{'uqr'[j]}_cmd"].values)) > limits[j]
    np.testing.assert_array_equal(ds["X_act"].values, ds["tau_u"].values)
    np.testing.assert_array_equal(ds["N_act"].values, ds["tau_r"].values)
    for name in ("Y_act", "Z_act", "K_act"):
        assert not np.any(ds[name].values)
    for name in ("n_act", "delta_s_act", "delta_r_act"):  # the actuators stay where they start
        assert not np.any(ds[name].values)


@pytest.fixture(scope="module")
def fins_run():
    sc = short("remus100_fins", t_final=120.0)
    return sc, auvsim.simulate(sc, record_every=5)


def test_fins_record_the_demand_the_commands_and_what_the_actuators_produce(fins_run):
    sc, ds = fins_run
    p = dict(zip(sc.layouts.param.names, sc.param_vector()))
    limits = {"n": p["n_max"], "delta_s": p["delta_s_max"], "delta_r": p["delta_r_max"]}
    rates = {"n": p["n_rate_max"], "delta_s": p["delta_s_rate_max"], "delta_r": p["delta_r_rate_max"]}
    dt = float(np.diff(ds["time"].values)[0])
    for a in ("n", "delta_s", "delta_r"):
        alloc, cmd, act = ds[f"{a}_alloc"].values, ds[f"{a}_cmd"].values, ds[f"{a}_act"].values
        np.testing.assert_array_equal(cmd, np.clip(alloc, -limits[a], limits[a]))
        assert np.all(np.abs(act) <= limits[a] * (1 + 1e-12))
        assert np.max(np.abs(np.diff(act))) <= rates[a] * dt * (1 + 1e-9)
        assert np.any(np.abs(alloc) > limits[a]) and np.any(np.abs(alloc) < limits[a])  # both regimes seen
    # the forces applied are those the actuator states produce, at the relative velocity (the plant's own maps)
    values = {k: ca.DM(v) for k, v in RP.values().items()}
    rows = np.linspace(0, ds.sizes["time"] - 1, 40).astype(int)
    for i in rows:
        nu_r = ca.DM([float(ds[n][i]) for n in ("u", "v", "w", "p", "q", "r")])
        produced = np.array(ca.evalf(R.actuator_forces(float(ds["n_act"][i]), float(ds["delta_r_act"][i]),
                                                       float(ds["delta_s_act"][i]), nu_r, values))).ravel()
        got = [float(ds[f"{f}_act"][i]) for f in "XYZKMN"]
        np.testing.assert_allclose(got, produced, rtol=1e-12, atol=1e-12)
        # and the allocation inverts the maps at the speed it sees (above the speed floor)
        if float(ds["U_r"][i]) > RP.values()["U_alloc_min"]:
            again = np.array(ca.evalf(R.actuator_forces(float(ds["n_alloc"][i]), float(ds["delta_r_alloc"][i]),
                                                        float(ds["delta_s_alloc"][i]), nu_r, values))).ravel()
            want = [float(ds[f"tau_{a}_demand"][i]) for a in "uqr"]
            np.testing.assert_allclose(again[[0, 4, 5]], want, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(ds["tau_q"].values, ds["M_act"].values)
    # a fin moment brings its side force, and the propeller its roll torque
    assert np.any(ds["Y_act"].values != 0) and np.any(ds["K_act"].values != 0)


def test_metrics_of_a_remus_run(fins_run):
    sc, ds = fins_run
    m = metrics.compute(ds, sc)
    a = m["actuators"]
    assert a["delta_r"]["limit"] == pytest.approx(20.0) and a["n"]["limit"] == pytest.approx(1525.0)
    assert a["delta_r"]["peak_output"] <= 20.0 + 1e-9 < a["delta_r"]["peak_allocated"]
    assert a["delta_r"]["time_saturated_s"] > 0
    assert a["roll_max_deg"] == pytest.approx(np.degrees(np.max(np.abs(ds["phi"].values))), rel=0.05)
    flat = metrics.flatten(m)
    assert set(metrics.METRIC_INFO) >= set(flat) >= {"roll_max_deg", "delta_r_time_saturated_s"}
    # no sensors: the law reads the true state (roll and its rate too, which it does not use)
    assert m["environment"]["measurement_error_rms"] == dict.fromkeys(metrics.SEEN_STATES, 0.0)
    paper = metrics.compute(auvsim.simulate(short("paper_remedied", t_final=1.0)), short("paper_remedied"))
    assert "actuators" not in paper and "roll_max_deg" not in metrics.flatten(paper)


def test_the_controllers_model_is_derived_from_the_six_dof_one():
    sc = auvsim.load_scenario("remus100")
    derived = R.paper_model_parameters(RP.values(), 1.0)
    assert sc.model_vehicle == pytest.approx(derived, rel=1e-15)
    faster = sc.updated({"plant": {"model_speed": 1.5, "parameters": {"munk_factor": 1.0}},
                         "controller": {"model": {"m11": 40.0}}})
    p = dict(zip(faster.layouts.param.names, faster.param_vector()))
    assert p["model_m11"] == 40.0 and p["plant_munk_factor"] == 1.0
    assert p["model_Z_w"] == pytest.approx(R.paper_model_parameters({**RP.values(), "munk_factor": 1.0}, 1.5)["Z_w"])
    assert p["delta_r_max"] == pytest.approx(math.radians(20.0))


def test_the_builtin_limits_are_the_actuators_at_one_metre_per_second():
    """remus100.toml: tau_max is what the propeller (1525 rpm) and the fins (20 deg) give at 1 m/s."""
    sc = auvsim.load_scenario("remus100")
    values = {k: ca.DM(v) for k, v in RP.values().items()}
    nu = ca.DM([1.0, 0, 0, 0, 0, 0])

    def forces(n, dr, ds):
        return np.array(ca.evalf(R.actuator_forces(n, dr, ds, nu, values))).ravel()

    limit = math.radians(20.0)
    produced = (forces(1525.0, 0, 0)[0], -forces(0, 0, limit)[4], forces(0, limit, 0)[5])
    assert sc.limits.tau_max == pytest.approx(produced, rel=5e-3)


BAD = {
    "vehicle": ({"plant": {"model": "remus100"}, "vehicle": {"m11": 30.0}}, "vehicle.m11", "does not use"),
    "actuators": ({"plant": {"model": "remus100"}, "actuators": {"enabled": True}}, "actuators.enabled", "fins"),
    "fins_on_paper": ({"plant": {"inputs": "fins"}}, "plant.inputs", "generalised forces only"),
    "parameters_on_paper": ({"plant": {"parameters": {"munk_factor": 1.0}}}, "plant.parameters", "model is"),
    "unknown_parameter": ({"plant": {"model": "remus100", "parameters": {"m11": 1.0}}}, "plant.parameters.m11",
                          "not a REMUS 100 parameter"),
    "bad_model": ({"plant": {"model": "remus"}}, "plant.model", "paper, remus100"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_what_the_remus_family_lacks_is_refused(tmp_path, capsys, case):
    import tomli_w  # noqa: PLC0415

    table, key, words = BAD[case]
    path = tmp_path / f"{case}.toml"
    path.write_text(tomli_w.dumps(table))
    with pytest.raises(ScenarioError) as info:
        auvsim.load_scenario(path)
    assert key in str(info.value) and words in str(info.value), str(info.value)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "Traceback" not in capsys.readouterr().err


def test_a_current_acts_through_the_relative_velocity():
    sc = short("remus100_fins", t_final=20.0, current={"type": "constant", "speed": 0.3, "direction_deg": 90.0})
    assert sc.variant == "remus100_fins_remedy_bio"  # the REMUS plant takes the current in every variant
    ds = auvsim.simulate(sc, record_every=100)
    assert float(np.max(np.abs(ds["u_r"].values - ds["u"].values))) > 0.01
    np.testing.assert_allclose(np.hypot(ds["current_n"].values, ds["current_e"].values), 0.3)


def test_auvsim_run_remus100_writes_the_actuator_figure(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", "remus100_fins", "--t-final", "30", "--record-every", "10", "--out", str(out),
                     "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "REMUS 100 six-DOF plant with its fins and propeller" in printed
    for name in ("result.nc", "metrics.json", "actuators.png", "inputs.png", "path_xy.png"):
        assert (out / name).stat().st_size > 1000, name
    saved = auvsim.core.results.load(out / "result.nc")
    assert saved.attrs["family"] == "remus100" and "delta_r_act" in saved
    assert metrics.compute(saved, auvsim.load_scenario("remus100_fins"))["actuators"]["n"]["limit"] == 1525.0
