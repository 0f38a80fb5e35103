"""Evaluation backends: the compiled extension, and an in-process CasADi fallback.

Both expose the same two calls:

``rollout(*, variant, settings, p, x, hold, det_prev, n_steps, step0, record_every, rec_x, rec_y, <rows>,
<monitor>)``
    advance up to ``n_steps`` RK4 steps, updating ``x``, ``hold`` and ``det_prev`` in place, writing
    recorded rows into ``rec_x``, ``rec_y`` and accumulating the online metrics into the monitor
    buffers; returns ``(steps_done, event_code, n_recorded)``.  Every argument is named:
    ``variant`` and ``settings`` (the loop settings, layout ``loop``) come from the run's
    :class:`~auvsim.scenario.run_inputs.RunInputs`, ``<rows>`` are
    :attr:`auvsim.core.exogenous.ExoChunk.arguments` and ``<monitor>`` :meth:`auvsim.core.monitor.Monitor.buffers`.
``evaluate(variant, kind, inputs, outputs)``
    call one generated function (``kind`` in ``manifest.KIND_INDEX``) once.

:class:`CasadiBackend` is the reference the compiled loop is tested against:
it evaluates the very same CasADi Functions (built from ``derivation``) one
step at a time, with the same event rules as the C loop in ``_core.c``.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import manifest
from .events import EV_DET, EV_DIVERGED, EV_NONE, EV_NONFINITE, EV_THETA
from .exogenous import check_row_arguments, whole_rows


class CompiledBackend:
    """The C extension ``auvsim.core._core`` (GIL released during rollouts)."""

    name = "compiled"

    def __init__(self):
        from . import _core  # noqa: PLC0415  (import error handled by get_backend)

        self._core = _core
        if tuple(_core.variants()) != manifest.variant_names():
            raise ImportError(
                f"compiled variants {_core.variants()} differ from the manifest's "
                f"{manifest.variant_names()}: reinstall auvsim"
            )
        self.rollout = _core.rollout
        self.evaluate = _core.evaluate


@lru_cache(maxsize=None)
def _casadi_functions(variant_index):
    from derivation.closed_loop import FUNCTION_KINDS, build_functions  # noqa: PLC0415
    from derivation.controller import LawOptions  # noqa: PLC0415

    name = manifest.variant_names()[variant_index]
    options = manifest.load()["variants"][name]["options"]
    functions = build_functions(name, LawOptions(**options))
    return tuple(functions[k] for k in FUNCTION_KINDS)


@lru_cache(maxsize=None)
def _casadi_navigation(family):
    from derivation.navigation import build_loop_filter  # noqa: PLC0415

    return build_loop_filter(family)


def _monitor_ranges(monitor, n_channels):
    """The (lo, hi) channel range of every statistic of a rollout's ``monitor``: all channels, or its
    optional fourth entry (the C loop's ``monitor_ranges``)."""
    if len(monitor) < 4 or monitor[3] is None:
        return [(0, n_channels)] * 4
    return [tuple(r) for r in np.asarray(monitor[3], dtype=float).reshape(4, 2).astype(int)]


def _monitor_add(monitor, ranges, segment, global_step, aux):
    """The C loop's monitor_add: the step's aux into its segment's max, min, sum, sum of squares, each
    over its range of channels (:func:`_monitor_ranges`)."""
    stats, counts, starts = monitor[:3]
    while segment + 1 < len(starts) and global_step >= starts[segment + 1]:
        segment += 1
    block = np.asarray(stats).reshape(len(starts), -1, 4)[segment]
    (lo0, hi0), (lo1, hi1), (lo2, hi2), (lo3, hi3) = ranges
    if counts[segment] == 0:
        block[lo0:hi0, 0] = aux[lo0:hi0]
        block[lo1:hi1, 1] = aux[lo1:hi1]
    else:
        block[lo0:hi0, 0] = np.maximum(block[lo0:hi0, 0], aux[lo0:hi0])
        block[lo1:hi1, 1] = np.minimum(block[lo1:hi1, 1], aux[lo1:hi1])
    block[lo2:hi2, 2] += aux[lo2:hi2]
    block[lo3:hi3, 3] += aux[lo3:hi3] * aux[lo3:hi3]
    counts[segment] += 1.0
    return segment


class CasadiBackend:
    """The same CasADi Functions, evaluated in-process once per step (slow)."""

    name = "casadi"

    def evaluate(self, variant, kind, inputs, outputs):
        f = _casadi_functions(variant)[kind]
        results = f.call([np.asarray(a, dtype=float).ravel() for a in inputs])
        for out, res in zip(outputs, results):
            np.asarray(out).reshape(-1)[:] = np.asarray(res, dtype=float).ravel()

    def rollout(self, *, variant, settings, p, x, hold, det_prev, n_steps, step0, record_every=2**62, rec_x=None,
                rec_y=None, monitor_stats=None, monitor_counts=None, monitor_starts=None, monitor_ranges=None,
                navigation=None, navigation_parameters=None, rec_navigation=None, **rows):
        check_row_arguments(rows, "rollout")
        _, step, control, outputs, _, _ = _casadi_functions(variant)
        exo = whole_rows(rows, 2 * n_steps + 1)
        loop = manifest.variant_layouts(manifest.variant_names()[variant]).loop
        s = dict(zip(loop.names, np.asarray(settings, dtype=float).tolist()))
        h, theta_index, det_index = s["h"], int(s["theta_index"]), int(s["det_index"])
        hold_every, flag, tau_start = int(s["hold_every"]), int(s["hold_flag_index"]), int(s["hold_tau_start"])
        applied_start, ntau = int(s["control_tau_hold_start"]), int(s["n_tau"])
        sensors = loop.names[loop.slice("sensor_period")][:int(s["n_sensors"])]
        nav_every = int(s["navigation_every"]) if s["navigation_filter"] > 0 else 0
        if nav_every:  # the samples go to the filter, which writes its estimate into the hold (docs/navigation.md §5)
            navigate = _casadi_navigation(manifest.family_of(manifest.variant_names()[variant]))
            raw_start, record_start = int(s["navigation_raw_start"]), int(s["navigation_record_start"])
            record = slice(record_start, record_start + int(s["navigation_record_size"]))
            samples = navigation[raw_start:raw_start + len(sensors)]
        else:
            samples = hold[int(s["sensor_hold_start"]):int(s["sensor_hold_start"]) + len(sensors)]
        measured = slice(int(s["sensor_hold_start"]), int(s["sensor_hold_start"]) + len(sensors))
        rec_x = np.empty((0, len(x))) if rec_x is None else rec_x
        rec_y = np.empty((0, 0)) if rec_y is None else rec_y
        n_rec, capacity, segment = 0, min(len(rec_x), len(rec_y)), 0
        if nav_every and rec_navigation is not None:
            capacity = min(capacity, len(rec_navigation))
        monitor = None if monitor_stats is None else (monitor_stats, monitor_counts, monitor_starts, monitor_ranges)
        if monitor is not None:
            ranges = _monitor_ranges(monitor, np.asarray(monitor[0]).size // (4 * len(monitor[2])))
        for i in range(n_steps):
            e0, e1, e2 = exo[2 * i], exo[2 * i + 1], exo[2 * i + 2]
            k = step0 + i
            fresh = np.zeros(len(sensors))
            for c, name in enumerate(sensors):
                period = int(s[name])
                error = e0[int(s["sensor_noise_start"]) + c]
                if period > 0 and k % period == 0 and not math.isnan(error):  # NaN: no sample (an outage)
                    samples[c] = x[int(s["sensor_state_start"]) + c] + error
                    fresh[c] = 1.0
            if nav_every and k % nav_every == 0:
                truth = x[int(s["sensor_state_start"]):int(s["sensor_state_start"]) + len(sensors)]
                nav_next, estimate = navigate(navigation, fresh, truth, navigation_parameters)
                navigation[:] = np.asarray(nav_next).ravel()
                hold[measured] = np.asarray(estimate).ravel()
            if hold_every > 0 and k % hold_every == 0:
                y = np.asarray(control(x, e0, p, hold)).ravel()
                hold[flag] = 1.0
                hold[tau_start:tau_start + ntau] = y[applied_start:applied_start + ntau]
            if k % record_every == 0 and n_rec < capacity:
                rec_x[n_rec] = x
                rec_y[n_rec] = np.asarray(outputs(x, e0, p, hold)).ravel()
                if nav_every and rec_navigation is not None:
                    rec_navigation[n_rec] = navigation[record]
                n_rec += 1
            x_next, aux = step(x, e0, e1, e2, p, hold, h)
            x_next, aux = np.asarray(x_next).ravel(), np.asarray(aux).ravel()
            det = float(aux[det_index])
            if math.isnan(det):
                return i, EV_NONFINITE, n_rec
            if abs(det) < s["det_threshold"] or (s["det_sign_change"] and det_prev[0] * det < 0.0):
                det_prev[0] = det
                return i, EV_DET, n_rec
            if not np.all(np.isfinite(x_next)):
                return i, EV_NONFINITE, n_rec
            if abs(x_next[theta_index]) >= s["theta_domain"]:
                return i, EV_DIVERGED, n_rec
            det_prev[0] = det
            if monitor is not None:
                segment = _monitor_add(monitor, ranges, segment, k, aux)
            if nav_every:  # the applied surge force, for the model-aided prediction
                navigation[int(s["navigation_force_start"])] += aux[int(s["navigation_force_index"])]
                navigation[int(s["navigation_force_start"]) + 1] += 1.0
            x[:] = x_next
            if abs(x[theta_index]) >= s["theta_limit"]:
                return i + 1, EV_THETA, n_rec
        return n_steps, EV_NONE, n_rec


_BACKENDS = {"compiled": CompiledBackend, "casadi": CasadiBackend}


@lru_cache(maxsize=None)
def get_backend(name="auto"):
    """Return a backend by name: "compiled", "casadi", or "auto".

    "auto" takes the compiled extension and falls back, with a warning, to the
    in-process CasADi evaluation (the same functions, about 100 times slower).
    """
    if name == "auto":
        try:
            return CompiledBackend()
        except ImportError as exc:
            if manifest.from_source_tree():
                advice = (f"auvsim was imported from its source folder ({Path(__file__).parent}), which has no "
                          "compiled extension: run from outside the repository to use the installed package, "
                          "or install in editable mode (`pip install --no-build-isolation -e .`).")
            else:
                advice = "Reinstall with `pip install .` on a machine with a C compiler."
            warnings.warn(
                f"auvsim's compiled extension cannot be used ({exc}); falling back to "
                f"in-process CasADi evaluation of the same functions, which is much slower. {advice}",
                RuntimeWarning,
                stacklevel=2,
            )
            return CasadiBackend()
    if name not in _BACKENDS:
        raise ValueError(f"unknown backend {name!r}; allowed: auto, {', '.join(_BACKENDS)}")
    return _BACKENDS[name]()
