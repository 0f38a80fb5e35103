"""The compiled rollout equals the same CasADi functions evaluated in-process."""

import numpy as np
import pytest

import auvsim
from auvsim import manifest
from auvsim.core.backend import CasadiBackend, CompiledBackend

CASES = {
    # name: (base scenario, changes, t_final)
    "on_spiral_disturbed": ("on_spiral", {}, 10.0),
    "paper_start_limited": ("paper_exact", {"limits": {"tau_max": [500.0, 100.0, 100.0]}, "integrator": {"h": 0.001},
                                            "events": {"det_threshold": 0.0, "det_sign_change": False}}, 1.0),
    "zero_order_hold": ("on_spiral", {"integrator": {"sample_period": 0.05}}, 10.0),
    # (a start 0.5 m off the spiral already drives det(I - G) through zero)
    "xu_law": ("on_spiral", {"controller": {"virtual_rates": "eq47"}}, 10.0),
    "linear_regulator": ("on_spiral", {"controller": {"regulator": "linear"}}, 10.0),
    "printed_law": ("on_spiral", {"controller": {"cross_terms": "printed"}}, 10.0),
    # the default scenario's law (filtered derivatives, projection, shaped start, limits)
    "remedy_paper_start": ("paper_remedied", {}, 10.0),
}


def _assert_close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    scale = np.maximum(np.nanmax(np.abs(a), axis=0), 1e-3)  # per variable, over the run
    worst = np.max(np.abs(a - b) / scale)
    assert worst <= rtol, f"largest relative difference {worst:.3g}"


@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_rollout_equals_casadi_in_process(case):
    base, changes, t_final = CASES[case]
    sc = auvsim.load_scenario(base).updated(changes).updated({"integrator": {"t_final": t_final}})
    n_steps = round(t_final / sc.integrator.h)
    assert n_steps == 1000
    compiled = auvsim.simulate(sc, backend="compiled", chunk_steps=300)
    reference = auvsim.simulate(sc, backend=CasadiBackend(), chunk_steps=1000)
    assert compiled.attrs["steps_done"] == reference.attrs["steps_done"] == 1000
    assert compiled.attrs["event"] == reference.attrs["event"] == ""
    for names in (manifest.STATE_NAMES, manifest.OUTPUT_NAMES):
        a = np.column_stack([compiled[n].values for n in names])
        b = np.column_stack([reference[n].values for n in names])
        assert a.shape == (1001, len(names))
        _assert_close(a, b)
    # the run moved: the comparison is not between two constant records
    states = np.column_stack([compiled[n].values for n in manifest.STATE.group_names("plant")])
    assert np.max(np.ptp(states, axis=0)) > 0.5


def test_zero_order_hold_holds_the_applied_input():
    base, changes, _ = CASES["zero_order_hold"]
    sc = auvsim.load_scenario(base).updated(changes).updated({"integrator": {"t_final": 1.0}})
    ds = auvsim.simulate(sc)
    tau = ds["tau_q"].values[:-1].reshape(-1, 5)  # sample period 0.05 s = 5 steps
    assert np.all(tau == tau[:, :1])
    assert np.ptp(tau[:, 0]) > 0  # and it is resampled


def test_evaluate_backends_agree(paper_exact):
    x = paper_exact.initial_state() + 0.1
    a = auvsim.evaluate(paper_exact, 3.0, x, backend="compiled")
    b = auvsim.evaluate(paper_exact, 3.0, x, backend=CasadiBackend())
    for key in ("tau", "tau_applied", "xdot"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-13)
    assert a["decoupling_det"] == pytest.approx(b["decoupling_det"], rel=1e-13)


def test_compiled_matches_manifest():
    core = CompiledBackend()._core
    assert core.variants() == manifest.variant_names()
    assert core.casadi_version() == manifest.load()["casadi_version"]
    for i, name in enumerate(core.variants()):
        sizes = core.sizes(i)
        for vector in ("state", "exo", "param", "hold", "step_aux", "output", "control"):
            assert sizes[vector] == len(getattr(manifest.variant_layouts(name), vector)), (name, vector)


def _rollout_args(paper_exact, n=1, **changes):
    """A well-formed call of the C rollout over ``n`` steps, by name, with ``changes``."""
    run = paper_exact.run_inputs
    rec = np.zeros((2, len(manifest.STATE))), np.zeros((2, len(manifest.OUTPUT)))
    args = dict(**run.loop_arguments(), p=run.parameters, x=run.initial_state.copy(), hold=run.initial_hold.copy(),
                det_prev=np.zeros(1), n_steps=n, step0=0, record_every=1, rec_x=rec[0], rec_y=rec[1],
                rows=paper_exact.exo(np.arange(2 * n + 1) * 0.005))
    args.update(changes)
    return {k: v for k, v in args.items() if v is not None}


def _settings(paper_exact, **entries):
    s = paper_exact.run_inputs.settings.copy()
    for name, value in entries.items():
        s[manifest.LOOP.index(name)] = value
    return s


def test_rollout_rejects_bad_buffers_positions_and_arguments(paper_exact):
    core = CompiledBackend()._core
    core.rollout(**_rollout_args(paper_exact))  # well-formed
    with pytest.raises(ValueError, match="rows"):
        core.rollout(**_rollout_args(paper_exact, n_steps=5))  # 5 steps need 11 exo rows
    with pytest.raises(TypeError, match="float64"):
        core.rollout(**_rollout_args(paper_exact, p=paper_exact.param_vector().astype(np.float32)))
    with pytest.raises(IndexError):
        core.rollout(**_rollout_args(paper_exact, variant=99))
    with pytest.raises(TypeError, match="missing required keyword argument 'det_prev'"):
        core.rollout(**_rollout_args(paper_exact, det_prev=None))
    with pytest.raises(TypeError):
        core.rollout(0, paper_exact.run_inputs.settings)  # positional arguments are refused
    with pytest.raises(TypeError, match="rows=, or jet= and env="):
        core.rollout(**_rollout_args(paper_exact, jet=np.zeros((3, 12))))
    for name, value in (("theta_index", 999), ("det_index", -1), ("hold_tau_start", 2.5), ("n_tau", 99),
                        ("hold_flag_index", 9999)):
        with pytest.raises(IndexError, match=f"loop settings: {name}"):
            core.rollout(**_rollout_args(paper_exact, settings=_settings(paper_exact, **{name: value})))
    with pytest.raises(ValueError, match="settings: needs at least"):
        core.rollout(**_rollout_args(paper_exact, settings=np.zeros(3)))
    with pytest.raises(TypeError, match="monitor needs"):
        core.rollout(**_rollout_args(paper_exact, monitor_stats=np.zeros(3)))
    with pytest.raises(ValueError, match="monitor_stats"):
        core.rollout(**_rollout_args(paper_exact, monitor_stats=np.zeros(3), monitor_counts=np.zeros(1),
                                     monitor_starts=np.zeros(1)))
    naux = len(manifest.STEP_AUX)
    stats = np.zeros(naux * 4)
    for ranges in ([0, naux + 1] + [0, naux] * 3, [0.5, 2] + [0, naux] * 3, [3, 2] + [0, naux] * 3, [0, naux] * 3):
        with pytest.raises(ValueError, match="monitor ranges"):
            core.rollout(**_rollout_args(paper_exact, monitor_stats=stats.copy(), monitor_counts=np.zeros(1),
                                         monitor_starts=np.zeros(1), monitor_ranges=np.array(ranges, dtype=float)))


def test_rollout_takes_none_numpy_integers_and_refuses_overflowing_steps(paper_exact):
    """None is an absent optional argument (as in the in-process backend), NumPy integers are integers,
    and a step count whose rows would overflow the buffer checks is refused before any row is read."""
    core = CompiledBackend()._core
    args = _rollout_args(paper_exact, n=3)
    done = core.rollout(**dict(args, n_steps=np.int64(3), step0=np.int32(0), variant=np.int64(args["variant"]),
                               rec_x=None, rec_y=None, jet=None, env=None, blend_weights=None, blend_offset=None,
                               monitor_stats=None, monitor_counts=None, monitor_starts=None, monitor_ranges=None))
    assert done == (3, 0, 0)
    for n in (2**62, 2**60):
        with pytest.raises(ValueError, match="too many steps"):
            core.rollout(**dict(args, n_steps=n))
    with pytest.raises(TypeError, match="step0: expected an integer"):
        core.rollout(**dict(args, step0=0.0))
    with pytest.raises(TypeError, match="unexpected keyword argument 'rowz'"):
        CasadiBackend().rollout(**dict(args, rowz=args["rows"]))


def test_the_loop_settings_are_named_in_the_manifest_and_in_c(paper_exact):
    """The loop settings' layout is in the manifest (every family), its entries before the sensor periods
    are at the same positions in every family, and generated/auvsim_loop.h names each for C."""
    from pathlib import Path  # noqa: PLC0415

    header = (Path(__file__).resolve().parent.parent / "generated" / "auvsim_loop.h").read_text()
    fixed = manifest.LOOP.slice("sensor_period").start
    for family in manifest.families():
        loop = manifest.family_layouts(family).loop
        assert loop.names[:fixed] == manifest.LOOP.names[:fixed]
        assert loop.group_names("sensor_period") == tuple(f"period_{n}" for n in
                                                          manifest.family_layouts(family).state.group_names("plant"))
        # the exogenous rows are the paper family's but for one sensor error per plant state (docs/extending.md §1)
        L = manifest.family_layouts(family)
        assert [(g, L.exo.group_names(g)) for g in L.exo.groups if g != "noise"] == \
            [(g, manifest.EXO.group_names(g)) for g in manifest.EXO.groups if g != "noise"]
        plant = L.state.group_names("plant")
        assert L.exo.group_names("noise") == tuple(f"noise_{n}" for n in plant)
        assert L.hold.group_names("measured") == tuple(f"meas_{n}" for n in plant)
        assert L.jet == manifest.JET
    for i, name in enumerate(manifest.LOOP.names[:fixed]):
        assert f"#define AUVSIM_LOOP_{name.upper()} {i}\n" in header
    run = paper_exact.run_inputs
    assert run.setting("theta_index") == manifest.STATE.index("theta")
    assert run.setting("theta_limit") == pytest.approx(np.radians(paper_exact.events.theta_limit_deg), rel=1e-15)
    assert run.setting("h") == paper_exact.integrator.h and run.n_steps == paper_exact.integrator.steps
    for array in (run.settings, run.parameters, run.initial_state, run.initial_hold):
        assert not array.flags.writeable


def test_monitor_equals_the_full_record(paper_exact):
    """The online statistics of the C loop are those of every recorded state (and the same in the
    CasADi reference loop)."""
    from auvsim.core import monitor  # noqa: PLC0415

    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 1100.0}})
    full = auvsim.simulate(sc, record_every=1)
    sparse = auvsim.simulate(sc, record_every=997)
    np.testing.assert_array_equal(full["monitor_stats"].values[..., :2], sparse["monitor_stats"].values[..., :2])
    mon = monitor.Monitor.from_dataset(sparse)
    t = full["time"].values
    for name in ("E", "e_u", "e_r", "tau_r_cmd", "tau_u", "theta", "decoupling_det"):
        values = full[name].values
        assert mon.maximum(name) == values.max() and mon.minimum(name) == values.min(), name
        window = (t >= 1000.0) & (t < 1050.0)
        assert mon.maximum(name, t_start=1000.0, t_stop=1050.0) == values[window].max(), name
        assert mon.total(name) == pytest.approx(values.sum(), rel=1e-11, abs=1e-9), name
    beyond = np.abs(full["tau_r_cmd"].values) > sc.limits.tau_max[2]
    assert mon.total("beyond_r") == beyond.sum() > 0
    short = sc.updated({"integrator": {"t_final": 3.0}})
    a = auvsim.simulate(short, backend="compiled")
    b = auvsim.simulate(short, backend=CasadiBackend())
    np.testing.assert_allclose(a["monitor_stats"].values, b["monitor_stats"].values, rtol=1e-11, atol=1e-12)
    np.testing.assert_array_equal(a["monitor_count"].values, b["monitor_count"].values)


def test_a_partial_monitor_is_the_same_in_c_and_in_process():
    """The ranges of a metrics-only monitor (metrics.MONITOR_STATISTICS) in the C loop and in the
    in-process fallback: the same statistics accumulated, NaN elsewhere."""
    from auvsim.core import metrics, simulation  # noqa: PLC0415

    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 3.0}})
    runs = [simulation._execute(sc, None, simulation.MAX_RECORD_EVERY, False, backend, 100,
                                statistics=metrics.MONITOR_STATISTICS).state.monitor
            for backend in ("compiled", CasadiBackend())]
    (a, b) = runs
    assert not a.accumulated.all() and (a.accumulated == b.accumulated).all()
    np.testing.assert_allclose(a.stats[:, a.accumulated], b.stats[:, b.accumulated], rtol=1e-11, atol=1e-12)
    assert np.isnan(a.stats[:, ~a.accumulated]).all() and np.isnan(b.stats[:, ~b.accumulated]).all()
    with pytest.raises(ValueError, match="full monitor"):
        a.as_variables()
