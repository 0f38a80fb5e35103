"""Runs in SIMD lanes (auvsim.core.lanes, issue 26): every run of a batch in lanes gives the metrics of the same run
alone (simulate_metrics, the scalar loop), bit for bit, in both builds of the lanes step; lanes end independently
(events, other horizons) and take the next run; campaigns run in lanes on threads, processes and Dask and still
equal the runs alone."""

import numpy as np
import pytest

import auvsim
from auvsim import campaign
from auvsim.campaign import design, spec
from auvsim.core import backend, lanes, metrics, simulation

pytestmark = pytest.mark.skipif(not lanes.lanes_variants(), reason="the compiled extension has no lanes steps")

OCEAN = {"sensors": {"enabled": True}, "current": {"type": "constant", "speed": 0.2},
         "actuators": {"enabled": True}}
#: (base scenario, changes): the paper's vehicle, the REMUS 100 on its fins, an ocean variant.
CASES = {"paper": ("paper_remedied", {}), "remus100": ("remus100_fins", {}), "ocean": ("paper_remedied", OCEAN)}


def _batch(base, changes, rng):
    """Seven runs of one variant that differ in their horizon (3 s to 120 s: across the monitor's segment at
    100 s), their start and their seed; one ends early at the theta limit; seven is not a multiple of the lanes,
    so lanes run empty at the end."""
    sc = auvsim.load_scenario(base)
    if changes:
        sc = sc.updated(changes)
    out = []
    for k in range(7):
        t_final = float(rng.choice([3.0, 20.0, 120.0])) + 0.01 * k
        change = {"integrator": {"t_final": t_final}, "initial": {"position": (rng.normal(0, 0.5, 3)).tolist()},
                  "scenario": {"seed": int(rng.integers(1 << 30))}}
        if k == 2:  # ends at the theta limit: its lane is free long before the others'
            change["events"] = {"theta_limit_deg": 0.5}
        out.append(sc.updated(change))
    assert len({s.variant for s in out}) == 1 and out[0].variant in lanes.lanes_variants()
    return out


def _assert_same_metrics(got, want, label):
    flat_got, flat_want = metrics.flatten(got), metrics.flatten(want)
    assert set(flat_got) == set(flat_want), label
    for name, value in flat_want.items():
        if name == "wall_time_s":
            continue
        if isinstance(value, dict):  # per corner
            assert value.keys() == flat_got[name].keys(), (label, name)
            for corner, v in value.items():
                np.testing.assert_array_equal(flat_got[name][corner], v, err_msg=f"{label} {name} {corner}")
        elif isinstance(value, str):
            assert flat_got[name] == value, (label, name)
        else:
            np.testing.assert_array_equal(np.asarray(flat_got[name], dtype=float), np.asarray(value, dtype=float),
                                          err_msg=f"{label} {name}")


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("build, chunk_steps", [("generic", None), ("avx2", None), ("avx2", 997)])
def test_every_run_in_lanes_equals_the_run_alone(case, build, chunk_steps, monkeypatch):
    """Metrics of a batch in lanes == simulate_metrics of each run, bitwise (the wall time aside), with the
    lanes step called (counted), in both its builds, and with short chunks (lanes that continue a chunk while
    another lane starts its next)."""
    from auvsim.core import _core

    if build == "avx2" and "avx2" not in _available_builds(_core):
        pytest.skip("no AVX2 on this CPU")
    scenarios = _batch(*CASES[case], np.random.default_rng(11))
    calls = []
    real = _core.rollout_lanes
    monkeypatch.setattr(_core, "rollout_lanes", lambda **kw: calls.append(len(kw["lanes"])) or real(**kw))
    previous = _core.lanes_build(build)
    try:
        outcomes = lanes.simulate_metrics_lanes(scenarios, chunk_steps=chunk_steps)
    finally:
        _core.lanes_build(previous)
    assert calls and max(calls) == lanes.LANES and min(calls) < lanes.LANES
    for k, (sc, outcome) in enumerate(zip(scenarios, outcomes)):
        assert outcome.error is None, outcome.error
        _assert_same_metrics(outcome.metrics, simulation.simulate_metrics(sc), f"{case} run {k}")
    for sc, o in zip(scenarios, outcomes):  # the run's own loop time, as a run alone reports it
        assert 0 < o.metrics["wall_time_s"] <= o.wall
        if sc.integrator.t_final > 100 and o.metrics["completed"]:
            assert o.metrics["wall_time_s"] > 0.5 * o.wall, (o.metrics["wall_time_s"], o.wall)
    completed = [o.metrics["completed"] for o in outcomes]
    assert completed[2] is False and outcomes[2].metrics["event"]["name"] == "theta_limit"
    assert completed.count(True) >= 4, completed


def _available_builds(core):
    previous = core.lanes_build()
    builds = []
    for build in ("generic", "avx2"):
        try:
            core.lanes_build(build)
            builds.append(build)
        except ValueError:
            pass
    core.lanes_build(previous)
    return builds


def test_runs_without_a_lanes_step_or_with_a_filter_run_alone():
    """A variant without a lanes step, a navigation filter and the CasADi backend go through the scalar loop,
    and a batch of them still gives each run's metrics."""
    be = backend.get_backend("compiled")
    linear = auvsim.load_scenario("paper_exact").updated({"integrator": {"t_final": 2.0}})
    navigated = auvsim.load_scenario("paper_remedied").updated(
        {"integrator": {"t_final": 2.0}, "sensors": {"enabled": True}, "navigation": {"enabled": True}})
    assert not lanes.in_lanes(navigated, be)
    assert not lanes.in_lanes(auvsim.load_scenario("paper_remedied"), backend.get_backend("casadi"))
    for sc, outcome in zip([linear, navigated], lanes.simulate_metrics_lanes([linear, navigated])):
        _assert_same_metrics(outcome.metrics, simulation.simulate_metrics(sc), sc.variant)


def test_a_run_that_raises_is_an_outcome_and_the_others_run():
    """A run whose preparation raises is that run's outcome; the batch's other runs are unaffected."""
    good = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 2.0}})
    bad = good.updated({"output": {"max_record_mb": 1e-12}})
    outcomes = lanes.simulate_metrics_lanes([good, bad, good])
    assert outcomes[1].error is not None and "max_record_mb" in str(outcomes[1].error)
    for k in (0, 2):
        _assert_same_metrics(outcomes[k].metrics, simulation.simulate_metrics(good), f"run {k}")


def test_a_call_into_the_lanes_that_raises_runs_its_runs_alone(monkeypatch):
    """Where the C loop refuses a call, its runs run alone: each gets the outcome it gets alone."""
    from auvsim.core import _core

    def refuse(**kw):
        raise ValueError("refused")

    monkeypatch.setattr(_core, "rollout_lanes", refuse)
    scenarios = _batch(*CASES["paper"], np.random.default_rng(5))[:3]
    for k, (sc, outcome) in enumerate(zip(scenarios, lanes.simulate_metrics_lanes(scenarios))):
        _assert_same_metrics(outcome.metrics, simulation.simulate_metrics(sc), f"run {k}")


def test_rollout_lanes_refuses_bad_lanes():
    """The C entry point names what is wrong with its arguments."""
    from auvsim.core import _core

    sc = auvsim.load_scenario("paper_remedied")
    run = sc.run_inputs
    lane = {"settings": run.settings, "p": run.parameters, "x": run.initial_state.copy(),
            "hold": run.initial_hold.copy(), "det_prev": np.zeros(1), "n_steps": 2, "step0": 1,
            "rows": sc.exo(run.t_start + np.arange(5) * run.h / 2)}
    with pytest.raises(ValueError, match="1 to 4 runs"):
        _core.rollout_lanes(variant=run.variant_index, lanes=[lane] * 5)
    with pytest.raises(TypeError, match="unexpected key 'colour'"):
        _core.rollout_lanes(variant=run.variant_index, lanes=[{**lane, "colour": 1}])
    with pytest.raises(TypeError, match="missing key 'x'"):
        _core.rollout_lanes(variant=run.variant_index, lanes=[{k: v for k, v in lane.items() if k != "x"}])
    with pytest.raises(ValueError, match="start < n_steps"):
        _core.rollout_lanes(variant=run.variant_index, lanes=[{**lane, "start": 2}])
    linear = auvsim.load_scenario("paper_exact").run_inputs.variant_index
    if auvsim.manifest.variant_names()[linear] not in lanes.lanes_variants():
        with pytest.raises(ValueError, match="no lanes step"):
            _core.rollout_lanes(variant=linear, lanes=[lane])
    assert _core.rollout_lanes(variant=run.variant_index, lanes=[lane]) == [(2, 0)]


CAMPAIGN = """
[campaign]
name = "lanes"
base = "{base}"
design = "random"
samples = 5
seed = 3
runs_per_task = 5
t_final = 6.0

[vary."initial.position"]
distribution = "normal"
scale = "offset"
mean = 0.0
std = [0.5, 0.5, 0.2]

[vary."events.theta_limit_deg"]
distribution = "uniform"
scale = "absolute"
low = 0.3
high = 20.0
"""


#: The base scenario file of each case's campaign.
CAMPAIGN_BASES = {"paper": '[scenario]\nbase = "paper_remedied"\n',
                  "remus100": '[scenario]\nbase = "remus100_fins"\n',
                  "ocean": '[scenario]\nbase = "paper_remedied"\n[sensors]\nenabled = true\n'
                           '[current]\ntype = "constant"\nspeed = 0.2\n[actuators]\nenabled = true\n'}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("executor", ["threads", "processes", "dask"])
def test_campaign_runs_in_lanes_equal_the_runs_alone(tmp_path, case, executor):
    """A campaign (keep = "metrics": its tasks run in lanes) on each executor stores every run's metrics as the
    run alone gives them, bitwise: the paper's vehicle, the REMUS 100 and an ocean variant."""
    (tmp_path / "base.toml").write_text(CAMPAIGN_BASES[case])
    path = tmp_path / "lanes.toml"
    path.write_text(CAMPAIGN.format(base="base.toml"))
    c = spec.load(path)
    assert c.base_scenario().variant in lanes.lanes_variants()
    ds = campaign.run(c, tmp_path / "out", executor=executor, workers=2, progress=False)
    plan = design.plan(c)
    assert set(ds["status"].values) == {"ok"} and ds.sizes["run"] == 5
    assert 0 < int(ds["completed"].sum()) < 5  # runs that end at the pitch limit free their lanes early
    for run in plan.runs:
        table = design.scenario_table(c, run)
        want = metrics.flatten(simulation.simulate_metrics(auvsim.scenario.from_dict(table)))
        got = ds.sel(run=run.run)
        for name, value in want.items():
            if name == "wall_time_s" or isinstance(value, str):
                continue
            if isinstance(value, dict):
                for label, v in value.items():
                    np.testing.assert_array_equal(float(got[name].sel(corner=label)), v, err_msg=f"{name} {label}")
            else:
                np.testing.assert_array_equal(float(got[name].values), float(value), err_msg=name)
