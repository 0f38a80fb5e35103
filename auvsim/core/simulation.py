"""The simulation loop: chunks of compiled RK4 steps, events, progress, recording.

The whole closed loop (plant, regulator states S, estimates, command
filters) is integrated by classical RK4 with fixed step h; the controller is
evaluated at every RK stage with the reference jet at the stage time
(``derivation.closed_loop``).  One call into C advances a chunk of steps;
between chunks Python checks the wall-clock limit, a pending Ctrl-C and
updates the progress bar.  Whatever ends a run, the result holds everything
up to the last accepted state, and the state, the step count and the record
always advance together.

:func:`simulate` is the entry point; :func:`run_loop` is the loop,
:func:`final_record` completes the record, :func:`attributes` writes what
the dataset says about the run.
"""

from __future__ import annotations

import functools
import json
import math
import sys
import time as _time
from dataclasses import dataclass, field
from importlib import metadata

import numpy as np
from tqdm import tqdm

from .. import interrupts, manifest
from ..exceptions import ArgumentError, AuvsimError
from ..scenario import load_scenario
from . import events, results
from .backend import get_backend
from .exogenous import ExoRows
from .monitor import Monitor

DEFAULT_CHUNK_STEPS = 10000
#: Steps per call when only the metrics are kept (:func:`simulate_metrics`, a campaign's runs) and the
#: chunks read the cached jet in place (:attr:`auvsim.core.exogenous.ExoRows.reads_in_place`: no memory per
#: step).  Each return to Python finds its caches cold (the call streamed the jet through them), about
#: 0.2 ms; 2**18 steps are about 0.2 s between checks of Ctrl-C and the wall-clock limit.  Other
#: chunks (water that changes in time: whole rows, 5 MB per 10 000 steps) keep DEFAULT_CHUNK_STEPS.
METRICS_CHUNK_STEPS = 2**18
#: A recording interval beyond any run: only the first and the last state are recorded.
MAX_RECORD_EVERY = 2**62


class RecordTooLarge(AuvsimError):
    """The record of a run would exceed the memory limit (``output.max_record_mb``)."""
def _reference_columns(layouts):
    """Columns of the exogenous rows that hold p_d (recorded as x_d, y_d, z_d)."""
    return layouts.exo.indices(layouts.jet.group_names("p_d0"))


@functools.lru_cache(maxsize=1)
def _version():
    try:
        return metadata.version("auvsim")
    except metadata.PackageNotFoundError:
        return "unknown"


class Recorder:
    """Preallocated arrays that the rollout writes rows into.

    Uninitialised (np.empty): only the first ``n`` rows are ever read, and
    untouched pages cost no memory.
    """

    def __init__(self, n_rows, layouts=manifest.PAPER, navigation=None):
        self.x = np.empty((n_rows, len(layouts.state)))
        self.y = np.empty((n_rows, len(layouts.output)))
        # the navigation filter's record (auvsim.scenario.run_inputs.NavigationInputs), where it is on
        self.nav = None if navigation is None else np.empty((n_rows, len(navigation.layouts["record"])))
        self.index = np.empty(n_rows, dtype=np.int64)
        self.reference = np.empty((n_rows, 3))  # p_d at the recorded times, from the exo rows
        self.n = 0


@dataclass
class LoopState:
    """A run in progress: the state after ``step`` accepted steps, and what stopped it."""

    x: np.ndarray
    hold: np.ndarray
    monitor: Monitor
    det_prev: np.ndarray = field(default_factory=lambda: np.zeros(1))
    nav: np.ndarray | None = None  # the navigation filter's vector, where it is on
    step: int = 0
    stop: str | None = None
    wall: float = 0.0

    def copies(self):
        """Copies of what a rollout call advances, by its arguments' names: ``x``, ``hold``, ``det_prev`` and the
        monitor's buffers (the call works on these; :meth:`commit` takes them)."""
        return {"x": self.x.copy(), "hold": self.hold.copy(), "det_prev": self.det_prev.copy(),
                **self.monitor.buffers()}

    def commit(self, copies, done):
        """Take a call's ``copies`` (:meth:`copies`) and its ``done`` steps."""
        self.x, self.hold, self.det_prev = copies["x"], copies["hold"], copies["det_prev"]
        self.monitor.commit(copies)
        self.step += done


def row_bytes(layouts=manifest.PAPER, navigation=None):
    """Bytes per recorded row: the state, the outputs, the reference position, the step index and the
    navigation filter's record (``navigation``: the run's NavigationInputs, or None)."""
    nav = 0 if navigation is None else len(navigation.layouts["record"])
    return 8 * (len(layouts.state) + len(layouts.output) + 3 + 1 + nav)


def record_bytes(sc, record_every=None):
    """Memory the record of a run of ``sc`` needs, in bytes (and about the size of its NetCDF file
    before compression)."""
    k = _check_positive_int(sc.output.record_every if record_every is None else record_every, "record_every")
    return (sc.integrator.steps // k + 2) * row_bytes(sc.layouts, sc.run_inputs.navigation)


#: Bytes per row of the shaped start's weights while they are computed (the times, x, the step's four
#: derivatives, their products and the stacked (rows, 4) result: :meth:`ShapedStart.blend_weights`).
BLEND_ROW_BYTES = 13 * 8


def _size(n_bytes):
    """``n_bytes`` in a unit that shows it (a limit of 1e-9 MB is not "0 MB")."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:,.1f} {unit}"
    return f"{n_bytes:,.0f} bytes" if n_bytes >= 1 else f"{n_bytes:.3g} bytes"


def check_record_size(sc, record_every=None):
    """Refuse, before any work, a record (or a shaped start's weights) larger than ``output.max_record_mb``;
    propose a recording interval that fits, or say that none does."""
    k = sc.output.record_every if record_every is None else record_every
    size = record_bytes(sc, k)
    limit = sc.output.max_record_mb * 1e6
    smallest = 3 * row_bytes(sc.layouts, sc.run_inputs.navigation)  # the first and the last rows, and the one where a run ends
    if limit < smallest:
        raise RecordTooLarge(f"output.max_record_mb = {sc.output.max_record_mb:g} MB ({_size(limit)}) is below the "
                             f"smallest record of a run ({_size(smallest)}: its first and last rows); raise it")
    if size > limit:
        rows = max(1, int(limit // row_bytes(sc.layouts, sc.run_inputs.navigation)) - 2)
        proposal = max(k + 1, -(-sc.integrator.steps // rows))
        raise RecordTooLarge(
            f"recording every {k} step(s) of {sc.integrator.steps:,} steps needs {_size(size)} of memory "
            f"(limit {_size(limit)}, output.max_record_mb); record every {proposal} steps or more "
            f"(--record-every {proposal}), or raise the limit (--max-record-mb)")
    blend = sc.reference.initial_blend_time
    if blend > 0:
        rows = 2 * min(sc.integrator.steps, math.ceil(blend / sc.integrator.h)) + 1
        if rows * BLEND_ROW_BYTES > limit:
            raise RecordTooLarge(
                f"the shaped start over reference.initial_blend_time = {blend:g} s at h = {sc.integrator.h:g} s "
                f"has {rows:,} rows of weights, {_size(rows * BLEND_ROW_BYTES)} of memory (limit {_size(limit)}, "
                "output.max_record_mb): a larger integrator.h or a shorter initial_blend_time")
    return size


def backend_of(backend):
    """The backend named ``backend`` (:func:`get_backend`), or ``backend`` itself if it is one."""
    if isinstance(backend, str):
        try:
            return get_backend(backend)
        except ValueError as exc:
            raise ArgumentError(f"backend: {exc}") from None
    if not (callable(getattr(backend, "rollout", None)) and callable(getattr(backend, "evaluate", None))):
        raise ArgumentError(f"backend must be 'auto', 'compiled', 'casadi' or an object with rollout and evaluate "
                            f"methods, got {type(backend).__name__} {backend!r}")
    return backend


def _check_positive_int(value, name):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1 or value > 2**62:
        raise ArgumentError(f"{name} must be an integer from 1 to 2**62, got {value!r}")
    return int(value)


def run_loop(sc, be, state, rec, rows, n_total, record_every, chunk_steps, progress):
    """Advance ``state`` by up to ``n_total`` steps in chunks, recording into ``rec``.

    Stops at the first event of the rollout, the wall-clock limit or Ctrl-C
    (``state.stop`` names it).  The rollout works on copies; the state, the
    hold, det_prev, the step count and the record are committed together
    after each chunk.  The loop's inputs are the scenario's
    :attr:`~auvsim.scenario.Scenario.run_inputs`, passed by name.
    """
    run = sc.run_inputs
    reference_columns = _reference_columns(sc.layouts)
    started = _time.perf_counter()
    bar = tqdm(total=n_total, unit="step", unit_scale=True, disable=not progress,
               desc=f"{sc.name} ({sc.variant})", leave=False)
    try:
        with interrupts.deferred():
            while state.step < n_total:
                n = rows.chunk_length(state.step, min(chunk_steps, n_total - state.step))
                exo = rows.chunk(state.step, n)
                work = state.copies()
                nav = None if state.nav is None else state.nav.copy()
                navigation = {} if nav is None else run.navigation.arguments(nav, rec.nav[rec.n:])
                try:
                    done, code, n_rec = be.rollout(
                        **run.loop_arguments(), p=run.parameters, n_steps=n, step0=state.step,
                        record_every=record_every, rec_x=rec.x[rec.n:], rec_y=rec.y[rec.n:], **exo.arguments,
                        **work, **navigation)
                except KeyboardInterrupt:  # raised by a backend before it changed anything
                    state.stop = events.INTERRUPTED
                    break
                recorded = (state.step + record_every - 1) // record_every * record_every + record_every * np.arange(
                    n_rec)
                rec.index[rec.n:rec.n + n_rec] = recorded
                rec.reference[rec.n:rec.n + n_rec] = exo.jet_columns(2 * (recorded - state.step), reference_columns)
                rec.n += n_rec
                state.commit(work, done)
                state.nav = nav
                bar.update(done)
                if code:
                    state.stop = events.CODE_NAMES[code]
                    break
                if interrupts.requested() is not None and state.step < n_total:  # a last chunk completed the run
                    state.stop = events.INTERRUPTED
                    break
                if _time.perf_counter() - started > sc.events.wall_time_limit and state.step < n_total:
                    state.stop = events.WALL_TIME
                    break
    finally:
        bar.close()
        state.wall = _time.perf_counter() - started
    return state


def final_record(sc, be, state, rec, rows):
    """Make sure the last accepted state is the record's last row, and in the monitor."""
    exo_end = rows.rows(state.step, 0)[0]
    vi, p = sc.run_inputs.variant_index, sc.run_inputs.parameters
    aux = np.empty(len(sc.layouts.step_aux))
    be.evaluate(vi, manifest.KIND_INDEX["aux"], [state.x, exo_end, p, state.hold], [aux])
    state.monitor.add(state.step, aux)
    if rec.n and rec.index[rec.n - 1] == state.step:
        return
    rec.x[rec.n] = state.x
    be.evaluate(vi, manifest.KIND_INDEX["outputs"], [state.x, exo_end, p, state.hold], [rec.y[rec.n]])
    if rec.nav is not None:  # the filter's last instant, as the hold's measured estimate is
        F = sc.run_inputs.navigation.layouts["filter"]
        rec.nav[rec.n] = state.nav[F.slice("record")]
    rec.index[rec.n] = state.step
    rec.reference[rec.n] = exo_end[_reference_columns(sc.layouts)]
    rec.n += 1


def event_of_run(sc, state, rec):
    """The :class:`~auvsim.core.events.Event` that ended the run, or None."""
    if state.stop is None:
        return None
    t_stop = sc.integrator.t_start + state.step * sc.integrator.h
    layouts = sc.layouts
    last_output = dict(zip(layouts.output.names, rec.y[rec.n - 1].tolist()))
    detail = events.detail(state.stop, det=float(state.det_prev[0]), det_threshold=sc.events.det_threshold,
                           theta=float(state.x[layouts.state.index("theta")]),
                           theta_limit_deg=sc.events.theta_limit_deg, t_step=t_stop,
                           last_det=last_output["decoupling_det"])
    return events.Event(state.stop, float(t_stop), dict(zip(layouts.state.names, state.x.tolist())), detail)


def attributes(sc, be, state, event, record_every, t_end, n_total):
    """The dataset attributes: what ran, how, and how it ended (NetCDF-storable)."""
    return {
        "title": f"auvsim run of scenario {sc.name!r}",
        "scenario": sc.name,
        "scenario_source": sc.source,
        "scenario_json": json.dumps(sc.raw, default=str),
        "variant": sc.variant,
        "family": sc.layouts.family,
        "law": sc.law_description(),
        "backend": be.name,
        "auvsim_version": _version(),
        "casadi_version": manifest.load()["casadi_version"],
        "h": sc.integrator.h,
        "record_every": record_every,
        "t_start": sc.integrator.t_start,
        "t_final_requested": t_end,
        "steps_requested": n_total,
        "steps_done": state.step,
        "completed": int(event is None),
        "event": event.name if event else "",
        "event_message": event.message if event else "",
        "event_json": json.dumps(event.as_dict()) if event else "",
        "wall_time_s": state.wall,
    }


def simulate(scenario, *, t_final=None, record_every=None, progress=None, backend="auto",
             chunk_steps=DEFAULT_CHUNK_STEPS):
    """Run a scenario and return its result dataset.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario, a built-in name or a TOML path (:func:`auvsim.load_scenario`).
    t_final : float, optional
        Override the scenario's end time.
    record_every : int, optional
        Record every k-th step (default: the scenario's ``output.record_every``).
    progress : bool, optional
        Show a progress bar (default: when standard error is a terminal).
    backend : {"auto", "compiled", "casadi"} or backend object
    chunk_steps : int
        Steps per call into the backend.

    Returns
    -------
    xarray.Dataset
        Time series of the states, inputs (commanded and applied), errors,
        virtual controls, det(I - G), V5 and the reference position.  Its
        attributes say whether the run completed (``completed``) and, if not,
        which event ended it (``event``, ``event_message``, ``event_json``).
    """
    run = _execute(scenario, t_final, record_every, progress, backend, _check_positive_int(chunk_steps, "chunk_steps"))
    sc, rec, n = run.scenario, run.record, run.record.n
    layouts = sc.layouts
    navigation = None
    if rec.nav is not None:
        navigation = (_navigation_rows(sc, rec, run.state), sc.run_inputs.navigation.layouts["record"].names)
    return results.make_dataset(sc.integrator.t_start + rec.index[:n] * sc.integrator.h, rec.x[:n], rec.y[:n],
                                layouts.state.names, layouts.output.names, rec.reference[:n], run.attributes,
                                monitor=run.state.monitor, navigation=navigation)


#: The events whose step the loop rejected: it had run the navigation filter at that step's start.
_REJECTED = (events.NON_FINITE, events.DECOUPLING, events.DIVERGED)


def _navigation_rows(sc, rec, state):
    """The navigation filter's recorded rows, the updates' innovations, NIS and gate decisions NaN on the rows
    that are not filter instants (the loop records the last instant's, whose update is not that row's): the rows
    between instants, and the last row unless the filter ran at its step (a step the loop then rejected)."""
    rows = rec.nav[:rec.n]
    R = sc.run_inputs.navigation.layouts["record"]
    columns = [j for g in ("innovation", "nis", "accepted", "nees") for j in range(*R.slice(g).indices(len(R)))]
    between = rec.index[:rec.n] % int(sc.run_inputs.setting("navigation_every")) != 0
    if rec.index[rec.n - 1] == state.step and state.stop not in _REJECTED:
        between[-1] = True
    rows[np.ix_(between, columns)] = np.nan
    return rows


@dataclass
class _Run:
    """A finished run: its scenario, loop state, record and attributes."""

    scenario: object
    state: LoopState
    record: Recorder
    attributes: dict


@dataclass
class Pending:
    """A run ready to step (:func:`prepare`): its scenario and backend, loop state, record, exogenous rows, the
    steps of its horizon, its recording interval and the steps per call of its chunks."""

    scenario: object
    backend: object
    state: LoopState
    record: Recorder
    rows: ExoRows
    n_total: int
    record_every: int
    chunk_steps: int


def prepare(scenario, backend, record_every, *, t_final=None, chunk_steps=None, statistics=None):
    """The :class:`Pending` run of ``scenario`` (a Scenario, a name or a path): the scenario checked (its record's
    size), its rows, its initial state and an empty record.  ``chunk_steps`` None: the chunks of a metrics-only
    run (:data:`METRICS_CHUNK_STEPS` where the rows are read in place, else :data:`DEFAULT_CHUNK_STEPS`)."""
    sc = load_scenario(scenario)
    if t_final is not None:
        sc = sc.updated({"integrator": {"t_final": t_final}})
    be = backend_of(backend)
    k = _check_positive_int(sc.output.record_every if record_every is None else record_every, "record_every")
    if chunk_steps is not None:
        chunk_steps = _check_positive_int(chunk_steps, "chunk_steps")
    check_record_size(sc, k)
    n_total = sc.run_inputs.n_steps
    rows = ExoRows(sc, n_total)
    if chunk_steps is None:  # metrics only: one call where the chunks cost no memory
        chunk_steps = METRICS_CHUNK_STEPS if rows.reads_in_place else DEFAULT_CHUNK_STEPS
    navigation = sc.run_inputs.navigation
    state = LoopState(x=sc.run_inputs.initial_state.copy(), hold=sc.run_inputs.initial_hold.copy(),
                      monitor=Monitor(sc, statistics), nav=None if navigation is None else navigation.initial.copy())
    return Pending(sc, be, state, Recorder(n_total // k + 2, sc.layouts, navigation), rows, n_total, k, chunk_steps)


def complete(pending):
    """The :class:`_Run` of a pending run that stopped: its last state recorded, its event and attributes."""
    sc, state, rec = pending.scenario, pending.state, pending.record
    final_record(sc, pending.backend, state, rec, pending.rows)
    event = event_of_run(sc, state, rec)
    return _Run(sc, state, rec, attributes(sc, pending.backend, state, event, pending.record_every,
                                           sc.integrator.t_final, pending.n_total))


def _execute(scenario, t_final, record_every, progress, backend, chunk_steps, statistics=None):
    pending = prepare(scenario, backend, record_every, t_final=t_final, chunk_steps=chunk_steps, statistics=statistics)
    run_loop(pending.scenario, pending.backend, pending.state, pending.record, pending.rows, pending.n_total,
             pending.record_every, pending.chunk_steps, sys.stderr.isatty() if progress is None else progress)
    return complete(pending)


def metrics_of(run):
    """The metrics of a finished metrics-only run (:func:`auvsim.core.metrics.from_monitor`)."""
    from . import metrics  # noqa: PLC0415

    sc, rec = run.scenario, run.record
    last = rec.n - 1
    t_end = sc.integrator.t_start + rec.index[last] * sc.integrator.h
    e_final = float(rec.y[last, sc.layouts.output.index("E")])
    return metrics.from_monitor(run.state.monitor, run.attributes, float(t_end), e_final, sc)


def simulate_metrics(scenario, *, progress=False, backend="auto", chunk_steps=None):
    """Run a scenario and return only its metrics (:func:`auvsim.core.metrics.compute`), without a dataset.

    The online monitor gives the metrics of every step, so nothing but the
    first and the last state is recorded: what a campaign that keeps metrics
    only needs.  The monitor accumulates only the statistics the metrics ask
    for (:data:`auvsim.core.metrics.MONITOR_STATISTICS`).  The metrics equal those
    of :func:`simulate_with_metrics`.  ``chunk_steps`` (steps per call into the
    loop) defaults to :data:`METRICS_CHUNK_STEPS` where the chunks read the
    cached jet in place, and to :data:`DEFAULT_CHUNK_STEPS` otherwise.  Many runs
    at once: :func:`auvsim.core.lanes.simulate_metrics_lanes`.
    """
    from . import metrics  # noqa: PLC0415

    return metrics_of(_execute(scenario, None, MAX_RECORD_EVERY, progress, backend, chunk_steps,
                               statistics=metrics.MONITOR_STATISTICS))


def evaluate(scenario, t, state, *, hold=None, backend="auto"):
    """Every named quantity of the closed loop at one time and state.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario, a built-in name or a TOML path (:func:`auvsim.load_scenario`): its parameter vector and
        its exogenous signal (the reference jet, the current, ...) at ``t``, random processes at their mean.
    t : float
        The time, s.
    state : array_like or dict
        In the order of the state layout of the scenario's family
        (``sc.layouts.state``; ``auvsim.STATE_NAMES`` for the paper's
        vehicle), or a mapping by name (every name, and no other).
    hold : array_like, optional
        The hold inputs of the plant's layout (``manifest.PAPER.hold``: the zero-order hold's flag and forces,
        then the sensors' measuring flag and measurements, 15 for the paper's family); default: no hold.
    backend : {"auto", "compiled", "casadi"} or backend object
        What evaluates the generated functions (:func:`auvsim.core.backend.get_backend`): "auto" is the
        compiled extension, or the in-process CasADi functions (with a warning) where it is absent; an object
        with ``rollout`` and ``evaluate`` methods is used as it is.

    Returns
    -------
    dict
        ``tau`` (the law before limits, (3,)), ``tau_applied`` (3,),
        ``decoupling_det``, every output of the family's output layout by
        name, and ``xdot``, the closed-loop right-hand side (in state
        order), as an array.

    Raises
    ------
    ArgumentError
        A ``state`` or ``hold`` of the wrong length (or a mapping that lacks names or has unknown ones), or an
        unknown ``backend``.
    ScenarioError
        When ``scenario`` names no valid scenario.
    """
    sc = load_scenario(scenario)
    be = backend_of(backend)
    L = sc.layouts
    names = L.state.names
    if isinstance(state, dict):
        missing = [n for n in names if n not in state]
        unknown = sorted(set(state) - set(names))
        if missing or unknown:
            raise ArgumentError(f"state lacks {missing} and has unknown names {unknown}; "
                                f"expected: {', '.join(names)}")
        state = [state[n] for n in names]
    x = np.asarray(state, dtype=float).ravel()
    if x.size != len(L.state):
        raise ArgumentError(f"state has {x.size} entries; expected {len(L.state)}: {names}")
    hold = np.zeros(len(L.hold)) if hold is None else np.asarray(hold, dtype=float).ravel()
    if hold.size != len(L.hold):
        raise ArgumentError(f"hold has {hold.size} entries; expected {len(L.hold)}: {', '.join(L.hold.names)}")
    exo = sc.exo([t])[0]
    p = sc.param_vector()
    vi = manifest.variant_index(sc.variant)
    y = np.empty(len(L.output))
    xdot = np.empty(len(L.state))
    be.evaluate(vi, manifest.KIND_INDEX["outputs"], [x, exo, p, hold], [y])
    be.evaluate(vi, manifest.KIND_INDEX["rhs"], [x, exo, p, hold], [xdot])
    out = dict(zip(L.output.names, y.tolist()))
    out["tau"] = y[L.output.slice("tau_cmd")]
    out["tau_applied"] = y[L.output.slice("tau_applied")]
    out["xdot"] = xdot
    return out


def simulate_with_metrics(scenario, *, record_every=None, progress=None, backend="auto"):
    """Run a scenario; return ``(dataset, metrics)`` (:func:`auvsim.core.metrics.compute`).

    The metrics come from the online monitor: they are those of every step,
    whatever ``record_every``.
    """
    from . import metrics  # noqa: PLC0415

    sc = load_scenario(scenario)
    ds = simulate(sc, record_every=record_every, progress=progress, backend=backend)
    return ds, metrics.compute(ds, sc)
