"""
Model mismatch
==============

The controller computes its law with its own model of the vehicle. Here the simulated vehicle (the
plant) has masses and damping 25 % below or above that model. The parameter vector of a run holds
two copies of the vehicle (docs/model.md §4): ``plant_*`` from ``[vehicle]`` and ``model_*`` from
``[vehicle]`` overridden key by key by ``[controller.model]``. Model mismatch is therefore one
table. docs/law.md §5 states the terms that mismatch adds to the closed loop.
"""

# %%
# Plant and model
# ---------------
# Changing ``[vehicle]`` alone changes both copies: the controller would then know the new vehicle.
# To hold the controller's model at the paper's values, the changes also pin ``[controller.model]``
# to them. Masses and damping are scaled together; the restoring moment ``W_GM`` and the
# rigid-body mass ``m`` stay as they are.
import matplotlib.pyplot as plt

import auvsim

base = auvsim.load_scenario("paper_remedied")
KEYS = ("m11", "m22", "m33", "m55", "m66", "X_u", "X_uu", "Y_v", "Y_vv", "Z_w", "Z_ww", "M_q", "M_qq", "N_r", "N_rr")
nominal = {k: getattr(base.vehicle, k) for k in KEYS}


def plant_scaled(factor, model_knows_it=False):
    """The default with the plant's masses and damping times ``factor``; the controller's model stays
    the paper's unless ``model_knows_it``."""
    changes = {"vehicle": {k: factor * v for k, v in nominal.items()}}
    if not model_knows_it:
        changes["controller"] = {"model": dict(nominal)}
    return base.updated(changes)


cases = {"plant -25 %": plant_scaled(0.75), "plant as the model": plant_scaled(1.0),
         "plant +25 %": plant_scaled(1.25), "+25 %, model matched": plant_scaled(1.25, model_knows_it=True)}
for name, sc in cases.items():
    p = dict(zip(sc.layouts.param.names, sc.param_vector()))
    print(f"{name:21s}: plant m11 = {p['plant_m11']:6.2f} kg, model m11 = {p['model_m11']:6.2f} kg, "
          f"plant N_rr = {p['plant_N_rr']:6.2f} kg m^2, model N_rr = {p['model_N_rr']:6.2f} kg m^2")
heavy = dict(zip(cases["plant +25 %"].layouts.param.names, cases["plant +25 %"].param_vector()))
assert heavy["plant_m11"] == 1.25 * 215.0 and heavy["model_m11"] == 215.0
assert cases["+25 %, model matched"].model_vehicle["m11"] == 1.25 * 215.0

# %%
# Run them
# --------
# Each run covers the full 1600 s; every 10th step is recorded.
results, worst = {}, {}
for name, sc in cases.items():
    ds = auvsim.simulate(sc, record_every=10, progress=False)
    assert ds.attrs["completed"] == 1, (name, ds.attrs["event_message"])
    m = auvsim.core.metrics.compute(ds, sc)
    worst[name] = max(m["corners"][c]["E_max"] for c in "bcdef")
    results[name] = ds
    print(f"{name:21s}: largest E at corners b-f {worst[name]:.3f} m, peak commanded tau_u "
          f"{m['inputs']['tau_u']['peak_commanded']:6.1f} N, largest |theta| {m['theta_max_deg']:.1f} deg")

# %%
# A heavier vehicle has a larger corner error, whatever the controller believes: the error is the lag
# of the underactuated sway through the turn (docs/campaigns.md, the sensitivity campaign). With the
# heavier vehicle, the run whose model is the paper's and the run whose model is matched differ by
# 1 % at the corners.
assert worst["plant -25 %"] < worst["plant as the model"] < worst["plant +25 %"]
for factor in ("+25 %",):
    mismatched, matched = worst[f"plant {factor}"], worst[f"{factor}, model matched"]
    print(f"plant {factor}: corner error {mismatched:.3f} m with the paper's model, {matched:.3f} m with the "
          f"matched model ({100 * (mismatched - matched) / matched:+.1f} %)")
    assert abs(mismatched - matched) < 0.05 * matched

# %%
# Position error and surge force at a corner
# ------------------------------------------
# Around corner b (t = 1050 s) the commanded surge force exceeds the 500 N limit (D7) in every case.
# The controller with the paper's model commands less force for the heavier plant than the
# controller that knows the plant's mass.
styles = {"plant -25 %": ("tab:green", "-"), "plant as the model": ("k", "-"), "plant +25 %": ("tab:red", "-"),
          "+25 %, model matched": ("tab:red", "--")}
fig, (ax_e, ax_u) = plt.subplots(2, 1, figsize=(10, 7.5), sharex=True, layout="constrained")
for name, ds in results.items():
    color, ls = styles[name]
    near_b = ds.sel(time=slice(1040.0, 1090.0))
    ax_e.plot(near_b.time, near_b.E, color=color, ls=ls, lw=1.4, label=name)
    ax_u.plot(near_b.time, near_b.tau_u_cmd, color=color, ls=ls, lw=1.4, label=name)
ax_e.axhline(2.0, color="gray", ls=":", label="2 m")
ax_e.set_ylabel("position error E [m]")
ax_e.set_title("position error")
ax_e.legend(loc="upper right")
ax_u.axhline(500.0, color="gray", ls=":", label="limit 500 N")
ax_u.axhline(-500.0, color="gray", ls=":")
ax_u.set_ylabel("commanded tau_u [N]")
ax_u.set_xlabel("time [s]")
ax_u.set_title("commanded surge force (before the limit)")
ax_u.legend(loc="upper right")
fig.suptitle("Plant masses and damping against the controller's model, around corner b")
peak_b = {name: float(ds.tau_u_cmd.sel(time=slice(1050.0, 1060.0)).max()) for name, ds in results.items()}
print("peak commanded tau_u after corner b [N]:", {name: round(v, 1) for name, v in peak_b.items()})
assert min(peak_b.values()) > 500.0 and peak_b["plant +25 %"] < peak_b["+25 %, model matched"]

# %%
# A steady error on the straight legs
# -----------------------------------
# On the straight legs the mismatched runs keep a constant along-track error of about 7 cm: the lighter
# plant (less damping) runs ahead of the reference, the heavier one lags behind. The law's damping
# terms are the model's, and the estimate of the surge disturbance ``what_u``, which could absorb the
# difference, is held at its bound of 1 N (D5, ``controller.estimate_bounds``). The position feedback
# supplies the rest of the force, and needs the error to do it.
fig, (ax_a, ax_w) = plt.subplots(2, 1, figsize=(10, 7), sharex=True, layout="constrained")
for name, ds in results.items():
    color, ls = styles[name]
    square = ds.sel(time=slice(1000.0, 1600.0))
    ax_a.plot(square.time, 100 * square.e_along, color=color, ls=ls, lw=1.3, label=name)
    ax_w.plot(square.time, square.what_u, color=color, ls=ls, lw=1.3, label=name)
    leg = ds.sel(time=slice(1100.0, 1195.0))  # the straight leg from b to c, after the transient
    print(f"{name:21s}: on the leg b-c, e_along {100 * float(leg.e_along.mean()):+6.2f} cm, "
          f"what_u {float(leg.what_u.mean()):+.3f} N")
    if "model matched" in name or name == "plant as the model":
        assert abs(float(leg.e_along.mean())) < 0.005
    else:
        assert abs(float(leg.e_along.mean())) > 0.05 and abs(float(leg.what_u.mean())) > 0.99
for sign in (1, -1):
    ax_w.axhline(sign * base.controller.estimate_bounds[0], color="gray", ls=":")
ax_a.set_ylim(-15, 24)
ax_a.set_ylabel("along-track error e_along [cm]")
ax_a.set_title("along-track error (positive: ahead of the reference)")
ax_a.legend(loc="upper center", ncols=4, fontsize=9, framealpha=1)
ax_w.set_ylabel("estimate what_u [N]")
ax_w.set_xlabel("time [s]")
ax_w.set_title("estimate of the surge disturbance (dotted: its bound)")
fig.suptitle("Model mismatch on the square (t = 1000-1600 s)")
lead = results["plant -25 %"].sel(time=slice(1100.0, 1195.0))
lag = results["plant +25 %"].sel(time=slice(1100.0, 1195.0))
assert float(lead.e_along.mean()) > 0 > float(lag.e_along.mean())

# %%
# The corner errors side by side
# ------------------------------
fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
names = list(worst)
bars = ax.bar(names, [worst[n] for n in names], color=[styles[n][0] for n in names],
              hatch=["//" if styles[n][1] == "--" else "" for n in names], edgecolor="white")
ax.bar_label(bars, fmt="%.3f m", label_type="center", color="white", fontsize=11,
             bbox={"facecolor": "black", "alpha": 0.55, "edgecolor": "none", "boxstyle": "round"})
ax.axhline(2.0, color="gray", ls=":", label="2 m (the paper's claim)")
ax.set_ylim(0, 2.3)
ax.set_ylabel("largest E at corners b-f [m]")
ax.set_title("Largest corner error: the vehicle matters, the model hardly")
ax.legend(loc="lower right")
plt.show()
