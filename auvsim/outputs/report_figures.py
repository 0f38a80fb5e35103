"""The interactive figures of a run's page (plotly): the 3-D path, the linked time series, the corners.

:mod:`.report_page` builds the page from them (its docstring says what each
shows); :mod:`.decimation` chooses the samples they draw.  Data are stored
as float32 (plotly writes them as base64 typed arrays).  This module imports
plotly (and, through :mod:`.plots`, matplotlib); :mod:`.report_page` imports
it when a page is built, not when the command line is set up.
"""

from __future__ import annotations

import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ..core import results
from .decimation import (
    CORNER_AFTER_S,
    CORNER_BEFORE_S,
    MAX_CORNER_POINTS,
    MAX_PATH_POINTS,
    MAX_POINTS,
    minmax_indices,
    stride_indices,
)
from .html_page import PLOTLY_TEMPLATE
from .plots import NAVIGATION_PANELS, corners_to_mark, navigation_error, navigation_instants

#: At most this many corners get a panel (and a button); the page says so when there are more.
MAX_CORNER_PANELS = 12

PATH_COLOR = "#1f77b4"
REFERENCE_COLOR = "black"


def _f32(a):
    """``a`` as float32: what the page stores (half the bytes; plenty for a plot)."""
    return np.asarray(a, dtype=np.float32)


def corners_shown(scenario, ds):
    """The corners within the run that get a panel, [(label, time)], and a note on those left out (or "")."""
    t = ds["time"].values
    corners, note = corners_to_mark(scenario) if scenario is not None else ((), "")
    shown = [(str(label), float(tc)) for label, tc in corners if t[0] <= tc <= t[-1]]
    if len(shown) > MAX_CORNER_PANELS:
        note = f"{len(shown)} corners in the run; panels and buttons for the first {MAX_CORNER_PANELS}"
        shown = shown[:MAX_CORNER_PANELS]
    return shown, note


def path_figure(ds, scenario, corners, step_points=MAX_PATH_POINTS):
    """The 3-D path and reference (plotly Figure) and the number of points and step used."""
    t = ds["time"].values
    keep = np.clip(np.searchsorted(t, [tc for _, tc in corners]), 0, len(t) - 1)
    idx, step = stride_indices(len(t), step_points, keep)
    p = np.column_stack([ds[n].values for n in "xyz"])[idx]
    pd = np.column_stack([ds[n].values for n in ("x_d", "y_d", "z_d")])[idx]
    # a diverged run: samples far outside the reference's extent are not drawn (they would flatten it)
    lo, hi = np.nanmin(pd, axis=0), np.nanmax(pd, axis=0)
    margin = max(float(np.max(hi - lo)), 20.0)
    far = np.any((p < lo - margin) | (p > hi + margin), axis=1)
    p_shown = np.where(far[:, None], np.nan, p)
    tt = _f32(t[idx])
    hover = "t = %{customdata:.2f} s<br>x = %{x:.2f} m<br>y = %{y:.2f} m<br>z = %{z:.2f} m<extra>%{fullData.name}</extra>"
    fig = go.Figure()
    fig.add_trace(go.Scatter3d(x=_f32(p_shown[:, 0]), y=_f32(p_shown[:, 1]), z=_f32(p_shown[:, 2]), customdata=tt,
                               mode="lines", name="AUV path", line=dict(color=PATH_COLOR, width=6),
                               opacity=0.55, hovertemplate=hover))  # the reference shows through it
    fig.add_trace(go.Scatter3d(x=_f32(pd[:, 0]), y=_f32(pd[:, 1]), z=_f32(pd[:, 2]), customdata=tt, mode="lines",
                               name="reference", line=dict(color=REFERENCE_COLOR, width=2, dash="dash"),
                               hovertemplate=hover))
    fig.add_trace(go.Scatter3d(x=[float(p[0, 0])], y=[float(p[0, 1])], z=[float(p[0, 2])], mode="markers",
                               name="start", marker=dict(color="black", size=4)))
    if corners:
        pc = scenario.trajectory.position([tc for _, tc in corners])
        fig.add_trace(go.Scatter3d(x=pc[:, 0], y=pc[:, 1], z=pc[:, 2], mode="markers+text", name="corners",
                                   text=[f"{label} ({tc:g} s)" for label, tc in corners], textposition="top center",
                                   marker=dict(color="dimgray", size=3), hoverinfo="text"))
    event = results.event_of(ds)
    if event is not None and np.isfinite(p[-1]).all() and not far[-1]:
        fig.add_trace(go.Scatter3d(x=[float(p[-1, 0])], y=[float(p[-1, 1])], z=[float(p[-1, 2])], mode="markers",
                                   name=f"{event['name']} at {event['time']:.2f} s",
                                   marker=dict(color="red", size=6, symbol="x")))
    # the marker that follows the time under the mouse in the time series (moved by the page's script)
    fig.add_trace(go.Scatter3d(x=[float(p[0, 0])], y=[float(p[0, 1])], z=[float(p[0, 2])], mode="markers",
                               name="time under the mouse", marker=dict(color="orange", size=7),
                               hoverinfo="skip", visible=True))
    ext = np.nanmax(np.vstack([p_shown, pd]), axis=0) - np.nanmin(np.vstack([p_shown, pd]), axis=0)
    ext = np.maximum(ext, 0.25 * float(np.nanmax(ext)) or 1.0)
    ratio = ext / float(np.max(ext))
    fig.update_layout(
        template=PLOTLY_TEMPLATE, height=620, margin=dict(l=0, r=0, t=40, b=0), uirevision="path",
        title=dict(text="3-D path against the reference (drag to rotate, scroll to zoom; depth down)", x=0.01,
                   font=dict(size=14)),
        legend=dict(x=0.01, y=0.95, bgcolor="rgba(255,255,255,0.7)"),
        scene=dict(xaxis_title="x north [m]", yaxis_title="y east [m]", zaxis_title="z depth [m]",
                   zaxis=dict(autorange="reversed"), aspectmode="manual",
                   aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
                   # closer, and aimed a little lower: the flat scene sat low in the frame, below a blank band
                   camera=dict(eye=dict(x=-1.05, y=-1.05, z=0.6), center=dict(x=0, y=0, z=-0.12))))
    return fig, len(idx), step


def _series_rows(ds, scenario):
    """[(y title, [(variable, label, scale, dash)], limit or None)] of the time-series figure."""
    deg = 180.0 / math.pi
    rows = [("E [m]", [("E", "E", 1.0, None)], None),
            ("body-frame position error [m]", [("e_x", "e_x", 1.0, None), ("e_y", "e_y", 1.0, None),
                                               ("e_z", "e_z", 1.0, None)], None),
            ("attitude error [deg]", [("e_theta", "e_theta", deg, None), ("e_psi", "e_psi", deg, None)], None),
            ("velocity [m/s]", [("u", "u", 1.0, None), ("u_d", "u_d", 1.0, "dot"), ("v", "v", 1.0, None),
                                ("w", "w", 1.0, None)], None),
            ("rate [rad/s]", [("q", "q", 1.0, None), ("q_d", "q_d", 1.0, "dot"), ("r", "r", 1.0, None),
                              ("r_d", "r_d", 1.0, "dot")], None)]
    limits = scenario.limits.tau_max if scenario is not None else (math.inf,) * 3
    for (a, unit), limit in zip((("u", "N"), ("q", "N m"), ("r", "N m")), limits):
        rows.append((f"tau_{a} [{unit}]", [(f"tau_{a}_cmd", f"tau_{a} commanded", 1.0, "dot"),
                                           (f"tau_{a}", f"tau_{a} applied", 1.0, None)], limit))
    if scenario is None or scenario.law_options["derivatives"] != "filtered":
        rows.append(("det(I - G)", [("decoupling_det", "det(I - G)", 1.0, None)], None))
    return [(title, [c for c in curves if c[0] in ds], limit) for title, curves, limit in rows
            if any(c[0] in ds for c in curves)]


def _mark_corners(fig, corners):
    """A grey line at each corner through every panel of ``fig``, and its label above the first."""
    for label, tc in corners:
        fig.add_vline(x=tc, line=dict(color="#bbbbbb", width=1))
    for label, tc in corners:
        fig.add_annotation(x=tc, y=1.0, xref="x", yref="paper", text=label, showarrow=False, yanchor="bottom",
                           font=dict(size=11, color="#555555"))


def series_figure(ds, scenario, corners, max_points=MAX_POINTS):
    """The time series on one linked time axis (plotly Figure).

    Returns
    -------
    (Figure, (int, int), int)
        The figure, the bin sizes (away from and near the corners) and the
        largest number of points of a curve.
    """
    rows = _series_rows(ds, scenario)
    t = ds["time"].values
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.012)
    colors = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]
    fine = [tuple(np.searchsorted(t, [tc - CORNER_BEFORE_S, tc + CORNER_AFTER_S])) for _, tc in corners]
    bins, points = (1, 1), 0
    for r, (title, curves, limit) in enumerate(rows, start=1):
        for k, (var, label, scale, dash) in enumerate(curves):
            y = ds[var].values * scale
            idx, coarse, near = minmax_indices(y, max_points, fine)
            bins, points = (max(bins[0], coarse), max(bins[1], near)), max(points, len(idx))
            fig.add_trace(go.Scatter(x=_f32(t[idx]), y=_f32(y[idx]), mode="lines", name=label,
                                     legendgroup=f"row{r}", legendgrouptitle_text=title if k == 0 else None,
                                     line=dict(width=1.2, color=colors[k % len(colors)], dash=dash),
                                     hovertemplate="%{y:.4g}"), row=r, col=1)
        if limit is not None and math.isfinite(limit):
            for sign in (1, -1):
                fig.add_hline(y=sign * limit, line=dict(color="#555555", width=1, dash="dot"), row=r, col=1)
        fig.update_yaxes(title_text=title, title_font=dict(size=11), row=r, col=1)
    _mark_corners(fig, corners)
    n = len(rows)
    fig.update_xaxes(rangeslider=dict(visible=True, thickness=0.035), row=n, col=1)
    fig.update_xaxes(title_text="time [s]", row=n, col=1)
    span = (float(t[0]), float(t[-1]))
    buttons = [dict(label="whole run", method="relayout", args=[{"xaxis.range": list(span)}])]
    buttons += [dict(label=f"corner {label}", method="relayout",
                     args=[{"xaxis.range": [max(span[0], tc - CORNER_BEFORE_S), min(span[1], tc + CORNER_AFTER_S)]}])
                for label, tc in corners]
    fig.update_layout(
        template=PLOTLY_TEMPLATE, height=190 * n + 140, margin=dict(l=70, r=10, t=80, b=40), hovermode="x unified",
        title=dict(text="Time series (one time axis: drag to zoom, use the slider or the buttons; "
                        "vertical axes follow the shown range)", x=0.01, font=dict(size=14)),
        legend=dict(groupclick="toggleitem", tracegroupgap=8, font=dict(size=10)),
        updatemenus=[dict(type="buttons", direction="right", x=0.0, xanchor="left", y=1.0, yanchor="bottom",
                          pad=dict(t=28), buttons=buttons, showactive=False, font=dict(size=11))])
    return fig, bins, points


def corner_figure(ds, scenario, corners, max_points=MAX_CORNER_POINTS):
    """One row per corner: top view near it, errors, inputs as % of their limits (plotly Figure), and the step."""
    t = ds["time"].values
    limits = scenario.limits.tau_max if scenario is not None else (math.inf,) * 3
    scaled = all(math.isfinite(v) for v in limits)
    titles = []
    for label, tc in corners:
        titles += [f"corner {label} ({tc:g} s): top view", f"corner {label}: position errors [m]",
                   f"corner {label}: inputs " + ("[% of limit]" if scaled else "[N, N m]")]
    fig = make_subplots(rows=len(corners), cols=3, subplot_titles=titles, horizontal_spacing=0.07,
                        vertical_spacing=0.32 / max(1, len(corners)), column_widths=[0.3, 0.35, 0.35])
    step_used = 1
    for r, (label, tc) in enumerate(corners, start=1):
        a, b = np.searchsorted(t, [tc - CORNER_BEFORE_S, tc + CORNER_AFTER_S])
        step = max(1, math.ceil((b - a) / max_points))
        step_used = max(step_used, step)
        i = np.arange(a, b, step)
        first = r == 1
        tt = _f32(t[i])
        fig.add_trace(go.Scatter(x=_f32(ds["y"].values[i]), y=_f32(ds["x"].values[i]), mode="lines", name="AUV path",
                                 line=dict(color=PATH_COLOR, width=2.5), legendgroup="path", showlegend=first,
                                 customdata=tt, hovertemplate="t = %{customdata:.2f} s"), row=r, col=1)
        fig.add_trace(go.Scatter(x=_f32(ds["y_d"].values[i]), y=_f32(ds["x_d"].values[i]), mode="lines",
                                 name="reference", line=dict(color=REFERENCE_COLOR, width=1.2, dash="dash"),
                                 legendgroup="ref", showlegend=first, customdata=tt,
                                 hovertemplate="t = %{customdata:.2f} s"), row=r, col=1)
        pc = scenario.trajectory.position([tc])[0]
        fig.add_trace(go.Scatter(x=[pc[1]], y=[pc[0]], mode="markers+text", text=[label], textposition="top right",
                                 marker=dict(color="dimgray", size=6), showlegend=False, hoverinfo="skip"),
                      row=r, col=1)
        axis = "" if r == 1 else str(3 * (r - 1) + 1)
        fig.update_xaxes(title_text="y east [m]", row=r, col=1)
        fig.update_yaxes(title_text="x north [m]", scaleanchor=f"x{axis}", scaleratio=1, row=r, col=1)
        for k, (var, color) in enumerate((("E", "black"), ("e_x", "#1f77b4"), ("e_y", "#d62728"),
                                          ("e_z", "#2ca02c"))):
            fig.add_trace(go.Scatter(x=tt, y=_f32(ds[var].values[i]), mode="lines", name=var, legendgroup=var,
                                     showlegend=first, line=dict(color=color, width=2 if var == "E" else 1.2)),
                          row=r, col=2)
        for k, (axis_name, color) in enumerate((("u", "#1f77b4"), ("q", "#2ca02c"), ("r", "#d62728"))):
            scale = 100.0 / limits[k] if scaled else 1.0
            for suffix, dash in (("_cmd", "dot"), ("", None)):
                var = f"tau_{axis_name}{suffix}"
                if var in ds:
                    fig.add_trace(go.Scatter(x=tt, y=_f32(ds[var].values[i] * scale), mode="lines",
                                             name=f"{var}" + (" (commanded)" if suffix else " (applied)"),
                                             legendgroup=var, showlegend=first,
                                             line=dict(color=color, width=1.2, dash=dash)), row=r, col=3)
        if scaled:
            for sign in (1, -1):
                fig.add_hline(y=100.0 * sign, line=dict(color="#555555", width=1, dash="dot"), row=r, col=3)
        for col in (2, 3):
            fig.add_vline(x=tc, line=dict(color="#bbbbbb", width=1), row=r, col=col)
            fig.update_xaxes(title_text="time [s]", row=r, col=col)
    fig.update_layout(template=PLOTLY_TEMPLATE, height=max(360, 330 * len(corners)), margin=dict(l=60, r=10, t=70, b=40),
                      title=dict(text=f"Corners, from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after "
                                 "(the corner is the grey line)", x=0.01, font=dict(size=14)),
                      legend=dict(font=dict(size=10)))
    fig.update_annotations(font_size=12)
    return fig, step_used


def navigation_figure(ds, scenario, corners, max_points=MAX_POINTS):
    """The navigation filter's errors (estimate - truth) at its instants with its 3-sigma band, one row per
    panel of :data:`.plots.NAVIGATION_PANELS` (plotly Figure), or None for a run without the filter."""
    if "nav_x" not in ds:
        return None
    ds, every = navigation_instants(ds, scenario)
    t = ds["time"].values
    fine = [tuple(np.searchsorted(t, [tc - CORNER_BEFORE_S, tc + CORNER_AFTER_S])) for _, tc in corners]
    fig = make_subplots(rows=len(NAVIGATION_PANELS), cols=1, shared_xaxes=True, vertical_spacing=0.02)
    colors = ("#1f77b4", "#d62728")
    fills = ("rgba(31,119,180,{})", "rgba(214,39,40,{})")
    # the band at a stride of its own, its largest (light) and least (dark) over each stride: the velocity's band
    # saws between the DVL's samples, and drawn at the error's extremes it was stripes
    stride, _ = stride_indices(len(t), max_points)
    t_stride = _f32(t[stride])
    for r, (label, entries, scale, units) in enumerate(NAVIGATION_PANELS, start=1):
        for k, entry in enumerate(entries):
            error, band = navigation_error(ds, entry)
            inside = float(np.mean(np.abs(error) <= band))
            idx, _, _ = minmax_indices(error, max_points, fine)
            x = _f32(t[idx])
            group = f"nav_{entry}"
            for reduce, alpha, what in ((np.maximum, 0.12, "largest"), (np.minimum, 0.25, "least")):
                bound = _f32(reduce.reduceat(band, stride) * scale)
                fig.add_trace(go.Scatter(x=t_stride, y=bound, mode="lines", line=dict(width=0),
                                         legendgroup=group, showlegend=False, hoverinfo="skip"), row=r, col=1)
                fig.add_trace(go.Scatter(x=t_stride, y=-bound, mode="lines", line=dict(width=0),
                                         fill="tonexty", fillcolor=fills[k].format(alpha), legendgroup=group,
                                         name=f"{entry}: 3σ, its {what} per drawn interval", hoverinfo="skip"),
                              row=r, col=1)
            fig.add_trace(go.Scatter(x=x, y=_f32(error[idx] * scale), mode="lines", legendgroup=group,
                                     name=f"{entry} error ({100 * inside:.1f} % within 3σ)",
                                     line=dict(width=1.1, color=colors[k]), hovertemplate="%{y:.4g}"), row=r, col=1)
        fig.update_yaxes(title_text=f"{label} [{units}]", title_font=dict(size=11), row=r, col=1)
    _mark_corners(fig, corners)
    n = len(NAVIGATION_PANELS)
    fig.update_xaxes(title_text="time [s]", row=n, col=1)
    fig.update_layout(
        template=PLOTLY_TEMPLATE, height=170 * n + 120, margin=dict(l=70, r=10, t=70, b=40), hovermode="x unified",
        title=dict(text=f"Navigation ({scenario.navigation.filter} filter): estimate - truth at its instants (every "
                        f"{every * scenario.integrator.h:g} s), shaded: the filter's own 3σ", x=0.01,
                   font=dict(size=14)),
        legend=dict(groupclick="togglegroup", font=dict(size=10)))
    return fig
