"""The exogenous rows of a run: whole, or split into the cached jet and the water (auvsim.core.exogenous)."""

import numpy as np
import pytest

import auvsim
from auvsim import manifest
from auvsim.core import exogenous
from auvsim.core.backend import CompiledBackend
from auvsim.signals import references

STILL = ("paper_remedied", {"integrator": {"t_final": 100.0}})
CONSTANT_CURRENT = ("on_spiral", {"current": {"type": "constant", "speed": 0.3, "direction_deg": 40.0},
                                  "integrator": {"t_final": 100.0}})
ROUGH = ("paper_remedied", {"sensors": {"enabled": True}, "current": {"type": "gauss_markov", "speed": 0.3},
                            "disturbance": {"gauss_markov_std": [2.0, 1.0, 1.0, 0.2, 0.2], "waves": "jonswap"},
                            "integrator": {"t_final": 100.0}})


def _scenario(case):
    base, changes = case
    return auvsim.load_scenario(base).updated(changes)


def _chunks(sc, n_total, chunk_steps, split):
    rows = exogenous.ExoRows(sc, n_total)
    out = []
    for step in range(0, n_total, chunk_steps):
        n = min(chunk_steps, n_total - step)
        out.append(rows.chunk(step, n) if split else rows.rows(step, n))
    return rows, out


@pytest.mark.parametrize("case, water", [(STILL, "one row"), (CONSTANT_CURRENT, "one row"), (ROUGH, "rows")])
def test_split_chunks_hold_the_whole_rows_bit_for_bit(case, water):
    sc = _scenario(case)
    n_total = 10000
    _, whole = _chunks(sc, n_total, 1000, split=False)
    rows, split = _chunks(sc, n_total, 1000, split=True)
    assert all(c.full is None for c in split)  # the jet is cached: every chunk is split
    assert {"one row" if c.env.ndim == 1 else "rows" for c in split} == {water}
    # read in place from the cache; where the shaped start acts, the loop adds the blend to what it
    # reads when the water is the same at all times, and reads a blended copy when it is not
    copied = [not np.shares_memory(c.jet, rows.cached) for c in split]
    carried = [c.blend is not None for c in split]
    if isinstance(sc.trajectory, references.ShapedStart):
        assert (copied[0], carried[0]) == ((False, True) if water == "one row" else (True, False))
        assert not copied[-1] and not carried[-1]
    else:
        assert not any(copied) and not any(carried)
    for w, c in zip(whole, split):
        np.testing.assert_array_equal(c.full_rows(0, c.n_rows), w)
        np.testing.assert_array_equal(exogenous.whole_rows(c.arguments, c.n_rows), w)
    # the final state's row comes from the last chunk (no random process drawn twice)
    np.testing.assert_array_equal(rows.rows(n_total, 0)[0], whole[-1][-1])


def _rollout(sc, rows, n):
    """The C loop over ``n`` steps from the exogenous ``rows`` (keyword arguments, or whole rows), with no
    event but the model's domain; the final state and the monitor's statistics."""
    core = CompiledBackend()._core
    run = sc.run_inputs
    x, hold = run.initial_state.copy(), run.initial_hold.copy()
    settings = run.settings.copy()
    for name, value in (("theta_limit", 1.5), ("det_threshold", 0.0), ("det_sign_change", 0.0)):
        settings[sc.layouts.loop.index(name)] = value
    mon = auvsim.core.monitor.Monitor(sc).buffers()
    rows = rows if isinstance(rows, dict) else {"rows": rows}
    done, code, _ = core.rollout(variant=run.variant_index, settings=settings, p=run.parameters, x=x, hold=hold,
                                 det_prev=np.zeros(1), n_steps=n, step0=0, **rows, **mon)
    assert (done, code) == (n, 0)
    return x, mon["monitor_stats"]


#: sensors, a Gauss-Markov current and disturbance: water rows that change at every row (the default
#: scenario's law, started on the spiral)
NOISY = ("on_spiral", {"controller": auvsim.load_scenario("paper_remedied").raw["controller"], "sensors": {"enabled": True}, "current": {"type": "gauss_markov", "speed": 0.3},
                       "disturbance": {"gauss_markov_std": [0.2, 0.1, 0.1, 0.02, 0.02]},
                       "integrator": {"t_final": 100.0}})


@pytest.mark.parametrize("case", [CONSTANT_CURRENT, NOISY], ids=["one env row", "env rows"])
def test_the_compiled_loop_gives_the_same_run_from_split_rows(case):
    sc = _scenario(case).updated({"reference": {"initial_blend_time": 0.0}})
    n = 1000
    rows = exogenous.ExoRows(sc, n)
    chunk = rows.chunk(0, n)
    assert chunk.full is None
    whole = chunk.full_rows(0, chunk.n_rows)
    x_split, stats_split = _rollout(sc, chunk.arguments, n)
    x_whole, stats_whole = _rollout(sc, whole, n)
    np.testing.assert_array_equal(x_split, x_whole)
    np.testing.assert_array_equal(stats_split, stats_whole)


def test_the_compiled_loop_adds_the_shaped_start_as_the_whole_rows_hold_it():
    """In still water the loop reads the cached jet and adds the shaped start itself: the same run, bit
    for bit, as from the blended whole rows, over the blend and across its end."""
    sc = _scenario(STILL)
    rows = exogenous.ExoRows(sc, 10000)
    n = rows.blend_until_step + 50  # the chunk runs on past the blend (it need not end there any more)
    chunk = rows.chunk(0, n)
    assert chunk.blend is not None and np.shares_memory(chunk.jet, rows.cached)
    assert 0 < len(chunk.blend[0]) < chunk.n_rows and np.any(chunk.blend[1] != 0.0)
    # the rows of the Python path (a blended copy, ShapedStart.add_blend), from rows of their own
    whole = exogenous.ExoRows(sc, 10000).rows(0, n)
    np.testing.assert_array_equal(whole[:, :12], sc.trajectory.jet(rows.times(0, chunk.n_rows)))
    np.testing.assert_array_equal(chunk.full_rows(0, chunk.n_rows), whole)
    x_split, stats_split = _rollout(sc, chunk.arguments, n)
    x_whole, stats_whole = _rollout(sc, whole, n)
    np.testing.assert_array_equal(x_split, x_whole)
    np.testing.assert_array_equal(stats_split, stats_whole)
    # the reference position recorded from the chunk is the blended one
    picked = [0, 1, 7, chunk.n_rows - 1]
    np.testing.assert_array_equal(chunk.jet_columns(picked, [0, 1, 2]), whole[picked][:, :3])
    args = chunk.arguments
    with pytest.raises(ValueError, match="blend"):
        _rollout(sc, dict(args, blend_weights=np.ones((chunk.n_rows + 1, 4))), n)
    with pytest.raises(ValueError, match="blend"):
        _rollout(sc, dict(args, blend_weights=np.ones(4)), n)
    with pytest.raises(TypeError, match="blend"):
        _rollout(sc, {k: v for k, v in args.items() if k != "blend_offset"}, n)


def test_the_blend_levels_are_the_jet_columns_the_loop_adds_to():
    """exo_fill adds weights[r][k] * offset[j] to jet column k * len(offset) + j: the levels p_d to its
    third derivative must be the jet's first columns, three to a level, in order (add_blend_rows)."""
    assert [(s.start, s.stop) for s in references.LEVEL] == [(3 * k, 3 * k + 3) for k in range(4)]


def test_split_rows_that_do_not_fit_are_refused():
    sc = _scenario(STILL).updated({"reference": {"initial_blend_time": 0.0}})
    n = 10
    chunk = exogenous.ExoRows(sc, n).chunk(0, n)
    args = chunk.arguments
    with pytest.raises(ValueError, match="jet: expected"):
        _rollout(sc, dict(args, jet=np.zeros((args["jet"].shape[0], 0))), n)
    with pytest.raises(ValueError, match="jet: expected"):
        _rollout(sc, dict(args, jet=args["jet"][:-1]), n)
    with pytest.raises(ValueError, match="env"):
        _rollout(sc, dict(args, env_constant=False), n)  # one row where 2 n + 1 are needed
    with pytest.raises(TypeError, match="rows=, or jet= and env="):
        _rollout(sc, {k: v for k, v in args.items() if k != "env"}, n)
    with pytest.raises(TypeError, match="rows=, or jet= and env="):
        _rollout(sc, dict(args, rows=chunk.full_rows(0, chunk.n_rows)), n)


def test_reference_columns_must_be_within_the_jet():
    sc = _scenario(STILL).updated({"reference": {"initial_blend_time": 0.0}})
    chunk = exogenous.ExoRows(sc, 10).chunk(0, 10)
    np.testing.assert_array_equal(chunk.jet_columns([0, 2], [0, 1, 2]), chunk.full_rows(0, 3)[[0, 2]][:, :3])
    with pytest.raises(ValueError, match="within the jet"):
        chunk.jet_columns([0], [len(manifest.EXO) - 1])


def test_the_cache_keeps_the_jets_of_several_horizons_and_their_blends():
    """Runs of several horizons of one reference (a benchmark, a campaign over t_final) share the
    cache without evicting each other's jets: the cache is bounded in bytes, not in entries."""
    exogenous.clear_cache()
    base = auvsim.load_scenario("paper_remedied")
    horizons = (100.0, 200.0, 400.0, 800.0, 1600.0)
    first = {}
    for t in horizons:
        sc = base.updated({"integrator": {"t_final": t}})
        rows = exogenous.ExoRows(sc, round(t / sc.integrator.h))
        first[t] = (rows.cached, rows.blend_weights)
    for t in horizons:
        sc = base.updated({"integrator": {"t_final": t}})
        rows = exogenous.ExoRows(sc, round(t / sc.integrator.h))
        assert rows.cached is first[t][0] and rows.blend_weights is first[t][1], t
