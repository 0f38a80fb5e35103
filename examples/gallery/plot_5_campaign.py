"""
A paired campaign: bio-inspired against linear regulation
=========================================================

A campaign runs one base scenario many times over a design of scenario keys (docs/campaigns.md).
This one draws 8 conditions around the default (vehicle masses, the constant disturbance) and runs
each condition twice: with the paper's shunting regulator (``"bio"``, Eq. 28) and with linear
regulation (``"linear"``). Both runs of a condition share its draws and its seed, so the
differences are paired. ``examples/campaigns/bio_vs_linear.toml`` asks the same question over 1000
conditions.
"""

# %%
# The campaign as a dict
# ----------------------
# The dict has the tables of a campaign file: ``[campaign]``, ``[vary."KEY"]`` (one distribution per
# dotted scenario key, for a vector per element) and ``[compare]``. ``t_final`` shortens every run
# to 1100 s: the spiral, corner a (1000 s) and the first right-angle corner, b (1050 s). The 16 runs
# go in two tasks of 8, one for each of the two worker threads below.
# :func:`auvsim.campaign.plan` lists the runs before anything is run.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import auvsim
from auvsim.campaign import analysis

relative = {"distribution": "uniform", "scale": "relative", "low": 0.8, "high": 1.2}
campaign = auvsim.campaign.from_dict({
    "campaign": {"name": "gallery_bio_vs_linear", "base": "paper_remedied", "design": "random", "samples": 8,
                 "seed": 20261224, "t_final": 1100.0, "runs_per_task": 8},
    "vary": {"vehicle.m11": relative, "vehicle.m22": relative,
             "disturbance.constant": {"distribution": "uniform", "scale": "absolute",
                                      "low": [-2.0, -2.0, -2.0, -0.5, -0.5], "high": [2.0, 2.0, 2.0, 0.5, 0.5]}},
    "compare": {"controller.regulator": ["bio", "linear"]},
})
plan = auvsim.campaign.plan(campaign)
print(f"{len(plan.runs)} runs: {plan.n_conditions} conditions x {plan.n_settings} settings {campaign.settings}")
assert (len(plan.runs), plan.n_conditions, plan.n_settings) == (16, 8, 2)
first, second = plan.runs[0], plan.runs[1]
assert first.condition == second.condition and first.seed == second.seed and first.setting != second.setting

# %%
# Run it
# ------
# :func:`auvsim.campaign.run` runs the tasks on two threads (the compiled loop releases the GIL) and
# stores each finished task in the folder, so a rerun into the folder would resume. It returns one
# dataset with a ``run`` dimension: every metric of every run, and the condition, the setting, the
# seed and the drawn values as coordinates.
with tempfile.TemporaryDirectory() as tmp:
    folder = Path(tmp) / "campaign"
    ds = auvsim.campaign.run(campaign, folder, executor="threads", workers=2, progress=False)
    stored = sorted(p.name for p in folder.iterdir())
print("the folder held:", ", ".join(stored))
assert "campaign.nc" in stored and ds.sizes["run"] == 16
assert bool(ds["completed"].all()), "every run reaches 1100 s"
print(f"{len(ds.data_vars)} metrics per run; coordinates: {', '.join(c for c in ds.coords if c != 'run')}")

summary = analysis.robustness(ds, corners=("b",))
print(f"completed: {summary['completed']:.0%}; completed with E <= 2 m at corner b: {summary['within']:.0%}")

# %%
# Paired differences
# ------------------
# :func:`auvsim.campaign.analysis.paired` takes, per condition, the metric under one setting minus
# the metric under the other (here linear - bio). It gives the median with a bootstrap interval and
# the fraction of conditions in which each setting is lower. The corner error at b is picked from
# ``corner_E_max`` by hand, in the same way.
setting = {s["controller.regulator"]: i for i, s in enumerate(campaign.settings)}
names = ("E_rms", "e_r_peak_at_corners", "tau_u_peak_commanded", "tau_r_peak_commanded")
paired = analysis.paired(ds, setting["linear"], setting["bio"], names=names)
for name in names:
    p = paired[name]
    lo, hi = p["median_interval"]
    print(f"{name:21s} linear - bio: median {p['median']:+.4g} [{lo:+.4g}, {hi:+.4g}] "
          f"{ds[name].attrs.get('units', '')}, linear lower in {p['a_better']:.0%} of {p['pairs']} pairs")

by_setting = {regulator: ds.sel(run=ds.setting == index).sortby("condition")
              for regulator, index in setting.items()}
corner_b = {regulator: d["corner_E_max"].sel(corner="b").values for regulator, d in by_setting.items()}
difference_b = corner_b["linear"] - corner_b["bio"]
bio = by_setting["bio"]
print("condition  m11 [kg]  m22 [kg]  E_max at b [m]: bio  linear  linear - bio")
for i in range(plan.n_conditions):
    print(f"{i:9d}  {float(bio['vehicle.m11'][i]):8.1f}  {float(bio['vehicle.m22'][i]):8.1f}  "
          f"{corner_b['bio'][i]:19.3f}  {corner_b['linear'][i]:6.3f}  {difference_b[i]:+11.4f}")

# The bio-inspired regulator asks for smaller peak surge forces and yaw moments in every condition,
# and pays with slightly larger velocity errors and a corner error about 1 % larger
# (docs/campaigns.md §4 finds the same over 1000 conditions).
assert paired["tau_u_peak_commanded"]["b_better"] == 1.0 and paired["tau_r_peak_commanded"]["b_better"] == 1.0
assert paired["e_r_peak_at_corners"]["a_better"] == 1.0
assert (difference_b < 0).all(), "linear regulation has the smaller corner error in every pair here"

# %%
# The pairs
# ---------
# Left: each condition's peak commanded surge force under both regulators, joined by a line.
# Right: the per-condition differences of the corner error at b and of the peak surge force.
fig, (ax_pairs, ax_diff) = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
peak = {regulator: d["tau_u_peak_commanded"].values for regulator, d in by_setting.items()}
for i in range(plan.n_conditions):
    ax_pairs.plot([0, 1], [peak["bio"][i], peak["linear"][i]], "o-", color="tab:gray", alpha=0.7)
ax_pairs.set_xticks([0, 1], ["bio (Eq. 28)", "linear"])
ax_pairs.set_xlim(-0.3, 1.3)
ax_pairs.set_xlabel("regulator")
ax_pairs.set_ylabel("peak commanded tau_u [N]")
ax_pairs.set_title(f"peak surge force, {plan.n_conditions} paired conditions")

difference_u = peak["linear"] - peak["bio"]
conditions = np.arange(plan.n_conditions)
ax_diff.bar(conditions - 0.2, 100 * difference_b / corner_b["bio"], width=0.4, label="corner E_max at b")
ax_diff.bar(conditions + 0.2, 100 * difference_u / peak["bio"], width=0.4, label="peak commanded tau_u")
ax_diff.axhline(0.0, color="k", lw=0.8)
ax_diff.set_xticks(conditions)
ax_diff.set_xlabel("condition")
ax_diff.set_ylabel("(linear - bio) / bio [%]")
ax_diff.set_title("paired differences per condition")
ax_diff.set_ylim(-1.8, 2.8)
ax_diff.legend(loc="upper center", ncols=2)
fig.suptitle("Bio-inspired against linear regulation, paired over sampled conditions")
plt.show()
