"""
The interactive report page
===========================

``auvsim report RESULT.nc`` writes one self-contained HTML page of a run: the 3-D path, the time
series on one linked time axis, panels per corner, the metrics and the scenario as TOML. plotly.js
is embedded, so the page opens without a network (README.md, "Report page"). In Python the same page
comes from :func:`auvsim.outputs.report_page.write_report`. A run recorded at every step has far
more samples than a browser should draw, so every curve is decimated for display, and the page
states how (:mod:`auvsim.outputs.decimation`). This example writes the page of a run and redoes
the decimation of one curve to show what the page keeps.
"""

# %%
# A run recorded at every step
# ----------------------------
# The default scenario to t = 1100 s, past corners a and b, recorded at every step of 0.01 s:
# 110 001 samples per variable.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import auvsim
from auvsim.outputs import decimation, html_page, report_page

sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 1100.0}})
ds = auvsim.simulate(sc, record_every=1, progress=False)
n = ds.sizes["time"]
print(f"{n:,} samples per variable, {len(ds.data_vars)} variables")
assert ds.attrs["completed"] == 1 and n == 110_001

# %%
# Write the page
# --------------
# The page goes into a temporary folder here; open it in a browser to rotate the path and zoom into
# the time series. :func:`~auvsim.outputs.report_page.write_report` returns the path, the size and
# the decimation that the page states.
with tempfile.TemporaryDirectory() as tmp:
    info = report_page.write_report(ds, sc, Path(tmp) / "report.html")
    text = info.path.read_text()
    assert info.bytes == info.path.stat().st_size
print(f"report.html: {info.bytes / 1e6:.2f} MB (limit {html_page.PAGE_LIMIT_BYTES / 1e6:g} MB)")
for sentence in info.decimation.sentences():
    print(" ", sentence)
assert info.bytes < html_page.PAGE_LIMIT_BYTES
assert "paper_remedied" in text and "Plotly" in text
dec = info.decimation
assert dec.samples == n and dec.points <= decimation.MAX_POINTS

# %%
# The decimation of one curve
# ---------------------------
# Each time-series curve keeps the minimum and the maximum of every bin of samples, so that no peak
# is lost. The bins are smaller from 10 s before to 30 s after each corner
# (:func:`~auvsim.outputs.decimation.minmax_indices`, given those spans). The 3-D path keeps every
# k-th sample and the corners (:func:`~auvsim.outputs.decimation.stride_indices`). Redone here for
# E with the page's spans, the bins and the path's stride are those that the page states.
t, E = ds.time.values, ds.E.values
corners = [(label, tc) for label, tc in sc.trajectory.corners if t[0] <= tc <= t[-1]]
fine = [tuple(np.searchsorted(t, [tc - decimation.CORNER_BEFORE_S, tc + decimation.CORNER_AFTER_S]))
        for _, tc in corners]
kept, coarse_bin, corner_bin = decimation.minmax_indices(E, decimation.MAX_POINTS, fine)
print(f"E: {kept.size:,} of {n:,} samples kept; bins of {coarse_bin} samples ({coarse_bin * 0.01:.2f} s), "
      f"{corner_bin} ({corner_bin * 0.01:.2f} s) near the corners")
print(f"largest E: {E.max():.4f} m in the record, {E[kept].max():.4f} m in the decimated curve")
assert (coarse_bin, corner_bin) == (dec.bin, dec.corner_bin)
assert E[kept].max() == E.max() and E[kept].min() == E.min()
keep = np.clip(np.searchsorted(t, [tc for _, tc in corners]), 0, n - 1)
path_kept, path_step = decimation.stride_indices(n, decimation.MAX_PATH_POINTS, keep)
assert path_step == dec.path_step and path_kept.size == dec.path_points

# %%
# What the page draws of E
# ------------------------
# Away from the corners a bin spans 1.43 s: at the start (middle) the page's curve joins the
# minima and maxima of the bins, the envelope of the record. Near the corners a bin spans 0.07 s
# (right), and the page's curve follows the record.
fig, axes = plt.subplots(1, 3, figsize=(12, 4.5), layout="constrained", width_ratios=(1.6, 1, 1))
spans = (("whole run", t[0], t[-1], "upper center"), ("the start, 0-40 s", 0.0, 40.0, "upper right"),
         ("corner b, 1051-1055 s", 1051.0, 1055.0, "lower left"))
for ax, (title, start, stop, where) in zip(axes, spans):
    shown = (t >= start) & (t <= stop)
    kept_shown = kept[(t[kept] >= start) & (t[kept] <= stop)]
    ax.plot(t[shown], E[shown], color="0.6", lw=2.5, label=f"record ({shown.sum():,} samples)")
    ax.plot(t[kept_shown], E[kept_shown], ".-", color="tab:red", lw=0.8, ms=3,
            label=f"page ({kept_shown.size:,} points)")
    ax.set_xlim(start, stop)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error E [m]")
    ax.set_title(title)
    ax.legend(loc=where, fontsize=9)
fig.suptitle("E as recorded and as the report page draws it (min and max of each bin)")
plt.show()
