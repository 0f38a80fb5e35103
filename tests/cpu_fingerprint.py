"""Digests of every number that enters the compiled loop, for tests/test_cpu_independence.py.

Run as ``python tests/cpu_fingerprint.py`` (in a subprocess whose ``NPY_DISABLE_CPU_FEATURES``
switches off some of NumPy's SIMD dispatch targets); prints one JSON object: name -> SHA-256 of
the bytes of a quantity, and the dispatch targets NumPy found enabled.  The scenarios cover every
path by which NumPy computes a loop input: the shaped start, rounded corners and the blend of
corner a, expressions, waves, currents, Gauss-Markov processes, sensor noise, the navigation filter's noise, the REMUS 100's
derived model, campaign designs and their distributions, a gradient and a few steps of tuning (whose optimiser calls BLAS).
"""

from __future__ import annotations

import hashlib
import json
import math
import sys

import numpy as np

import auvsim
from auvsim.campaign import plan, spec
from auvsim.core.exogenous import ExoRows
from auvsim.tune import objectives

WAYPOINTS = {"reference": {"type": "waypoints", "corner_radius": 8.0, "initial_blend_time": 20.0,
                           "points": [[10.0, 90.0, 10.0], [60.0, 90.0, 12.0], [60.0, 140.0, 20.0],
                                      [20.0, 170.0, 20.0], [-20.0, 150.0, 25.0]]}}
EXPRESSION = {"reference": {"type": "expression", "x": "40*tanh(0.01*t) + (t + 1)**1.5/100 + exp(-t/30)",
                            "y": "90 + 20*atan2(t, 50) + log(1 + t)*cosh(0.001*t)", "z": "10 + (t + 1)**0.25 + sinh(t/400)"},
              "current": {"type": "expression", "n": "0.2*exp(-t/100)", "e": "0.1*t**3/(1 + t**3)", "d": "0"}}
OCEAN = {"current": {"type": "gauss_markov", "speed": 0.3},
         "disturbance": {"waves": "jonswap", "significant_height": 2.0, "wave_components": 60,
                         "gauss_markov_std": [5.0, 0.0, 2.0, 0.5, 0.5], "sinusoid_amplitude": [1.0, 0.0, 0.0, 0.2, 0.2]},
         "sensors": {"enabled": True}}
PROFILE = {"current": {"type": "profile", "shear": "power", "surface_speed": 0.4}}
CAMPAIGN = """
[campaign]
base = "paper_remedied"
design = "{design}"
samples = {samples}
seed = 11
[vary."controller.k"]
distribution = "lognormal"
mu = [0.5, -0.7, 0.0, -0.7, -0.7]
sigma = 0.2
[vary."initial.position"]
distribution = "truncnormal"
mean = [10.0, 90.0, 10.0]
std = 2.0
low = [5.0, 85.0, 3.0]
high = [20.0, 95.0, 11.0]
[vary."reference.initial_blend_time"]
distribution = "normal"
mean = 60.0
std = 5.0
[vary."controller.A"]
distribution = "uniform"
low = [10.0, 12.0, 12.0]
high = [14.0, 16.0, 16.0]
"""


def digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
    return h.hexdigest()[:16]


def scenarios():
    base = auvsim.load_scenario("paper_remedied")
    return {
        "paper_remedied": base,
        "waypoints_rounded": base.updated(WAYPOINTS),
        "expression": base.updated(EXPRESSION),
        "ocean": base.updated(OCEAN),
        "profile_current": base.updated(PROFILE),
        "helix": auvsim.load_scenario("on_spiral"),
        "remus100_fins_rounded": auvsim.load_scenario("remus100_fins_rounded"),
        "navigated": auvsim.load_scenario("paper_remedied_navigated"),
    }


def loop_inputs(out):
    """The reference over the whole horizon, the exogenous rows of 60 s, the parameters, the start,
    and a 60-s run's last state and metrics."""
    for name, sc in scenarios().items():
        grid = np.linspace(sc.integrator.t_start, sc.integrator.t_final, 20001)
        out[f"{name}/reference"] = digest(sc.trajectory.jet(grid))
        short = sc.updated({"integrator": {"t_final": sc.integrator.t_start + 60.0}})
        n = int(round(60.0 / sc.integrator.h))
        out[f"{name}/exo_rows"] = digest(ExoRows(short, n).rows(0, n))
        out[f"{name}/parameters"] = digest(sc.param_vector(), sc.initial_state())
        if sc.run_inputs.navigation is not None:  # the filter's noise and gates (SciPy's chi-square quantiles)
            out[f"{name}/navigation_parameters"] = digest(sc.run_inputs.navigation.parameters)
        ds = auvsim.simulate(short, record_every=n, progress=False)
        out[f"{name}/run"] = digest(*(ds[v].values[-1] for v in sc.layouts.state.names))
        metrics = auvsim.core.simulation.simulate_metrics(short)
        metrics.pop("wall_time_s")
        out[f"{name}/metrics"] = hashlib.sha256(json.dumps(metrics, sort_keys=True).encode()).hexdigest()[:16]


def designs(out, folder):
    for design, samples in (("random", 64), ("lhs", 64), ("sobol", 64), ("saltelli", 8)):
        path = f"{folder}/{design}.toml"
        with open(path, "w") as f:
            f.write(CAMPAIGN.format(design=design, samples=samples))
        runs = plan(spec.load(path)).runs
        out[f"design/{design}"] = digest([v for run in runs for v in _numbers(run)])


def _numbers(run):
    yield float(run.seed)
    for _, value in run.changes:
        yield from (value if isinstance(value, (list, tuple)) else [value])


def gradient(out):
    sc = auvsim.load_scenario("paper_remedied").updated({
        "reference": {"type": "waypoints", "points": [[10.0, 90.0, 10.0], [25.0, 90.0, 10.0], [25.0, 105.0, 10.0]],
                      "initial_blend_time": 5.0},
        "controller": {"estimate_bounds": [math.inf] * 3}, "integrator": {"t_final": 25.0}})
    value = objectives.value_and_gradient(objectives.parse("corner_pnorm=1,input_energy=1"), sc, ("k1", "k2", "A_u"))
    out["gradient"] = digest([value.value], value.gradient)


def tuning(out):
    """A few L-BFGS-B iterations (SciPy's, which call BLAS: OpenBLAS picks its kernels by CPU)."""
    from auvsim.tune import tune  # noqa: PLC0415

    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 60.0}})
    result = tune(sc, ("k1", "k2", "k4"), objectives.parse("tracking=1,input_energy=1"), maxiter=3, threads=1)
    thetas = [h["theta"].values() if isinstance(h["theta"], dict) else h["theta"] for h in result.history]
    out["tuning"] = digest(result.theta, [h["value"] for h in result.history], [t for th in thetas for t in th])


def main(folder):
    from numpy._core import _multiarray_umath as umath

    out = {"_enabled": sorted(k for k in umath.__cpu_dispatch__ if umath.__cpu_features__.get(k))}
    loop_inputs(out)
    designs(out, folder)
    gradient(out)
    tuning(out)
    print(json.dumps(out, sort_keys=True))


if __name__ == "__main__":
    main(sys.argv[1])
