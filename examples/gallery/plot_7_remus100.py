"""
The REMUS 100 with its fins
===========================

``[plant] model = "remus100"`` replaces the paper's diagonal 5-DOF vehicle with the six-DOF REMUS 100
of Fossen's Handbook and MSS toolbox (docs/remus100.md). With ``inputs = "fins"`` the law's surge
force and pitch and yaw moments are allocated to the shaft speed, the stern planes and the rudder at
the current speed through the water. The actuators are limited to 1525 rpm and 20 deg, rate-limited
and lagged (docs/remus100.md §5). The built-in scenario ``remus100_fins`` flies the default law this
way. This example runs it to t = 1300 s, past corners a to d, and looks at the path and the
actuators.
"""

# %%
# Run it
# ------
# The controller keeps the paper's 5-DOF model, derived from the six-DOF one at 1 m/s
# (``[plant] model_speed``, docs/remus100.md §6). The input limits of Assumption 1 are off: the
# actuators' own limits act.
import matplotlib.pyplot as plt
import numpy as np

import auvsim

sc = auvsim.load_scenario("remus100_fins").updated({"integrator": {"t_final": 1300.0}})
print(sc.law_description())
model = sc.model_vehicle
print("the controller's model (derived):", {k: round(model[k], 2) for k in ("m11", "m22", "m55", "m66")})
ds = auvsim.simulate(sc, record_every=10, progress=False)
assert ds.attrs["completed"] == 1 and sc.layouts.family == "remus100"
m = auvsim.core.metrics.compute(ds, sc)
for label in "abcd":
    print(f"corner {label}: E_max {m['corners'][label]['E_max']:6.2f} m")
actuators = m["actuators"]
for name in ("n", "delta_s", "delta_r"):
    a = actuators[name]
    print(f"{name:8s}: allocation asked up to {a['peak_allocated']:8.1f} {a['units']}, output peak "
          f"{a['peak_output']:7.1f} {a['units']} (limit {float(a['limit']):g}), saturated {a['time_saturated_s']:.1f} s")
print(f"roll (not controlled): at most {actuators['roll_max_deg']:.2f} deg")

# %%
# The rudder cannot turn the vehicle through the right angles: at 1 m/s it gives at most about
# 1 N m of yaw moment (docs/remus100_study.md). It saturates and the vehicle misses the corners by
# far more than the paper's 2 m.
assert actuators["delta_r"]["time_saturated_s"] > 0
assert np.max(np.abs(ds.delta_r_act.values)) <= np.radians(20.0) + 1e-9
assert np.max(np.abs(ds.n_act.values)) <= 1525.0 + 1e-9
assert m["corners"]["b"]["E_max"] > 10.0

# %%
# The path
# --------
fig, (ax, zoom) = plt.subplots(1, 2, figsize=(11, 5.5), layout="constrained")
for a in (ax, zoom):
    a.plot(ds.y_d, ds.x_d, "k--", lw=1.1, label="reference")
    a.plot(ds.y, ds.x, color="tab:blue", lw=1.4, label="REMUS 100")
    a.set_xlabel("east y [m]")
    a.set_ylabel("north x [m]")
    a.set_aspect("equal")
for label, t in sc.trajectory.corners:
    if t <= 1300.0:
        p = ds.sel(time=t, method="nearest")
        for a in (ax, zoom):
            a.plot(float(p.y_d), float(p.x_d), "o", color="tab:red", ms=5)
            a.annotate(label, (float(p.y_d), float(p.x_d)), textcoords="offset points", xytext=(6, 6))
ax.set_title("whole run to 1300 s")
ax.legend(loc="center")
zoom.set_xlim(-110, 90)
zoom.set_ylim(-190, -60)
zoom.set_title("the corners b, c and d")
fig.suptitle("remus100_fins: path against the reference")

# %%
# The actuators
# -------------
# For each actuator: what the allocation asks for, the command within the magnitude limit, and the
# actuator's output (lagged and rate-limited). The allocation asks for rudder angles far beyond
# 20 deg at the corners, so the axes are cut at 1.5 times the limit.
fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, layout="constrained")
window = ds.sel(time=slice(1030.0, 1300.0))
for ax, (name, label, unit, scale, limit) in zip(axes, (
        ("n", "shaft speed", "rpm", 1.0, 1525.0),
        ("delta_s", "stern planes", "deg", np.degrees(1.0), 20.0),
        ("delta_r", "rudder", "deg", np.degrees(1.0), 20.0))):
    ax.plot(window.time, scale * window[f"{name}_alloc"], ":", color="gray", lw=1.2, label="allocation")
    ax.plot(window.time, scale * window[f"{name}_cmd"], color="tab:orange", lw=1.2, label="command (limited)")
    ax.plot(window.time, scale * window[f"{name}_act"], "--", color="tab:blue", lw=1.4, label="actuator output")
    for sign in (1, -1):
        ax.axhline(sign * limit, color="tab:red", lw=0.8, ls=":")
    ax.set_ylim(-1.5 * limit, 1.5 * limit)
    ax.set_ylabel(f"{label} [{unit}]")
for label, t in sc.trajectory.corners:
    if 1030.0 <= t <= 1300.0:
        for ax in axes:
            ax.axvline(t, color="gray", lw=0.7, alpha=0.6)
        axes[0].text(t, 1.05 * 1525.0, f" {label}", color="gray")
axes[-1].set_xlabel("time [s]")
fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3)
fig.suptitle("REMUS 100 actuators around the corners b, c and d (red dotted: the limits)")
plt.show()
