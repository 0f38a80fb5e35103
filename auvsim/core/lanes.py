"""Runs in SIMD lanes: many metrics-only runs of one variant, ``LANES`` at a time through one vector step.

The batch counterpart of :func:`auvsim.core.simulation.simulate_metrics` (issue 26; docs/performance.md,
"Runs in SIMD lanes").  The compiled extension's ``rollout_lanes`` advances up to ``LANES`` runs of one
variant through the same RK4 steps with the variant's lanes step (``derivation/lanes_c.py``: each lane
gets the bits of the scalar step on its own inputs), and returns as soon as any lane's run ends (an event
or the end of its chunk of exogenous rows); :func:`simulate_metrics_lanes` then gives that lane its next
chunk or the next run.  Everything else is the scalar loop's: the first step of a run (the one a metrics-only
run records) runs in :func:`~auvsim.core.simulation.run_loop`, the last state is completed by
:func:`~auvsim.core.simulation.final_record`, and every run's metrics are those
:func:`~auvsim.core.simulation.simulate_metrics` gives it, bit for bit (tests/test_lanes_runs.py), except
the wall time.

A run goes through the scalar loop instead where the lanes cannot take it: another backend than the
compiled one, a variant without a lanes step (:func:`lanes_variants`), a navigation filter in the loop.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

from .. import interrupts
from . import events, metrics, simulation
from .backend import CompiledBackend

#: Runs per call of the lanes step (one vector of doubles; derivation/tangent_c.py LANES).
LANES = 4


def _core():
    from . import _core as core  # noqa: PLC0415

    return core


def lanes_variants():
    """The variants whose lanes step the extension holds (``derivation.lanes_c.LANES_VARIANTS``); () where the
    extension is not built."""
    try:
        return tuple(_core().lanes_variants())
    except ImportError:
        return ()


def in_lanes(sc, be):
    """Whether a metrics-only run of ``sc`` on the backend ``be`` runs in lanes."""
    return (isinstance(be, CompiledBackend) and sc.variant in lanes_variants()
            and sc.run_inputs.navigation is None)


@dataclass
class Outcome:
    """One run's end: its metrics, or the exception that ended it, or neither (a stop request cut it short);
    ``wall`` is the run's time from its start to its end (runs in lanes share that time)."""

    metrics: dict | None = None
    error: Exception | None = None
    wall: float = 0.0

    @property
    def interrupted(self):
        return self.metrics is None and self.error is None


class _Lane:
    """A run in a lane: its pending run, the chunk of rows it is in and where in that chunk."""

    def __init__(self, pending, started, loop_started):
        self.pending, self.started, self.loop_started = pending, started, loop_started
        self.chunk = None
        self.chunk_step, self.chunk_steps, self.position = 0, 0, 0

    def arguments(self):
        """The lane's dict of ``rollout_lanes``: copies of the state, committed by :meth:`commit`."""
        state, rows = self.pending.state, self.pending.rows
        if self.chunk is None or self.position == self.chunk_steps:
            self.chunk_step = state.step
            left = self.pending.n_total - state.step
            self.chunk_steps = rows.chunk_length(state.step, min(self.pending.chunk_steps, left))
            self.chunk, self.position = rows.chunk(state.step, self.chunk_steps), 0
        self.buffers = state.copies()
        return {"settings": self.pending.scenario.run_inputs.settings, "p": self.pending.scenario.run_inputs.parameters,
                "n_steps": self.chunk_steps, "step0": self.chunk_step, "start": self.position,
                **self.chunk.arguments, **self.buffers}

    def commit(self, done, code):
        """Take the call's steps; True where the run has ended."""
        state = self.pending.state
        state.commit(self.buffers, done)
        self.position += done
        if code:
            state.stop = events.CODE_NAMES[code]
            return True
        if state.step >= self.pending.n_total:
            return True
        limit = self.pending.scenario.events.wall_time_limit
        if time.perf_counter() - self.started > limit:
            state.stop = events.WALL_TIME
            return True
        return False


def _run_alone(sc, backend, chunk_steps):
    started = time.perf_counter()
    try:
        result = simulation.simulate_metrics(sc, backend=backend, chunk_steps=chunk_steps)
    except Exception as exc:  # noqa: BLE001  (a run that raises is an outcome, for the caller to record)
        return Outcome(error=exc, wall=time.perf_counter() - started)
    if interrupts.requested() is not None:
        return Outcome(wall=time.perf_counter() - started)
    return Outcome(metrics=result, wall=time.perf_counter() - started)


def _finish(lane):
    # the run's wall_time_s, as the scalar loop's: its loop's time (run_loop set the first step's alone)
    lane.pending.state.wall = time.perf_counter() - lane.loop_started
    try:
        result = simulation.metrics_of(simulation.complete(lane.pending))
    except Exception as exc:  # noqa: BLE001
        return Outcome(error=exc, wall=time.perf_counter() - lane.started)
    return Outcome(metrics=result, wall=time.perf_counter() - lane.started)


def _start(sc, be, chunk_steps):
    """(a lane for the run of ``sc`` after its first step, None) or (None, the run's Outcome where it ended
    there or raised)."""
    started = time.perf_counter()
    try:
        pending = simulation.prepare(sc, be, simulation.MAX_RECORD_EVERY, chunk_steps=chunk_steps,
                                     statistics=metrics.MONITOR_STATISTICS)
        # the first step records the run's first row: the scalar loop's, one step
        loop_started = time.perf_counter()
        simulation.run_loop(sc, be, pending.state, pending.record, pending.rows, min(1, pending.n_total),
                            pending.record_every, 1, False)
    except Exception as exc:  # noqa: BLE001
        return None, Outcome(error=exc, wall=time.perf_counter() - started)
    lane = _Lane(pending, started, loop_started)
    if pending.state.stop is not None or pending.state.step >= pending.n_total:
        if pending.state.stop == events.INTERRUPTED:
            return None, Outcome(wall=time.perf_counter() - started)
        return None, _finish(lane)
    return lane, None


def _run_group(be, variant_index, scenarios, indices, out, chunk_steps):
    core = _core()
    waiting, lanes = deque(indices), []
    while waiting or lanes:
        while len(lanes) < LANES and waiting and interrupts.requested() is None:
            i = waiting.popleft()
            lane, outcome = _start(scenarios[i], be, chunk_steps)
            if lane is None:
                out[i] = outcome
            else:
                lanes.append((i, lane))
        if interrupts.requested() is not None:
            for i, lane in lanes:
                out[i] = Outcome(wall=time.perf_counter() - lane.started)
            return
        if not lanes:
            continue
        try:
            results = core.rollout_lanes(variant=variant_index, lanes=[lane.arguments() for _, lane in lanes])
        except Exception:  # noqa: BLE001  (these runs then run alone, where each one's error is its own outcome)
            for i, _ in lanes:
                out[i] = _run_alone(scenarios[i], be, chunk_steps)
            lanes = []
            continue
        running = []
        for (i, lane), (done, code) in zip(lanes, results):
            if lane.commit(done, code):
                out[i] = _finish(lane)
            else:
                running.append((i, lane))
        lanes = running


def simulate_metrics_lanes(scenarios, *, backend="auto", chunk_steps=None):
    """The metrics of every scenario's run, as :func:`~auvsim.core.simulation.simulate_metrics` gives them,
    the runs of each variant with a lanes step ``LANES`` at a time.

    Parameters
    ----------
    scenarios : sequence of Scenario
    backend : {"auto", "compiled", "casadi"} or backend object
        Runs in lanes need the compiled backend; any other runs them one after the other.
    chunk_steps : int, optional
        Steps per chunk of exogenous rows (default: those of simulate_metrics); the results do not depend on it.

    Returns
    -------
    list of Outcome
        In the order of ``scenarios``: each run's metrics, or the exception it raised; after a stop request
        (:mod:`auvsim.interrupts`) the runs it cut short or never started have neither.
    """
    be = simulation.backend_of(backend)
    scenarios = list(scenarios)
    out = [None] * len(scenarios)
    groups = {}
    for i, sc in enumerate(scenarios):
        if in_lanes(sc, be):
            groups.setdefault(sc.run_inputs.variant_index, []).append(i)
    # one block for the whole batch: a stop request made during it is seen by every later check
    with interrupts.deferred(raise_at_end=False):
        for variant_index, indices in groups.items():
            _run_group(be, variant_index, scenarios, indices, out, chunk_steps)
        for i, sc in enumerate(scenarios):
            if out[i] is None:
                out[i] = Outcome() if interrupts.requested() is not None else _run_alone(sc, be, chunk_steps)
    return out
