"""
A waypoint path
===============

Replaces the paper's reference with a survey pattern of your own: a ``[reference]`` table with
``type = "waypoints"``, given as a dict (docs/reference.md §4; ``examples/waypoints.toml`` is a TOML
file of the same kind). The reference runs along the straight legs between the points at constant
speed, and every interior point is a corner. The same path is then run with rounded corners
(``corner_radius``).
"""

# %%
# The scenario as a dict
# ----------------------
# A dict has the sections of a TOML file. ``[scenario] base`` starts from the default,
# ``paper_remedied``, so the dict holds only what changes: the reference, the start on the first
# point and a horizon that covers the path (241 m at 1 m/s). The first leg descends from 10 m to 20 m; the other
# legs are level and meet at right angles. Point i is reached when the reference has covered the
# path length up to it at ``speed``.
import matplotlib.pyplot as plt
import numpy as np

import auvsim

points = [[0.0, 0.0, 10.0], [60.0, 0.0, 20.0], [60.0, 30.0, 20.0], [0.0, 30.0, 20.0], [0.0, 60.0, 20.0],
          [60.0, 60.0, 20.0]]
labels = ["start", "A", "B", "C", "D", "end"]
survey = auvsim.scenario.from_dict({
    "scenario": {"base": "paper_remedied", "name": "survey"},
    "reference": {"type": "waypoints", "points": points, "speed": 1.0, "labels": labels},
    "initial": {"position": points[0]},
    "integrator": {"t_final": 245.0},
})
print(survey.name, "corners:", [(label, round(t, 2)) for label, t in survey.trajectory.corners])
legs = np.linalg.norm(np.diff(np.array(points), axis=0), axis=1)
expected = np.cumsum(legs)[:-1] / survey.reference.speed
assert [label for label, _ in survey.trajectory.corners] == labels[1:-1]
assert np.allclose([t for _, t in survey.trajectory.corners], expected)

# %%
# Rounded corners
# ---------------
# ``corner_radius`` makes every interior corner a circular arc tangent to both legs.
# :meth:`Scenario.updated <auvsim.scenario.Scenario.updated>` merges the change into the scenario
# and checks it again. The reference leaves each leg ``R tan(phi / 2)`` before the point (8 m for a
# right angle of radius 8 m), so every later point is reached earlier.
rounded = survey.updated({"reference": {"corner_radius": 8.0}})
print("rounded corners:", [(label, round(t, 2)) for label, t in rounded.trajectory.corners])
assert np.isclose(rounded.trajectory.corners[0][1], expected[0] - 8.0)

runs = {"right angles": survey, "radius 8 m": rounded}
results, metrics = {}, {}
for name, sc in runs.items():
    results[name] = auvsim.simulate(sc, record_every=10, progress=False)
    metrics[name] = auvsim.core.metrics.compute(results[name], sc)
    assert results[name].attrs["completed"] == 1
    errors = {label: round(c["E_max"], 3) for label, c in metrics[name]["corners"].items()}
    print(f"{name:13s}: E_max at the corners [m] {errors}, largest pitch {metrics[name]['theta_max_deg']:.1f} deg")

sharp, smooth = (metrics[name]["corners"] for name in runs)
assert all(sharp[c]["E_max"] < 2.0 for c in sharp)
assert all(smooth[c]["E_max"] < 0.5 * sharp[c]["E_max"] for c in sharp)

# %%
# Path against the waypoints
# --------------------------
# North (x) is up and east (y) to the right. At every right-angle corner the vehicle overshoots the
# leg it leaves (top right: corner B) and its position error peaks at about 1.8 m. It follows the arcs
# of the rounded path within 0.2 m.
fig, axes = plt.subplot_mosaic([["top", "zoom"], ["err", "err"]], figsize=(11, 9), layout="constrained",
                               height_ratios=(1.3, 1), width_ratios=(1.5, 1))
P = np.array(points)
for key in ("top", "zoom"):
    ax = axes[key]
    ax.plot(P[:, 1], P[:, 0], "o:", color="gray", ms=7, label="waypoints")
    for (name, ds), color in zip(results.items(), ("tab:blue", "tab:orange")):
        ax.plot(ds.y_d, ds.x_d, "--", color=color, lw=1, label=f"reference, {name}")
        ax.plot(ds.y, ds.x, color=color, lw=1.5, label=f"vehicle, {name}")
    ax.set_xlabel("east y [m]")
    ax.set_ylabel("north x [m]")
    ax.set_aspect("equal")
for (x, y, _), label in zip(points, labels):
    axes["top"].annotate(label, (y, x), textcoords="offset points", xytext=(7, 5), fontsize=10)
axes["top"].set_xlim(-8, 112)
axes["top"].set_ylim(-8, 68)
axes["top"].set_title("top view")
axes["top"].legend(loc="center right", fontsize=9)
axes["zoom"].set_xlim(21, 34)
axes["zoom"].set_ylim(51.5, 62)
axes["zoom"].set_title("around corner B (60, 30) m")
err = axes["err"]
for (name, ds), color in zip(results.items(), ("tab:blue", "tab:orange")):
    err.plot(ds.time, ds.E, color=color, lw=1.3, label=name)
for label, t in survey.trajectory.corners:
    err.axvline(t, color="tab:blue", lw=0.7, alpha=0.4)
    err.text(t, 1.95, label, ha="center", color="tab:blue")
err.set_xlabel("time [s]")
err.set_ylabel("position error E [m]")
err.set_ylim(0, 2.1)
err.set_title("position error (vertical lines: the corners with right angles)")
err.legend(loc="center right")
fig.suptitle("A survey pattern as a waypoint reference")

# %%
# Depth
# -----
# The first leg descends 10 m over 60 m, a slope of 9.5 deg, and the vehicle follows it nose down
# (theta < 0: docs/model.md §1 for the signs).
fig, ax = plt.subplots(figsize=(9, 3.8), layout="constrained")
ds = results["right angles"]
ax.plot(ds.time, ds.z_d, "k--", lw=1, label="reference depth")
ax.plot(ds.time, ds.z, lw=1.4, label="vehicle depth")
ax.invert_yaxis()
ax.set_xlabel("time [s]")
ax.set_ylabel("depth z [m]")
ax.set_title("survey with right angles: depth (down positive)")
ax.legend(loc="upper right")
descent = ds.sel(time=slice(10.0, 55.0))
slope = np.degrees(np.arctan2(10.0, 60.0))
print(f"pitch on the descent {np.degrees(float(descent.theta.mean())):.2f} deg (slope {slope:.2f} deg); "
      f"depth at the end {float(ds.z[-1]):.3f} m (reference {float(ds.z_d[-1]):.3f} m)")
assert abs(np.degrees(float(descent.theta.mean())) + slope) < 0.5
assert abs(float(ds.z[-1]) - 20.0) < 0.1
plt.show()
