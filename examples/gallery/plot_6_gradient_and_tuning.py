"""
Exact gradients and a tuning step
=================================

auvsim can differentiate the outcome of a whole compiled run with respect to any run-time parameter
of the controller (docs/tuning.md §1). The gradient is that of the discrete run, propagated through
every RK4 step as forward sensitivities, or by an adjoint sweep. This example takes the gradient of a
weighted objective with respect to three gains and checks one component against central finite
differences. It then lets :func:`auvsim.tune.tune` (L-BFGS-B) take a few steps.
"""

# %%
# A short scenario with corners
# -----------------------------
# The default law on a 40 s waypoint path with two right-angle corners. The default scenario's
# corners come only after 1000 s. The estimates are left unbounded: the projection of D5 makes the
# objective jump by small amounts, and finite differences across such a jump disagree with the
# gradient (docs/tuning.md §2).
import math
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import tomli_w

import auvsim
from auvsim.formatting import toml_ready
from auvsim.tune import objectives, optimize

sc = auvsim.load_scenario("paper_remedied").updated({
    "scenario": {"name": "two_corners", "description": "the default law on a 40 s path with two right angles"},
    "controller": {"estimate_bounds": [math.inf] * 3},
    "reference": {"type": "waypoints", "points": [[10.0, 90.0, 10.0], [25.0, 90.0, 10.0], [25.0, 105.0, 10.0],
                                                  [40.0, 105.0, 10.0]], "speed": 1.0, "initial_blend_time": 5.0},
    "initial": {"velocity": [0.5, 0.0, 0.0, 0.0, 0.0]},
    "integrator": {"t_final": 40.0},
})
print(sc.name, "corners", sc.trajectory.corners, "gains k1..k5", sc.controller.k)

# %%
# The objective and its gradient
# ------------------------------
# An objective is a weighted sum of named terms, parsed from text and never evaluated
# (:func:`auvsim.tune.objectives.parse`). ``tracking`` is the mean of E², ``corner_pnorm`` a smooth
# maximum of E in each corner window, and ``input_energy`` the mean squared input relative to the
# limits. :func:`~auvsim.tune.objectives.value_and_gradient` runs the scenario once with the
# sensitivities to the named parameters. The adjoint mode gives the same numbers at a cost that
# does not grow with the number of parameters (docs/tuning.md §8).
objective = objectives.parse("tracking=1,corner_pnorm=1,input_energy=0.1")
names = ("k1", "k2", "k4")
forward = objectives.value_and_gradient(objective, sc, names)
adjoint = objectives.value_and_gradient(objective, sc, names, mode="adjoint")
print(f"objective {objective.describe()} = {forward.value:.6f}")
print("terms:", {k: round(v, 6) for k, v in forward.terms.items()})
for name, g_forward, g_adjoint in zip(names, forward.gradient, adjoint.gradient):
    print(f"  d objective / d {name}: forward {g_forward:+.9f}, adjoint {g_adjoint:+.9f}")
assert forward.completed and forward.value == adjoint.value
assert np.allclose(forward.gradient, adjoint.gradient, rtol=1e-9, atol=0)

# %%
# Against central finite differences
# ----------------------------------
# The gradient needs a parameter vector; ``p`` replaces the scenario's own. The step is a relative
# 1e-5 of k1, as in the checks of docs/tuning.md §3. On this smooth run the two agree to 1e-7
# relative or better.
p0 = sc.param_vector()
i = sc.layouts.param.index("k1")
k1 = p0[i]
step = 1e-5 * k1


def value_at(k1_value):
    p = p0.copy()
    p[i] = k1_value
    return objectives.value_and_gradient(objective, sc, ("k1",), p=p).value


central = (value_at(k1 + step) - value_at(k1 - step)) / (2 * step)
relative = abs(central - forward.gradient[0]) / abs(forward.gradient[0])
print(f"d objective / d k1: exact {forward.gradient[0]:+.10f}, central difference {central:+.10f}, "
      f"relative difference {relative:.1e}")
assert relative < 1e-5

# %%
# The objective along k1
# ----------------------
# The objective over k1 from half to twice its value, with the tangent line that the gradient gives
# at the paper's k1 = 2.
k1_values = k1 * np.linspace(0.5, 2.0, 13)
values = [value_at(v) for v in k1_values]
fig, ax = plt.subplots(figsize=(8, 4.8), layout="constrained")
ax.plot(k1_values, values, "o-", label="objective (one run per point)")
near = k1 + np.array([-0.6, 0.6])
ax.plot(near, forward.value + forward.gradient[0] * (near - k1), "r--", lw=2,
        label=f"tangent from the exact gradient ({forward.gradient[0]:+.4f} per m/s of k1)")
ax.plot([k1], [forward.value], "ro", ms=8)
ax.set_xlabel("gain k1 [m/s] (u_d = -k1 e_x / e + ..., docs/law.md §1)")
ax.set_ylabel("objective J (terms in m², m and 1)")
ax.set_title("tracking + corner_pnorm + 0.1 input_energy along k1 (k2, k4 fixed)")
ax.legend(loc="upper right")
assert np.isclose(values[4], forward.value) and values[3] > values[4] > values[5]  # k1 = 1.75, 2, 2.25

# %%
# A few steps of tuning
# ---------------------
# :func:`auvsim.tune.tune` minimises the objective over the named parameters with L-BFGS-B and the
# exact gradient, within 1/4 to 4 times their starting values. ``maxiter=3`` stops after three
# iterations; ``auvsim tune`` on the command line does the same and writes the tuned scenario.
result = auvsim.tune.tune(sc, names, objective, maxiter=3, threads=1, log=print)
print(result.message)
for name, before, after in zip(result.names, result.theta0, result.theta):
    print(f"  {name}: {before:.4f} -> {after:.4f}")
print(f"objective {result.start.value:.6f} -> {result.best.value:.6f} in {result.evaluations} evaluations, "
      f"{result.wall_s:.2f} s")
assert result.best.value < result.start.value

# %%
# The tuned scenario as a file
# ----------------------------
# The tuned values are ordinary scenario keys (``controller.k``).
# :func:`auvsim.tune.optimize.scenario_changes` gives them as changes, and the tuned scenario is
# written as TOML and loaded back. Its objective is the one that the tuning reached.
tuned = sc.updated(optimize.scenario_changes(result.names, result.theta, sc))
with tempfile.TemporaryDirectory() as tmp:
    path = Path(tmp) / "tuned.toml"
    path.write_text(tomli_w.dumps(toml_ready(tuned.raw)))
    print(path.read_text().split("[reference]")[0])
    reloaded = auvsim.load_scenario(path)
print("tuned gains k1..k5:", reloaded.controller.k)
again = objectives.value_and_gradient(objective, reloaded, names)
assert math.isclose(again.value, result.best.value, rel_tol=1e-12)

before = auvsim.simulate(sc, progress=False)
after = auvsim.simulate(reloaded, progress=False)
fig, (ax_e, ax_h) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained", width_ratios=(1.6, 1))
ax_e.plot(before.time, before.E, label=f"start, k = {tuple(round(k, 2) for k in sc.controller.k)}")
ax_e.plot(after.time, after.E, label=f"tuned, k = {tuple(round(k, 2) for k in reloaded.controller.k)}")
for label, t in sc.trajectory.corners:
    ax_e.axvline(t, color="gray", lw=0.8, ls=":")
    ax_e.text(t, 0.97 * max(float(before.E.max()), float(after.E.max())), f" {label}", color="gray")
ax_e.set_xlabel("time [s]")
ax_e.set_ylabel("position error E [m]")
ax_e.set_title("position error before and after tuning")
ax_e.legend(loc="center left", fontsize=9)
ax_h.plot([h["iteration"] for h in result.history], [h["value"] for h in result.history], "o-")
ax_h.set_xlabel("L-BFGS-B iteration")
ax_h.set_ylabel("objective J (terms in m², m and 1)")
ax_h.set_title("convergence")
ax_h.set_xticks([h["iteration"] for h in result.history])
plt.show()
