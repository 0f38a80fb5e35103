"""The simulation loop: chunks of compiled RK4 steps, events, progress, recording.

The whole closed loop (plant, regulator states S, estimates) is integrated
by classical RK4 with fixed step h; the controller is evaluated at every RK
stage with the reference jet at the stage time (``derivation.closed_loop``).
One call into C advances a chunk of steps; between chunks Python checks the
wall-clock limit and updates the progress bar.  Whatever ends a run, the
result holds everything up to the last accepted state.
"""

from __future__ import annotations

import json
import math
import sys
import time as _time
from importlib import metadata

import numpy as np
from tqdm import tqdm

from . import events, manifest, results
from .backend import get_backend
from .scenario import load_scenario

DEFAULT_CHUNK_STEPS = 2000


def _version():
    try:
        return metadata.version("auvsim")
    except metadata.PackageNotFoundError:
        return "unknown"


class _Recorder:
    """Preallocated arrays that the rollout writes rows into.

    Uninitialised (np.empty): only the first ``n`` rows are ever read, and
    untouched pages cost no memory.
    """

    def __init__(self, n_rows):
        self.x = np.empty((n_rows, len(manifest.STATE_NAMES)))
        self.y = np.empty((n_rows, len(manifest.OUTPUT_NAMES)))
        self.index = np.empty(n_rows, dtype=np.int64)
        self.reference = np.empty((n_rows, 3))  # p_d at the recorded times, from the exo rows
        self.n = 0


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
    sc = load_scenario(scenario)
    be = get_backend(backend) if isinstance(backend, str) else backend
    h = sc.integrator.h
    t0 = sc.integrator.t_start
    t_end = sc.integrator.t_final if t_final is None else float(t_final)
    n_total = max(0, int(round((t_end - t0) / h)))
    k = int(record_every or sc.output.record_every)
    hold_every = 0 if sc.integrator.sample_period is None else int(round(sc.integrator.sample_period / h))
    vi = manifest.variant_index(sc.variant)
    theta_limit = math.radians(sc.events.theta_limit_deg)
    det_threshold = sc.events.det_threshold
    det_sign_change = bool(sc.events.det_sign_change)
    wall_limit = sc.events.wall_time_limit

    x = sc.initial_state()
    p = sc.param_vector()
    hold = np.zeros(len(manifest.HOLD_NAMES))
    det_prev = np.zeros(1)
    rec = _Recorder(n_total // k + 2)
    step, code, stop = 0, 0, None
    if progress is None:
        progress = sys.stderr.isatty()
    started = _time.perf_counter()
    bar = tqdm(total=n_total, unit="step", unit_scale=True, disable=not progress,
               desc=f"{sc.name} ({sc.variant})", leave=False)
    try:
        while step < n_total:
            n = min(chunk_steps, n_total - step)
            exo = sc.exo(t0 + (2 * step + np.arange(2 * n + 1)) * (h / 2))
            done, code, n_rec = be.rollout(
                vi, x, exo, p, hold, hold_every, n, h, step, k, rec.x[rec.n:], rec.y[rec.n:],
                theta_limit, det_threshold, det_sign_change, det_prev)
            recorded = (step + k - 1) // k * k + k * np.arange(n_rec)
            rec.index[rec.n:rec.n + n_rec] = recorded
            rec.reference[rec.n:rec.n + n_rec] = exo[2 * (recorded - step), 0:3]
            rec.n += n_rec
            step += done
            bar.update(done)
            if code:
                stop = events.CODE_NAMES[code]
                break
            if _time.perf_counter() - started > wall_limit and step < n_total:
                stop = events.WALL_TIME
                break
    except KeyboardInterrupt:
        stop = events.INTERRUPTED
    finally:
        bar.close()
    wall = _time.perf_counter() - started

    # The final state is always in the record, whatever ended the run.
    if rec.n == 0 or rec.index[rec.n - 1] != step:
        exo_end = sc.exo([t0 + step * h])[0]
        rec.x[rec.n] = x
        be.evaluate(vi, manifest.KIND_INDEX["outputs"], [x, exo_end, p, hold], [rec.y[rec.n]])
        rec.index[rec.n] = step
        rec.reference[rec.n] = exo_end[0:3]
        rec.n += 1

    n = rec.n
    t = t0 + rec.index[:n] * h
    event = None
    if stop is not None:
        state = dict(zip(manifest.STATE_NAMES, x.tolist()))
        y_last = dict(zip(manifest.OUTPUT_NAMES, rec.y[n - 1].tolist()))
        detail = ""
        if stop == "decoupling_singularity":
            detail = f"det(I - G) = {det_prev[0]:.3g}, threshold {det_threshold:g}"
        elif stop == "theta_limit":
            detail = f"theta = {math.degrees(x[3]):.2f} deg, limit {sc.events.theta_limit_deg:g} deg"
        elif stop == "non_finite_state":
            detail = f"during the step from t = {t0 + step * h:.2f} s; last det(I - G) = {y_last['decoupling_det']:.3g}"
        event = events.Event(stop, float(t0 + step * h), state, detail)

    attrs = {
        "title": f"auvsim run of scenario {sc.name!r}",
        "scenario": sc.name,
        "scenario_source": sc.source,
        "scenario_json": json.dumps(sc.raw, default=str),
        "variant": sc.variant,
        "backend": be.name,
        "auvsim_version": _version(),
        "casadi_version": manifest.load()["casadi_version"],
        "h": h,
        "record_every": k,
        "t_start": t0,
        "t_final_requested": t_end,
        "steps_requested": n_total,
        "steps_done": step,
        "completed": int(event is None),
        "event": event.name if event else "",
        "event_message": event.message if event else "",
        "event_json": json.dumps(event.as_dict()) if event else "",
        "wall_time_s": wall,
    }
    return results.make_dataset(t, rec.x[:n], rec.y[:n], manifest.STATE_NAMES, manifest.OUTPUT_NAMES,
                                rec.reference[:n], attrs)


def evaluate(scenario, t, state, *, hold=None, backend="auto"):
    """Every named quantity of the closed loop at one time and state.

    Parameters
    ----------
    scenario : Scenario or str
    t : float
    state : array_like (len(STATE_NAMES),) or dict
        In the order of ``auvsim.STATE_NAMES``, or a mapping by name.
    hold : array_like (4,), optional
        Zero-order-hold input (flag, tau_u, tau_q, tau_r); default: no hold.

    Returns
    -------
    dict
        ``tau`` (the law before limits, (3,)), ``tau_applied`` (3,),
        ``decoupling_det``, every output of ``manifest.OUTPUT_NAMES`` by
        name, and ``xdot``, the closed-loop right-hand side (by
        ``auvsim.STATE_NAMES``), as an array.
    """
    sc = load_scenario(scenario)
    be = get_backend(backend) if isinstance(backend, str) else backend
    if isinstance(state, dict):
        missing = [n for n in manifest.STATE_NAMES if n not in state]
        if missing:
            raise ValueError(f"state lacks {missing}")
        state = [state[n] for n in manifest.STATE_NAMES]
    x = np.asarray(state, dtype=float).ravel()
    if x.size != len(manifest.STATE_NAMES):
        raise ValueError(f"state has {x.size} entries; expected {len(manifest.STATE_NAMES)}: {manifest.STATE_NAMES}")
    hold = np.zeros(len(manifest.HOLD_NAMES)) if hold is None else np.asarray(hold, dtype=float)
    exo = sc.exo([t])[0]
    p = sc.param_vector()
    vi = manifest.variant_index(sc.variant)
    y = np.empty(len(manifest.OUTPUT_NAMES))
    xdot = np.empty(len(manifest.STATE_NAMES))
    be.evaluate(vi, manifest.KIND_INDEX["outputs"], [x, exo, p, hold], [y])
    be.evaluate(vi, manifest.KIND_INDEX["rhs"], [x, exo, p, hold], [xdot])
    out = dict(zip(manifest.OUTPUT_NAMES, y.tolist()))
    out["tau"] = y[[manifest.OUTPUT_NAMES.index(f"tau_{a}_cmd") for a in "uqr"]]
    out["tau_applied"] = y[[manifest.OUTPUT_NAMES.index(f"tau_{a}") for a in "uqr"]]
    out["xdot"] = xdot
    return out
