"""The workload itself, before any timing: the benchmark scenario runs the whole horizon, the
paper's own reference (the corners) does not, and the default built-in scenario as shipped."""

from __future__ import annotations

import dataclasses

import common
import numpy as np
import settings
from contenders import Context, build_mapaccum, c1_rollout, c2_tuned, c3_mapaccum, sim

import auvsim
from auvsim import manifest


def describe(ctx):
    """What the benchmark scenario is: its base, the changes, the start, the horizon, the variant;
    and that it runs the whole horizon with finite states."""
    sc = ctx.sc
    out = {"base": common.BASE, "changes": common.SCENARIO_CHANGES, "h": ctx.h,
           "t_final": sc.integrator.t_final, "steps": ctx.n_full, "variant": sc.variant,
           "initial": dataclasses.asdict(sc.initial), "events": dataclasses.asdict(sc.events),
           "reference": dataclasses.asdict(sc.reference), "trajectory": structure(sc.trajectory)}
    ds = auvsim.simulate(sc, record_every=100, progress=False)
    X = np.column_stack([ds[n].values for n in manifest.STATE_NAMES])
    out.update(completed=int(ds.attrs["completed"]), steps_done=int(ds.attrs["steps_done"]),
               all_finite=bool(np.isfinite(X).all()), max_E_m=float(ds["E"].max()),
               max_abs_theta_deg=float(np.degrees(np.abs(ds["theta"]).max())))
    assert out["completed"] and out["steps_done"] == ctx.n_full and out["all_finite"]
    return out


def corner_attempts():
    """The paper's own reference from the benchmark's start, for every input-limit setting tried."""
    corners = {}
    for label, extra in common.CORNER_ATTEMPTS.items():
        d = auvsim.simulate(common.corner_scenario(extra), record_every=1000, progress=False)
        corners[label] = {"completed": int(d.attrs["completed"]), "steps_done": int(d.attrs["steps_done"]),
                          "event": d.attrs["event"], "t_end_s": float(d["time"].values[-1])}
    common.log("corner attempts:", {k: (v["event"], round(v["t_end_s"], 1)) for k, v in corners.items()})
    return corners


def default_scenario(ctx):
    """The default built-in scenario as shipped, if it is a different closed loop: (its record, its
    Context if it runs the whole horizon, else None); (None, None) if it is the benchmark's law."""
    sc_default = common.default_scenario()
    if sc_default.variant == ctx.sc.variant:
        return None, None
    d = auvsim.simulate(sc_default, record_every=100, progress=False)
    out = {"name": sc_default.name, "variant": sc_default.variant, "description": sc_default.description,
           "reference": dataclasses.asdict(sc_default.reference), "trajectory": structure(sc_default.trajectory),
           "completed": int(d.attrs["completed"]), "steps_done": int(d.attrs["steps_done"]),
           "event": d.attrs["event"], "max_E_m": float(d["E"].max())}
    dflt = None
    if d.attrs["completed"] and d.attrs["steps_done"] == ctx.n_full:
        dflt = Context(sc_default)
        n = settings.EQUALITY_STEPS
        _, xa, _ = c1_rollout(dflt, n)
        out["equality"] = {key: float(np.max(np.abs(fn(dflt, n)[1] - xa)))
                           for key, fn in (("c2", c2_tuned), ("c3", c3_mapaccum), ("simulate", sim))}
        build_mapaccum(dflt, settings.DEFAULT_HORIZONS["c3"])
    common.log("default scenario:", out)
    return out, dflt


def structure(reference):
    """The classes a built reference is made of, e.g. ``ShapedStart(Sequence(...))``."""
    inner = getattr(reference, "base", None)
    return f"{type(reference).__name__}({structure(inner) if inner is not None else '...'})"


def paper_reference():
    """The paper's own reference (corners, the input limits of settings.PAPER_REFERENCE) over its
    first steps: (scenario, exo rows, parameters, corners passed), for the bare-rollout comparison."""
    sc = common.corner_scenario(common.CORNER_ATTEMPTS[settings.PAPER_REFERENCE["attempt"]])
    n, h = settings.PAPER_REFERENCE["steps"], sc.integrator.h
    exo = sc.exo(sc.integrator.t_start + np.arange(2 * n + 1) * (h / 2))
    t_end = sc.integrator.t_start + n * h
    corners = [label for label, t in sc.trajectory.corners if t <= t_end]
    return sc, exo, sc.param_vector(), corners
