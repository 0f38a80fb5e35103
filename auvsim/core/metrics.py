"""Summary metrics of a run: tracking errors, per-corner errors, input peaks, saturation."""

from __future__ import annotations

import math

import numpy as np

from .. import formatting
from . import monitor, results


def corner_windows(corners, t_end):
    """(label, t_start, t_stop) for each corner: from the corner to the next one (or the end)."""
    times = [t for _, t in corners] + [t_end]
    return [(label, t, times[i + 1]) for i, (label, t) in enumerate(corners)]


def compute(ds, scenario):
    """Metrics of one result dataset as a JSON-serialisable dict.

    They come from the online monitor of the run (:mod:`auvsim.core.monitor`),
    which covers every state of the run whatever the recording interval:

    - ``tracking``: max, RMS and final of E, and max of E after the first
      100 s (the initial transient);
    - ``corners``: for every corner of the reference, the maximum E from the
      corner to the next corner (or the end of the run); null where the run
      did not reach it;
    - ``inputs``: peaks of the commanded and applied inputs, and the time the
      commanded input spent beyond its limit;
    - ``velocity_errors``: peaks of e_u, e_q, e_r (over the run, and from the
      first corner on) and of the regulated outputs (S, or (B/A) e);
    - ``theta_max_deg``, ``decoupling_det_min`` and ``_max``;
    - ``environment``: the time-averaged current speed and the RMS of the
      measurement error of every measured plant state (what the controller
      sees minus the truth; zero without sensors; none on the REMUS 100,
      whose controller sees the true state);
    - ``actuators`` (the REMUS 100 only, docs/remus100_study.md): the peak
      roll angle, the slowest and fastest speed through the water, and for
      the shaft speed, the stern planes and the rudder the peak the
      allocation asks for, the peak the actuator reaches, its limit and the
      time the allocation asks beyond the limit (in "forces" mode: what the
      fins and propeller would need);
    - ``event``: what ended the run early, or null.
    """
    mon = monitor.Monitor.from_dataset(ds)
    if mon is None:
        raise ValueError("this result has no online monitor (written by an older auvsim); rerun the scenario")
    return from_monitor(mon, ds.attrs, float(ds["time"].values[-1]), float(ds["E"].values[-1]), scenario)


def from_monitor(mon, attrs, t_end, E_final, scenario):
    """The metrics of :func:`compute` from a run's monitor, its attributes (those of
    :func:`auvsim.core.simulation.attributes`), its last time and its last E, without a result dataset."""
    h = float(attrs["h"])
    t0 = float(attrs["t_start"])
    units = {name: entry[0] for name, entry in results.VARIABLES.items()}
    out = {
        "scenario": attrs["scenario"],
        "variant": attrs["variant"],
        "completed": bool(attrs["completed"]),
        "t_end": t_end,
        "steps_done": int(attrs["steps_done"]),
        "wall_time_s": float(attrs["wall_time_s"]),
        "event": results.event_of_attributes(attrs),
        "tracking": {
            "E_max": _or_nan(mon.maximum("E")),
            "E_rms": _or_nan(mon.rms("E")),
            "E_final": E_final,
            "E_max_after_100s": mon.maximum("E", t_start=t0 + monitor.TRANSIENT_S),
        },
        "corners": {},
        "inputs": {},
        "theta_max_deg": float(np.degrees(_or_nan(mon.peak("theta")))),
        "decoupling_det_min": _or_nan(mon.minimum("decoupling_det")),
        "decoupling_det_max": _or_nan(mon.maximum("decoupling_det")),
    }
    for label, start, stop in corner_windows(scenario.trajectory.corners, scenario.integrator.t_final):
        reached = t_end >= start
        # the last window runs to the end of the run, its final state included
        last = stop >= scenario.integrator.t_final
        value = mon.maximum("E", t_start=start, t_stop=math.inf if last else stop) if reached else None
        out["corners"][label] = {"t_corner": start, "E_max": value,
                                 "window_s": [start, min(stop, t_end)] if reached else None}
    for axis, limit in zip("uqr", scenario.limits.tau_max):
        out["inputs"][f"tau_{axis}"] = {
            "units": units[f"tau_{axis}"],
            "peak_commanded": _or_nan(mon.peak(f"tau_{axis}_cmd")),
            "peak_applied": _or_nan(mon.peak(f"tau_{axis}")),
            "limit": limit if math.isfinite(limit) else None,
            "time_beyond_limit_s": mon.total(f"beyond_{axis}") * h,
        }
    first_corner = scenario.trajectory.corners[0][1] if scenario.trajectory.corners else math.inf
    out["velocity_errors"] = {
        f"e_{axis}": {
            "units": units[f"e_{axis}"],
            "peak": _or_nan(mon.peak(f"e_{axis}")),
            "peak_at_corners": mon.peak(f"e_{axis}", t_start=first_corner),
            "peak_regulated": _or_nan(mon.peak(f"regulated_{axis}")),
        }
        for axis in "uqr"
    }
    measured = [c[len("meas_err_"):] for c in mon.aux.names if c.startswith("meas_err_")]
    count = float(np.sum(mon.counts))
    out["environment"] = {
        "current_speed_mean": mon.total("current_speed") / count if count else math.nan,
        "measurement_error_rms": {n: _or_nan(mon.rms(f"meas_err_{n}")) for n in measured},
    }
    if mon.has("phi"):
        out["actuators"] = actuator_metrics(mon, scenario, h)
    return out


#: The REMUS 100's actuators: name, unit, and the factor from the internal unit (rpm, rad).
ACTUATORS = (("n", "rpm", 1.0), ("delta_s", "deg", 180.0 / math.pi), ("delta_r", "deg", 180.0 / math.pi))


#: What :func:`from_monitor` asks of a run's monitor, by statistic: a metrics-only run accumulates
#: each statistic over the smallest range of channels that holds these (:func:`auvsim.core.monitor.statistic_ranges`);
#: asking its monitor for a statistic outside that range raises.
_PEAKS = ("theta", *(f"tau_{a}{kind}" for a in "uqr" for kind in ("", "_cmd")),
          *(f"{group}_{a}" for group in ("e", "regulated") for a in "uqr"),
          "phi", *(f"{name}_{kind}" for name, _, _ in ACTUATORS for kind in ("alloc", "out")))
MONITOR_STATISTICS = {
    "max": ("E", "decoupling_det", "U_r", *_PEAKS),
    "min": ("decoupling_det", "U_r", *_PEAKS),
    "sum": ("beyond_*", "current_speed", "saturated_*"),
    "sumsq": ("E", "meas_err_*"),
}


def actuator_metrics(mon, scenario, h):
    """Roll, speed and the actuators of a REMUS 100 run (docs/remus100_study.md), from the monitor."""
    params = dict(zip(scenario.layouts.param.names, scenario.param_vector()))
    out = {"roll_max_deg": float(np.degrees(_or_nan(mon.peak("phi")))),
           "speed_min": _or_nan(mon.minimum("U_r")), "speed_max": _or_nan(mon.maximum("U_r"))}
    for name, unit, scale in ACTUATORS:
        out[name] = {
            "units": unit,
            "peak_allocated": _or_nan(mon.peak(f"{name}_alloc")) * scale,
            "peak_output": _or_nan(mon.peak(f"{name}_out")) * scale,
            "limit": params[f"{name}_max"] * scale,
            "time_saturated_s": mon.total(f"saturated_{name}") * h,
        }
    return out


def _or_nan(value):
    return math.nan if value is None else value


#: Flat metric name -> (units, description): the variables of a campaign's result.
METRIC_INFO = {
    "completed": ("1", "1 if the run reached its end time, 0 if an event ended it"),
    "event": ("", "the event that ended the run early ('' if none)"),
    "event_time": ("s", "time of that event (NaN if none)"),
    "t_end": ("s", "time of the last accepted state"),
    "E_max": ("m", "largest position error E over the run"),
    "E_rms": ("m", "RMS of E over the run"),
    "E_final": ("m", "E at the last state"),
    "E_max_after_100s": ("m", "largest E after the first 100 s (NaN if not reached)"),
    "corner_E_max": ("m", "largest E from each corner to the next (NaN if not reached)"),
    "theta_max_deg": ("deg", "largest |theta|"),
    "decoupling_det_min": ("1", "smallest det(I - G)"),
    "decoupling_det_max": ("1", "largest det(I - G)"),
    **{f"tau_{a}_{what}": (unit, f"{label} of tau_{a}")
       for a, unit in (("u", "N"), ("q", "N m"), ("r", "N m"))
       for what, label in (("peak_commanded", "peak |commanded|"), ("peak_applied", "peak |applied|"))},
    **{f"tau_{a}_time_beyond_limit_s": ("s", f"time the commanded tau_{a} spent beyond its limit") for a in "uqr"},
    **{f"e_{a}_{what}": (unit, f"{label} of e_{a}")
       for a, unit in (("u", "m/s"), ("q", "rad/s"), ("r", "rad/s"))
       for what, label in (("peak", "peak |.|"), ("peak_at_corners", "peak |.| from the first corner on"),
                           ("peak_regulated", "peak |regulated output| (S, or (B/A) e for linear regulation)"))},
    "current_speed_mean": ("m/s", "time-averaged current speed"),
    "roll_max_deg": ("deg", "largest |phi| (REMUS 100; NaN for the paper's vehicle)"),
    "speed_min": ("m/s", "slowest speed through the water (REMUS 100)"),
    **{f"{a}_{what}": (unit, f"{label} of {a} (REMUS 100)")
       for a, unit, _ in ACTUATORS
       for what, label in (("peak_allocated", "peak |allocation| (what the demand needs)"),
                           ("peak_output", "peak |actuator output|"),
                           ("time_saturated_s", "time the allocation asked beyond the limit"))},
    **{f"measurement_error_rms_{n}": (unit, f"RMS of the measurement error of {n} (zero without sensors)")
       for n, unit in (("x", "m"), ("y", "m"), ("z", "m"), ("theta", "rad"), ("psi", "rad"), ("u", "m/s"),
                       ("v", "m/s"), ("w", "m/s"), ("q", "rad/s"), ("r", "rad/s"))},
}


def flatten(m):
    """The metrics of one run as flat ``{name: value}`` (names of :data:`METRIC_INFO`);
    ``corner_E_max`` is a dict label -> value."""
    nan = math.nan
    event = m["event"]
    flat = {
        "completed": bool(m["completed"]),
        "event": event["name"] if event else "",
        "event_time": event["time"] if event else nan,
        "t_end": m["t_end"],
        **{k: (nan if v is None else v) for k, v in m["tracking"].items()},
        "corner_E_max": {label: (nan if c["E_max"] is None else c["E_max"]) for label, c in m["corners"].items()},
        "theta_max_deg": m["theta_max_deg"],
        "decoupling_det_min": m["decoupling_det_min"],
        "decoupling_det_max": m["decoupling_det_max"],
    }
    for name, entry in m["inputs"].items():
        for what in ("peak_commanded", "peak_applied", "time_beyond_limit_s"):
            flat[f"{name}_{what}"] = entry[what]
    for name, entry in m["velocity_errors"].items():
        for what in ("peak", "peak_at_corners", "peak_regulated"):
            flat[f"{name}_{what}"] = nan if entry[what] is None else entry[what]
    flat["current_speed_mean"] = m["environment"]["current_speed_mean"]
    if "actuators" in m:
        a = m["actuators"]
        flat["roll_max_deg"], flat["speed_min"] = a["roll_max_deg"], a["speed_min"]
        for name, _, _ in ACTUATORS:
            for what in ("peak_allocated", "peak_output", "time_saturated_s"):
                flat[f"{name}_{what}"] = a[name][what]
    for name, value in m["environment"]["measurement_error_rms"].items():
        flat[f"measurement_error_rms_{name}"] = value
    return flat


def to_json(metrics):
    """Strict JSON text (NaN and inf written as null)."""
    return formatting.to_json(metrics)
