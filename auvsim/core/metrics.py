"""Summary metrics of a run: tracking errors, per-corner errors, input peaks, saturation, the water.

Each metric is declared once (:class:`auvsim.metric_spec.Metric`: where it sits in
``metrics.json``, its campaign name, units, description and how it is computed); :data:`METRICS`
holds the common ones and each plant adds its own (:attr:`auvsim.plants.base.PlantType.metrics`:
the REMUS 100's actuators).  Everything else is derived from the declarations: the nested
``metrics.json`` (:func:`from_monitor`), the flat metrics of a campaign (:func:`flatten`), their
units (:data:`METRIC_INFO`) and what a metrics-only run's monitor accumulates
(:data:`MONITOR_STATISTICS`).  docs/extending.md §3 adds a metric.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from functools import cached_property

from .. import formatting, manifest, plants
from ..metric_spec import Metric, Statistic, Value
from . import monitor, results

DEGREES = 180.0 / math.pi


def corner_windows(corners, t_end):
    """(label, t_start, t_stop) for each corner: from the corner to the next one (or the end)."""
    times = [t for _, t in corners] + [t_end]
    return [(label, t, times[i + 1]) for i, (label, t) in enumerate(corners)]


@dataclass(frozen=True)
class Corner:
    """One corner's window: from its time to the next corner's (the last runs to the end of the run)."""

    label: str
    start: float
    stop: float
    last: bool


@dataclass
class RunSummary:
    """What the metrics are computed from: a run's monitor, its attributes (those of
    :func:`auvsim.core.simulation.attributes`), its last time and last E, and its scenario."""

    monitor: object
    attrs: dict
    t_end: float
    E_final: float
    scenario: object

    @property
    def h(self):
        return float(self.attrs["h"])

    @property
    def event(self):
        return results.event_of_attributes(self.attrs)

    @cached_property
    def parameters(self):
        return dict(zip(self.scenario.layouts.param.names, self.scenario.param_vector()))

    @cached_property
    def corners(self):
        t_final = self.scenario.integrator.t_final
        return [Corner(label, start, stop, stop >= t_final)
                for label, start, stop in corner_windows(self.scenario.trajectory.corners, t_final)]

    def reached(self, corner):
        return self.t_end >= corner.start

    def statistic(self, s, corner=None):
        """The value of a :class:`~auvsim.metric_spec.Statistic` in this run (``corner``: its window)."""
        window = {}
        if s.window == "after_transient":
            window = {"t_start": float(self.attrs["t_start"]) + monitor.TRANSIENT_S}
        elif s.window == "from_first_corner":
            window = {"t_start": self.corners[0].start if self.corners else math.inf}
        elif s.window == "corner":
            if not self.reached(corner):
                return s.missing
            # the last window runs to the end of the run, its final state included
            window = {"t_start": corner.start, "t_stop": math.inf if corner.last else corner.stop}
        value = getattr(self.monitor, s.query)(s.channel, **window)
        if value is None:
            return s.missing
        scale = self.h if s.scale == "h" else s.scale
        return value if scale == 1.0 else value * scale


#: The plant states whose error (what the controller reads - truth) the monitor holds: meas_err_<name> (the
#: paper's plant states; the REMUS 100's roll and its rate are not read by a law).
SEEN_STATES = manifest.STATE.group_names("plant")
POSITION_ERRORS = tuple(f"meas_err_{n}" for n in "xyz")


def _has_position_errors(run):
    return all(run.monitor.has(c) for c in POSITION_ERRORS)


def _position_error_rms(run):
    """sqrt(rms(e_x)^2 + rms(e_y)^2 + rms(e_z)^2) over the run, None where the plant has no such channels."""
    if not _has_position_errors(run):
        return None
    values = [run.monitor.rms(c) for c in POSITION_ERRORS]
    return None if any(v is None for v in values) else math.sqrt(sum(v * v for v in values))


def _corner_position_error_peak(run, corner):
    """The largest peak |error| of x, y and z in the corner's window (None if not reached or no channels)."""
    if not _has_position_errors(run):
        return None
    values = [run.statistic(Statistic("peak", c, "corner", missing=None), corner) for c in POSITION_ERRORS]
    return None if any(v is None for v in values) else max(values)


def _units(name):
    return results.VARIABLES[name][0]


def _constant(value):
    return Value(lambda run: value)


#: The common metrics, in the order of metrics.json.
METRICS = (
    Metric(("scenario",), None, "", "the scenario's name", Value(lambda r: r.attrs["scenario"])),
    Metric(("variant",), None, "", "the generated law it ran", Value(lambda r: r.attrs["variant"])),
    Metric(("completed",), "completed", "1", "1 if the run reached its end time, 0 if an event ended it",
           Value(lambda r: bool(r.attrs["completed"]))),
    Metric(("t_end",), "t_end", "s", "time of the last accepted state", Value(lambda r: r.t_end)),
    Metric(("steps_done",), None, "1", "accepted steps", Value(lambda r: int(r.attrs["steps_done"]))),
    Metric(("wall_time_s",), None, "s", "wall time of the run", Value(lambda r: float(r.attrs["wall_time_s"]))),
    Metric(("event",), (("event", "", "the event that ended the run early ('' if none)",
                         lambda e: e["name"] if e else ""),
                        ("event_time", "s", "time of that event (NaN if none)", lambda e: e["time"] if e else math.nan)),
           "", "the event that ended the run early, or null", Value(lambda r: r.event)),
    Metric(("tracking", "E_max"), "E_max", "m", "largest position error E over the run", Statistic("maximum", "E")),
    Metric(("tracking", "E_rms"), "E_rms", "m", "RMS of E over the run", Statistic("rms", "E")),
    Metric(("tracking", "E_final"), "E_final", "m", "E at the last state", Value(lambda r: r.E_final)),
    Metric(("tracking", "E_max_after_100s"), "E_max_after_100s", "m",
           "largest E after the first 100 s (NaN if not reached)",
           Statistic("maximum", "E", "after_transient", missing=None)),
    # the path-frame errors of LOS guidance, for every family (docs/baselines.md §1.1)
    *(m for axis, name in (("cross", "e_cross"), ("vertical", "e_vertical"), ("along", "e_along")) for m in (
        Metric(("track", f"{axis}_rms"), f"{axis}_track_rms", "m", f"RMS of the {axis}-track error over the run",
               Statistic("rms", name)),
        Metric(("track", f"{axis}_peak_after_100s"), f"{axis}_track_peak_after_100s", "m",
               f"peak |{axis}-track error| after the first 100 s (NaN if not reached)",
               Statistic("peak", name, "after_transient", missing=None)),
        Metric(("track", f"{axis}_peak_at_corners"), f"{axis}_track_peak_at_corners", "m",
               f"peak |{axis}-track error| from the first corner on (NaN if not reached)",
               Statistic("peak", name, "from_first_corner", missing=None)),
    )),
    Metric(("corners", "{corner}", "t_corner"), None, "s", "time of the corner", Value(lambda r, c: c.start)),
    Metric(("corners", "{corner}", "E_max"), "corner_E_max", "m",
           "largest E from each corner to the next (NaN if not reached)",
           Statistic("maximum", "E", "corner", missing=None)),
    Metric(("corners", "{corner}", "window_s"), None, "s", "the window of the corner's E_max",
           Value(lambda r, c: [c.start, min(c.stop, r.t_end)] if r.reached(c) else None)),
    *(m for a in "uqr" for m in (
        Metric(("inputs", f"tau_{a}", "units"), None, "", f"units of tau_{a}", _constant(_units(f"tau_{a}"))),
        Metric(("inputs", f"tau_{a}", "peak_commanded"), f"tau_{a}_peak_commanded", _units(f"tau_{a}"),
               f"peak |commanded| of tau_{a}", Statistic("peak", f"tau_{a}_cmd")),
        Metric(("inputs", f"tau_{a}", "peak_applied"), f"tau_{a}_peak_applied", _units(f"tau_{a}"),
               f"peak |applied| of tau_{a}", Statistic("peak", f"tau_{a}")),
        Metric(("inputs", f"tau_{a}", "rms_applied"), f"tau_{a}_rms_applied", _units(f"tau_{a}"),
               f"RMS of the applied tau_{a} over the run (its square times the duration: the control energy)",
               Statistic("rms", f"tau_{a}")),
        Metric(("inputs", f"tau_{a}", "limit"), None, _units(f"tau_{a}"), f"the limit of tau_{a} (null: none)",
               Value(lambda r, i="uqr".index(a): (lambda v: v if math.isfinite(v) else None)(
                   r.scenario.limits.tau_max[i]))),
        Metric(("inputs", f"tau_{a}", "time_beyond_limit_s"), f"tau_{a}_time_beyond_limit_s", "s",
               f"time the commanded tau_{a} spent beyond its limit", Statistic("total", f"beyond_{a}", scale="h")),
    )),
    Metric(("theta_max_deg",), "theta_max_deg", "deg", "largest |theta|", Statistic("peak", "theta", scale=DEGREES)),
    Metric(("decoupling_det_min",), "decoupling_det_min", "1", "smallest det(I - G)",
           Statistic("minimum", "decoupling_det")),
    Metric(("decoupling_det_max",), "decoupling_det_max", "1", "largest det(I - G)",
           Statistic("maximum", "decoupling_det")),
    *(m for a in "uqr" for m in (
        Metric(("velocity_errors", f"e_{a}", "units"), None, "", f"units of e_{a}", _constant(_units(f"e_{a}"))),
        Metric(("velocity_errors", f"e_{a}", "peak"), f"e_{a}_peak", _units(f"e_{a}"), f"peak |.| of e_{a}",
               Statistic("peak", f"e_{a}")),
        Metric(("velocity_errors", f"e_{a}", "peak_at_corners"), f"e_{a}_peak_at_corners", _units(f"e_{a}"),
               f"peak |.| from the first corner on of e_{a}",
               Statistic("peak", f"e_{a}", "from_first_corner", missing=None)),
        Metric(("velocity_errors", f"e_{a}", "peak_regulated"), f"e_{a}_peak_regulated", _units(f"e_{a}"),
               f"peak |regulated output| (S, or (B/A) e for linear regulation) of e_{a}",
               Statistic("peak", f"regulated_{a}")),
    )),
    Metric(("environment", "current_speed_mean"), "current_speed_mean", "m/s", "time-averaged current speed",
           Value(lambda r: (lambda n: r.monitor.total("current_speed") / n if n else math.nan)(
               float(sum(r.monitor.counts))), reads={"sum": ("current_speed",)})),
    *(Metric(("environment", "measurement_error_rms", n), f"measurement_error_rms_{n}", _units(n),
             f"RMS of the measurement error of {n} (zero without sensors)", Statistic("rms", f"meas_err_{n}"))
      for n in SEEN_STATES),
    # what the controller reads minus the truth: the filter's error with [navigation] (docs/navigation.md §5.6)
    Metric(("navigation", "position_error_rms"), "nav_position_error_rms", "m",
           "RMS of the 3-D error of the position the controller reads (the filter's with [navigation], "
           "the sensors' without, zero with perfect measurement; null for a plant without these channels)",
           Value(lambda r: _position_error_rms(r), reads={"sumsq": POSITION_ERRORS})),
    *(Metric(("navigation", "error_peak", n), f"nav_error_peak_{n}", _units(n),
             f"peak |error| of the {n} the controller reads over the run", Statistic("peak", f"meas_err_{n}"))
      for n in SEEN_STATES),
    *(Metric(("navigation", "error_peak_at_corners", n), f"nav_error_peak_at_corners_{n}", _units(n),
             f"peak |error| of the {n} the controller reads from the first corner on (NaN if not reached)",
             Statistic("peak", f"meas_err_{n}", "from_first_corner", missing=None))
      for n in SEEN_STATES),
    Metric(("corners", "{corner}", "position_error_peak"), "corner_position_error_peak", "m",
           "largest |error| of x, y or z the controller reads from each corner to the next (NaN if not reached)",
           Value(lambda r, c: _corner_position_error_peak(r, c), reads={"max": POSITION_ERRORS,
                                                                          "min": POSITION_ERRORS})),
)


def declared(scenario=None):
    """The metrics of a run of ``scenario`` (the common ones and its plant's), or of every plant."""
    kinds = [scenario.plant_type] if scenario is not None else plants.all_types()
    return METRICS + tuple(m for kind in kinds for m in kind.metrics)


def _flats(metric):
    """(flat name, units, description, function of the metrics.json value) of a metric's campaign variables."""
    if metric.flat is None:
        return ()
    if isinstance(metric.flat, str):
        return ((metric.flat, metric.units, metric.description, lambda v: math.nan if v is None else v),)
    return metric.flat


@functools.lru_cache(maxsize=4)
def _metric_info(metrics):
    return {name: (units, doc) for m in metrics for name, units, doc, _ in _flats(m)}


@functools.lru_cache(maxsize=4)
def _monitor_statistics(metrics):
    out = {}
    for m in metrics:
        for statistic, channels in m.compute.needs().items():
            out[statistic] = tuple(dict.fromkeys(out.get(statistic, ()) + tuple(channels)))
    return out


def __getattr__(name):
    """``METRIC_INFO`` and ``MONITOR_STATISTICS``, derived from the declarations when they are read.

    ``METRIC_INFO``: flat metric name -> (units, description), the variables of a campaign's result.
    ``CORNER_METRICS``: the flat names of the metrics with one value per corner (``corner_E_max``, ...).
    ``MONITOR_STATISTICS``: what :func:`from_monitor` asks of a run's monitor, by statistic; a
    metrics-only run accumulates each statistic over the smallest range of channels that holds these
    (:func:`auvsim.core.monitor.statistic_ranges`), and asking its monitor for a statistic outside that
    range raises.
    """
    if name == "METRIC_INFO":
        return _metric_info(declared())
    if name == "MONITOR_STATISTICS":
        return _monitor_statistics(declared())
    if name == "CORNER_METRICS":
        return tuple(flat for m in declared() if m.per_corner for flat, *_ in _flats(m))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def compute(ds, scenario):
    """Metrics of one result dataset as a JSON-serialisable dict (the declarations of :data:`METRICS`
    and of the scenario's plant, in their order).

    They come from the online monitor of the run (:mod:`auvsim.core.monitor`), which covers every
    state of the run whatever the recording interval.
    """
    mon = monitor.Monitor.from_dataset(ds)
    if mon is None:
        raise ValueError("this result has no online monitor (written by an older auvsim); rerun the scenario")
    return from_monitor(mon, ds.attrs, float(ds["time"].values[-1]), float(ds["E"].values[-1]), scenario)


def from_monitor(mon, attrs, t_end, E_final, scenario):
    """The metrics of :func:`compute` from a run's monitor, its attributes, its last time and its last E,
    without a result dataset."""
    run = RunSummary(mon, attrs, t_end, E_final, scenario)
    out = {}
    for metric in declared(scenario):
        if isinstance(metric.compute, Statistic) and not mon.has(metric.compute.channel):
            _container(out, metric.path[:-1])  # a channel this family does not have (measurements)
            continue
        if not metric.per_corner:
            _put(out, metric.path, _evaluate(metric, run))
            continue
        _container(out, metric.path[:metric.path.index("{corner}")])
        for corner in run.corners:
            path = tuple(corner.label if p == "{corner}" else p for p in metric.path)
            _put(out, path, _evaluate(metric, run, corner))
    return out


def _evaluate(metric, run, corner=None):
    if isinstance(metric.compute, Statistic):
        return run.statistic(metric.compute, corner)
    return metric.compute.function(run, corner) if corner is not None else metric.compute.function(run)


def _container(out, path):
    for key in path:
        out = out.setdefault(key, {})
    return out


def _put(out, path, value):
    _container(out, path[:-1])[path[-1]] = value


def _get(m, path):
    for key in path:
        if not isinstance(m, dict) or key not in m:
            raise KeyError(key)
        m = m[key]
    return m


def flatten(m):
    """The metrics of one run (:func:`from_monitor`) as flat ``{name: value}`` (names of
    :data:`METRIC_INFO`; None becomes NaN); ``corner_E_max`` is a dict label -> value.  Metrics the run
    does not have (another plant's) are left out."""
    flat = {}
    for metric in declared():
        for name, _, _, convert in _flats(metric):
            if metric.per_corner:
                head = metric.path[:metric.path.index("{corner}")]
                tail = metric.path[metric.path.index("{corner}") + 1:]
                flat[name] = {label: convert(_get(c, tail)) for label, c in _get(m, head).items()}
                continue
            try:
                flat[name] = convert(_get(m, metric.path))
            except KeyError:
                continue
    return flat


def to_json(metrics):
    """Strict JSON text (NaN and inf written as null)."""
    return formatting.to_json(metrics)
