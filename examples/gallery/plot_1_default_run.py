"""
The default run
===============

Runs the default scenario, ``paper_remedied``, over its whole 1600 s horizon and reads the result:
an :class:`xarray.Dataset` whose variables carry their units. The scenario is the paper's Section 5
with the departures D1-D7 that make it run (docs/default_scenario.md). The reference is a spiral
descent, then straight legs at 100 m depth that meet at five right-angle corners b-f
(docs/reference.md).
The paper claims a position error within 2 m at these corners.
"""

# %%
# Load and run
# ------------
# :func:`auvsim.load_scenario` without an argument loads the default. The scenario names the law it
# runs and how that law departs from the paper's. The simulation advances in steps of
# h = 0.01 s (160 000 steps). ``record_every=10`` keeps every 10th step in the dataset, a sample
# every 0.1 s. The metrics use every step whatever is recorded.
import matplotlib.pyplot as plt
import numpy as np

import auvsim

sc = auvsim.load_scenario()
print(sc.name, "runs", sc.law_description())
ds = auvsim.simulate(sc, record_every=10, progress=False)
print(f"completed: {bool(ds.attrs['completed'])}, {ds.attrs['steps_done']:,} steps, "
      f"{ds.sizes['time']:,} recorded samples, wall time {ds.attrs['wall_time_s']:.2f} s")
assert ds.attrs["completed"] == 1 and ds.attrs["event"] == ""
assert ds.attrs["steps_done"] == 160_000 and ds.sizes["time"] == 16_001

# %%
# The dataset
# -----------
# Every variable has one value per recorded time and carries its ``units`` and a ``long_name``.
# Select by time with ``ds.sel`` and keep a stretch with ``ds.where`` (on the variables of interest:
# the dataset also holds the run's online statistics, which have no time dimension).
for name in ("x", "psi", "E", "tau_u"):
    print(f"{name:6s} [{ds[name].attrs['units']}]: {ds[name].attrs['long_name']}")
assert ds["x"].attrs["units"] == "m" and ds["tau_r"].attrs["units"] == "N m"

at_b = ds.sel(time=1050.0, method="nearest")
print(f"at corner b (t = 1050 s): vehicle at ({float(at_b.x):.2f}, {float(at_b.y):.2f}, {float(at_b.z):.2f}) m, "
      f"reference at ({float(at_b.x_d):.2f}, {float(at_b.y_d):.2f}, {float(at_b.z_d):.2f}) m")
legs = ds[["x", "y", "z", "E"]].where(ds.time >= 1050.0, drop=True)
print(f"on the legs (t >= 1050 s): depth {float(legs.z.min()):.2f} to {float(legs.z.max()):.2f} m, "
      f"largest recorded E {float(legs.E.max()):.3f} m")

# %%
# The corner errors
# -----------------
# :func:`auvsim.core.metrics.compute` turns the run's online statistics into the metrics that
# ``auvsim run`` writes to ``metrics.json``. Each corner's ``E_max`` is the largest E from that
# corner to the next, taken over every step. A recorded sample can only miss a peak, so the
# largest recorded E is never above it.
metrics = auvsim.core.metrics.compute(ds, sc)
corners = metrics["corners"]
for label, corner in corners.items():
    print(f"corner {label} (t = {corner['t_corner']:6.0f} s): E_max = {corner['E_max']:.3f} m")
right_angles = ("b", "c", "d", "e", "f")
assert all(corners[c]["E_max"] < 2.0 for c in right_angles), "the paper's 2 m at the right-angle corners"
assert float(legs.E.max()) <= metrics["tracking"]["E_max"]
print(f"largest |theta| {metrics['theta_max_deg']:.1f} deg; tau_u beyond its limit for "
      f"{metrics['inputs']['tau_u']['time_beyond_limit_s']:.2f} s")

# %%
# The path in the horizontal plane
# --------------------------------
# North (x) is up and east (y) to the right, as on a chart. The vehicle starts at rest 17 m from the
# start of the spiral (docs/model.md §5). The shaped start (D6) begins the reference at the vehicle
# and blends it onto the spiral within 60 s.
fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11, 5.2), layout="constrained")
for a in (ax, zoom):
    a.plot(ds.y_d, ds.x_d, "k--", lw=1.2, label="reference")
    a.plot(ds.y, ds.x, color="tab:blue", lw=1.4, label="vehicle")
    a.set_xlabel("east y [m]")
    a.set_ylabel("north x [m]")
    a.set_aspect("equal")
for label, t_corner in sc.trajectory.corners:
    p = ds.sel(time=t_corner, method="nearest")
    ax.annotate(label, (float(p.y_d), float(p.x_d)), textcoords="offset points", xytext=(6, 6), fontsize=11)
ax.set_title("whole run")
ax.legend(loc="lower right")
b = ds.sel(time=1050.0, method="nearest")
zoom.set_xlim(float(b.y_d) - 8, float(b.y_d) + 8)
zoom.set_ylim(float(b.x_d) - 8, float(b.x_d) + 8)
zoom.set_title("around corner b")
zoom.legend(loc="lower left")
fig.suptitle("paper_remedied: path against the reference")

# %%
# The position error over time
# ----------------------------
# E is the distance from the vehicle to the reference point. It peaks at each corner and falls back
# within seconds (right: corner b); the dotted line is the paper's 2 m.
fig, (ax, near) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained", width_ratios=(2.2, 1))
for a in (ax, near):
    a.plot(ds.time, ds.E, lw=1.2, label="E (every 0.1 s)")
    a.axhline(2.0, color="gray", ls=":", label="2 m (the paper's claim)")
    a.set_xlabel("time [s]")
    a.set_ylabel("position error E [m]")
    a.set_ylim(0, 2.3)
for label, t_corner in sc.trajectory.corners:
    ax.axvline(t_corner, color="tab:red", lw=0.8, alpha=0.5)
    ax.text(t_corner, 2.08, label, ha="center", color="tab:red")
ax.set_title("whole run")
ax.legend(loc="upper left")
near.axvline(1050.0, color="tab:red", lw=0.8, alpha=0.5)
near.set_xlim(1040, 1090)
near.set_title("corner b (t = 1050 s)")
fig.suptitle("paper_remedied: position error E")
spiral = ds.E.sel(time=slice(100, 1000))
print(f"E on the spiral (100-1000 s): at most {float(spiral.max()):.3f} m, median {float(np.median(spiral)):.4f} m")
plt.show()
