"""The compiled rollout equals the same CasADi functions evaluated in-process."""

import numpy as np
import pytest

import auvsim
from auvsim import manifest
from auvsim.core.backend import CasadiBackend, CompiledBackend, loop_settings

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
    core = CompiledBackend()._core
    x = paper_exact.initial_state()
    p = paper_exact.param_vector()
    exo = paper_exact.exo(np.arange(2 * n + 1) * 0.005)
    rec = np.zeros((2, len(manifest.STATE))), np.zeros((2, len(manifest.OUTPUT)))
    checks, sampling = loop_settings(1.5, 0.0, False, 0)
    args = dict(variant=0, x=x, exo=exo, p=p, hold=np.zeros(len(manifest.HOLD)), det_prev=np.zeros(1), n_steps=n,
                h=0.01, step0=0, record_every=1, rec_x=rec[0], rec_y=rec[1], checks=checks, sampling=sampling,
                sensors=None, monitor=None)
    args.update(changes)
    return core, list(args.values())


def test_rollout_rejects_bad_buffers_and_positions(paper_exact):
    core, args = _rollout_args(paper_exact)
    core.rollout(*args)  # well-formed
    with pytest.raises(ValueError, match="exo"):
        core.rollout(*_rollout_args(paper_exact, n_steps=5)[1][:6], 5, *args[7:])  # 5 steps need 11 exo rows
    with pytest.raises(TypeError, match="float64"):
        core.rollout(*_rollout_args(paper_exact, p=paper_exact.param_vector().astype(np.float32))[1])
    with pytest.raises(IndexError):
        core.rollout(*_rollout_args(paper_exact, variant=99)[1])
    bad_checks = (999, 1.5, 1.57, 0, 0.0, False)
    with pytest.raises(IndexError, match="outside its vector"):
        core.rollout(*_rollout_args(paper_exact, checks=bad_checks)[1])
    with pytest.raises(ValueError, match="monitor stats"):
        core.rollout(*_rollout_args(paper_exact, monitor=(np.zeros(3), np.zeros(1), np.zeros(1)))[1])
    naux = len(manifest.STEP_AUX)
    stats = np.zeros(naux * 4)
    for ranges in ([0, naux + 1] + [0, naux] * 3, [0.5, 2] + [0, naux] * 3, [3, 2] + [0, naux] * 3, [0, naux] * 3):
        with pytest.raises(ValueError, match="monitor ranges"):
            core.rollout(*_rollout_args(paper_exact, monitor=(stats.copy(), np.zeros(1), np.zeros(1),
                                                              np.array(ranges, dtype=float)))[1])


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
