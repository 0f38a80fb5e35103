"""
A current and noisy sensors
===========================

The paper tests its controller in still water, with a constant disturbance and perfect measurement.
The scenario sections ``[current]``, ``[disturbance]`` (sinusoids, Gauss-Markov forces, waves),
``[sensors]`` and ``[actuators]`` add the water a vehicle meets (docs/environment.md). All are off
by default. This example runs the default scenario in calm water, in a constant current, and in the
current with sampled, noisy measurements, and compares the position error and the inputs.
docs/environment_study.md sweeps each of them over a campaign.
"""

# %%
# Three scenarios
# ---------------
# The current flows at 0.2 m/s towards the north-east (``direction_deg`` is clockwise from north).
# With ``[sensors] enabled`` the controller sees sampled measurements with white noise and a slowly
# varying bias instead of the true state. The typical values of docs/environment.md §3 are kept,
# except for the position fix, which is taken at 5 Hz with 0.1 m of noise and bias. With the default
# fix (1 Hz, 0.5 m) in this current the pitch can run away (docs/environment_study.md). The noise is
# drawn from ``[scenario] seed``. A scenario with a current or sensors runs a generated ``*_ocean``
# variant of the law; with both off it runs the still-water variant.
import matplotlib.pyplot as plt
import numpy as np

import auvsim

calm = auvsim.load_scenario("paper_remedied")
current = calm.updated({"current": {"type": "constant", "speed": 0.2, "direction_deg": 45.0}})
noisy = current.updated({"sensors": {"enabled": True, "position_rate_hz": 5.0, "position_std": [0.1, 0.1],
                                     "position_bias_std": [0.1, 0.1]}})
cases = {"calm": calm, "current 0.2 m/s": current, "current + sensors": noisy}
for name, sc in cases.items():
    print(f"{name:18s}: variant {sc.variant}")
assert calm.variant == "remedy_bio" and current.variant == noisy.variant == "remedy_bio_ocean"

# %%
# Run them
# --------
# The full 1600 s, every 10th step recorded (0.1 s).
results, metrics = {}, {}
for name, sc in cases.items():
    ds = auvsim.simulate(sc, record_every=10, progress=False)
    assert ds.attrs["completed"] == 1, (name, ds.attrs["event_message"])
    results[name], metrics[name] = ds, auvsim.core.metrics.compute(ds, sc)
    m = metrics[name]
    env = m["environment"]
    print(f"{name:18s}: E_max {m['tracking']['E_max']:.3f} m, mean current {env['current_speed_mean']:.3f} m/s, "
          f"RMS error of the measured x {env['measurement_error_rms']['x']:.3f} m, "
          f"RMS tau_r {m['inputs']['tau_r']['rms_applied']:.1f} N m")
assert np.isclose(metrics["current 0.2 m/s"]["environment"]["current_speed_mean"], 0.2)
assert metrics["calm"]["environment"]["measurement_error_rms"]["x"] == 0.0
assert metrics["current + sensors"]["environment"]["measurement_error_rms"]["x"] > 0.05
assert metrics["calm"]["tracking"]["E_max"] < metrics["current 0.2 m/s"]["tracking"]["E_max"]
assert (metrics["current + sensors"]["inputs"]["tau_r"]["rms_applied"]
        > 2 * metrics["calm"]["inputs"]["tau_r"]["rms_applied"])

# %%
# The recorded water and measurements
# -----------------------------------
# The result records the current (earth and body frame) and what the controller saw (``meas_*``).
# The earth-frame current is constant, but in the body frame it turns with the vehicle. On the spiral
# (before 1000 s) the vehicle meets it from every side.
ds_c, ds_n = results["current 0.2 m/s"], results["current + sensors"]
fig, (ax_c, ax_m) = plt.subplots(2, 1, figsize=(10, 7), layout="constrained")
ax_c.plot(ds_c.time, ds_c.current_u, lw=1.2, label="current along the body x axis (current_u)")
ax_c.plot(ds_c.time, ds_c.current_v, lw=1.2, label="current along the body y axis (current_v)")
ax_c.plot(ds_c.time, np.hypot(ds_c.current_n, ds_c.current_e), "k--", lw=1, label="speed (earth frame)")
ax_c.set_xlabel("time [s]")
ax_c.set_ylabel("current [m/s]")
ax_c.set_title("constant current as the vehicle meets it")
ax_c.legend(loc="lower left", ncols=3, fontsize=9)
ax_c.set_ylim(-0.3, 0.3)
window = ds_n.sel(time=slice(1100.0, 1130.0))
ax_m.plot(window.time, window.meas_x - window.x, lw=1.2, label="x (position fix, 5 Hz)")
ax_m.plot(window.time, window.meas_y - window.y, lw=1.2, label="y (position fix, 5 Hz)")
ax_m.plot(window.time, window.meas_z - window.z, lw=1.2, label="z (pressure depth, 10 Hz)")
ax_m.set_xlabel("time [s]")
ax_m.set_ylabel("measured - true [m]")
ax_m.set_title("position measurement errors, held between samples (current + sensors, 30 s)")
ax_m.legend(loc="upper right", ncols=3, fontsize=9)

# %%
# Position error
# --------------
# In the current the vehicle keeps a steady error of 0.2-0.3 m, different on each leg: the position
# feedback needs it to hold the vehicle against the water, since the estimates of the disturbances
# are bounded (D5). The measurement errors add a noisy error all along the run.
for name, ds in results.items():
    leg = ds.E.sel(time=slice(1100.0, 1195.0))
    print(f"{name:18s}: E on the leg b-c {float(leg.mean()):.3f} m on average")
assert float(results["calm"].E.sel(time=slice(1100.0, 1195.0)).mean()) < 0.01
assert float(results["current 0.2 m/s"].E.sel(time=slice(1100.0, 1195.0)).mean()) > 0.1
colors = {"calm": "k", "current 0.2 m/s": "tab:blue", "current + sensors": "tab:orange"}
fig, (ax, near) = plt.subplots(1, 2, figsize=(11, 4.5), layout="constrained", width_ratios=(2, 1))
for name, ds in results.items():
    for a in (ax, near):
        a.plot(ds.time, ds.E, color=colors[name], lw=1, label=name)
for a in (ax, near):
    a.set_xlabel("time [s]")
    a.set_ylabel("position error E [m]")
    a.set_ylim(0, 2.6)
for label, t_corner in calm.trajectory.corners:
    ax.text(t_corner, 2.45, label, ha="center", color="tab:red")
ax.set_title("whole run (letters: the corners)")
ax.legend(loc="upper left")
near.set_xlim(1190, 1240)
near.set_title("corner c (t = 1200 s)")
fig.suptitle("Position error in calm water, in a current, and with noisy sensors")

# %%
# Inputs
# ------
# The surge force and the yaw moment applied over 40 s of the straight leg after corner b. The current
# shifts the forces the law needs to hold the track; the noise of the measurements goes through the
# law into the inputs (here about three times the calm RMS yaw moment over the run).
fig, (ax_u, ax_r) = plt.subplots(2, 1, figsize=(10, 7), sharex=True, layout="constrained")
for name, ds in results.items():
    leg = ds.sel(time=slice(1100.0, 1140.0))
    ax_u.plot(leg.time, leg.tau_u, color=colors[name], lw=1, label=name)
    ax_r.plot(leg.time, leg.tau_r, color=colors[name], lw=1, label=name)
ax_u.set_ylabel("applied tau_u [N]")
ax_u.set_title("surge force")
ax_u.legend(loc="upper right", ncols=3, fontsize=9)
ax_r.set_ylabel("applied tau_r [N m]")
ax_r.set_xlabel("time [s]")
ax_r.set_title("yaw moment")
ax_r.legend(loc="upper right", ncols=3, fontsize=9)
fig.suptitle("Applied inputs on the leg b-c")
plt.show()
