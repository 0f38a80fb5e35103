"""``report.html``: one self-contained interactive page of a run (plotly, embedded).

The page has, from the top:

- what was run (scenario, law, backend, horizon) and, if the run ended
  early, the event with its message and state;
- the 3-D path against the reference, which can be rotated and zoomed
  (depth increases downward); a marker follows the time under the mouse in
  the time series;
- the time series (E, body-frame position errors, attitude errors,
  velocities, rates, commanded and applied inputs with their limits,
  det(I - G)) on one linked time axis, with a range slider, buttons that jump
  to each corner, and the vertical axes rescaled to what is shown;
- per-corner panels: top view near the corner, errors and inputs (as a
  percentage of their limits) from :data:`CORNER_BEFORE_S` before to
  :data:`CORNER_AFTER_S` after it;
- the metrics table (:func:`auvsim.core.metrics.compute`) and the scenario as TOML.

**Decimation.** A 1600-s run recorded every step has 160 001 samples per
variable.  Each time-series curve is drawn with at most
:data:`MAX_POINTS` points: the samples are cut into bins and the minimum
and maximum of each bin are kept, so no peak is lost.  The 3-D path keeps
every k-th sample (at most :data:`MAX_PATH_POINTS`) and the corners; the
corner panels every k-th sample of their window (at most
:data:`MAX_CORNER_POINTS`).  The page states what it did.  Data are stored as
float32 (base64 typed arrays).

**Size.** plotly.js (about 4.8 MB, minified) is embedded once, so the page
opens without a network; with the data bounded as above the page stays
under :data:`PAGE_LIMIT_BYTES` whatever the length of the run, and the page
states its own size.
"""

from __future__ import annotations

import html
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import files
from ..exceptions import AuvsimError

#: Points per time-series curve (min/max of bins of recorded samples).
MAX_POINTS = 4000
#: Points of the 3-D path and of the reference drawn with it.
MAX_PATH_POINTS = 4000
#: Points per curve of a corner panel.
MAX_CORNER_POINTS = 800
#: Corner panels span from this many seconds before each corner ...
CORNER_BEFORE_S = 10.0
#: ... to this many after.
CORNER_AFTER_S = 30.0
#: At most this many corners get a panel (and a button); the page says so when there are more.
MAX_CORNER_PANELS = 12
#: The page is smaller than this (plotly.js included), for a run of any length.
PAGE_LIMIT_BYTES = 8_000_000

PATH_COLOR = "#1f77b4"
REFERENCE_COLOR = "black"
CONFIG = {"displaylogo": False, "responsive": True, "toImageButtonOptions": {"format": "png", "scale": 2}}
TEMPLATE = "plotly_white"


class ReportError(AuvsimError):
    """The report page cannot be written as asked."""


# ----------------------------------------------------------------------------------------------------
# decimation


@dataclass(frozen=True)
class Decimation:
    """How the recorded samples were thinned for display (stated on the page).

    Attributes
    ----------
    samples : int
        Recorded samples per variable.
    bin : int
        Samples per bin of a time-series curve (1: every sample drawn) ...
    corner_bin : int
        ... and near the corners (from ``CORNER_BEFORE_S`` before to ``CORNER_AFTER_S`` after).
    points : int
        The largest number of points of a time-series curve.
    path_step : int
        Every ``path_step``-th sample is drawn in the 3-D path (plus the corners).
    path_points : int
    corner_step : int
        Every ``corner_step``-th sample is drawn in a corner panel (0: no corner panels).
    dt : float
        Seconds between recorded samples.
    """

    samples: int
    bin: int
    corner_bin: int
    points: int
    path_step: int
    path_points: int
    corner_step: int
    dt: float

    def sentences(self):
        """The statement of the page, as a list of sentences."""
        dt = self.dt
        out = [f"Recorded: {self.samples:,} samples per variable, every {_seconds(dt)}."]
        if self.bin > 1:
            near = (f"; from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after each corner, of every bin of "
                    f"{self.corner_bin:,} ({_seconds(self.corner_bin * dt)})" if self.corner_bin != self.bin else "")
            out.append(f"Time series: each curve shows the minimum and the maximum of every bin of {self.bin:,} "
                       f"samples ({_seconds(self.bin * dt)}){near}; at most {self.points:,} points per curve, "
                       "so that no peak is lost.")
        else:
            out.append("Time series: every recorded sample.")
        out.append(f"3-D path: {_every(self.path_step)}"
                   + (f" ({_seconds(self.path_step * dt)})" if self.path_step > 1 else "")
                   + f" and the corners, {self.path_points:,} points.")
        if self.corner_step:
            out.append(f"Corner panels: {_every(self.corner_step)}"
                       + (f" ({_seconds(self.corner_step * dt)})" if self.corner_step > 1 else "")
                       + f" from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after each corner.")
        return out


def _seconds(s):
    return f"{s:.3g} s"


def _every(k):
    """'every 41st sample'."""
    if k == 1:
        return "every recorded sample"
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"every {k:,}{suffix} sample"


def _minmax(values, offset, max_points):
    """Indices (from ``offset``) of the minimum and maximum of every bin of ``values``; the bin size."""
    n = values.size
    if n <= max_points:
        return offset + np.arange(n), 1
    size = math.ceil(2 * n / max(2, max_points - 2))
    m = n // size
    body = values[: m * size].reshape(m, size)
    finite = np.isfinite(body)
    lo = np.where(finite, body, np.inf).argmin(axis=1)  # an all-NaN bin gives its first sample: a gap stays
    hi = np.where(finite, body, -np.inf).argmax(axis=1)
    base = np.arange(m) * size
    idx = [base + lo, base + hi, [0, n - 1]]
    rest = values[m * size:]
    if rest.size and np.isfinite(rest).any():
        idx.append(m * size + np.array([np.nanargmin(rest), np.nanargmax(rest)]))
    return offset + np.unique(np.concatenate(idx)), size


def minmax_indices(values, max_points, fine=(), fine_share=0.6):
    """Indices of the samples that keep the shape of ``values`` in about ``max_points`` points.

    The samples are cut into bins, and in each the samples of its minimum
    and of its maximum are kept (in time order), so no peak is lost.  The
    spans ``fine`` (index ranges ``(a, b)``, e.g. around the corners) get
    ``fine_share`` of the points and so smaller bins than the rest.

    Returns
    -------
    (ndarray of int, int, int)
        The sorted indices, the bin size outside ``fine`` and inside it (1: every sample).
    """
    values = np.asarray(values, dtype=float)
    n = values.size
    if n <= max_points:
        return np.arange(n), 1, 1
    mask = np.zeros(n, dtype=bool)
    for a, b in fine:
        mask[max(0, a):min(n, b)] = True
    n_fine = int(mask.sum())
    if n_fine == 0 or n_fine == n:
        idx, size = _minmax(values, 0, max_points)
        return idx, size, size
    edges = np.flatnonzero(np.diff(np.r_[False, mask, False]))  # starts and stops of the fine runs
    runs = list(zip(edges[::2], edges[1::2]))
    coarse_points = int(max_points * (1 - fine_share))
    fine_points = max_points - coarse_points
    parts, sizes = [], {True: 1, False: 1}
    starts = [0] + [b for _, b in runs]
    stops = [a for a, _ in runs] + [n]
    for a, b in zip(starts, stops):  # coarse pieces, each its share of the coarse points
        if b > a:
            i, size = _minmax(values[a:b], a, max(4, round(coarse_points * (b - a) / (n - n_fine))))
            parts.append(i)
            sizes[False] = max(sizes[False], size)
    for a, b in runs:
        i, size = _minmax(values[a:b], a, max(4, round(fine_points * (b - a) / n_fine)))
        parts.append(i)
        sizes[True] = max(sizes[True], size)
    return np.unique(np.concatenate(parts)), sizes[False], sizes[True]


def _stride(n, max_points, keep=()):
    step = max(1, math.ceil(n / max_points))
    idx = np.unique(np.concatenate([np.arange(0, n, step), [n - 1], np.asarray(keep, dtype=int)]))
    return idx, step


def _f32(a):
    return np.asarray(a, dtype=np.float32)


# ----------------------------------------------------------------------------------------------------
# figures


def _corners(scenario, ds):
    from .plots import corners_to_mark  # noqa: PLC0415

    t = ds["time"].values
    corners, note = corners_to_mark(scenario) if scenario is not None else ((), "")
    shown = [(str(label), float(tc)) for label, tc in corners if t[0] <= tc <= t[-1]]
    if len(shown) > MAX_CORNER_PANELS:
        note = f"{len(shown)} corners in the run; panels and buttons for the first {MAX_CORNER_PANELS}"
        shown = shown[:MAX_CORNER_PANELS]
    return shown, note


def path_figure(ds, scenario, corners, step_points=MAX_PATH_POINTS):
    """The 3-D path and reference (plotly Figure) and the number of points and step used."""
    import plotly.graph_objects as go  # noqa: PLC0415

    from ..core import results  # noqa: PLC0415

    t = ds["time"].values
    keep = np.clip(np.searchsorted(t, [tc for _, tc in corners]), 0, len(t) - 1)
    idx, step = _stride(len(t), step_points, keep)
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
        template=TEMPLATE, height=620, margin=dict(l=0, r=0, t=40, b=0), uirevision="path",
        title=dict(text="3-D path against the reference (drag to rotate, scroll to zoom; depth down)", x=0.01,
                   font=dict(size=14)),
        legend=dict(x=0.01, y=0.95, bgcolor="rgba(255,255,255,0.7)"),
        scene=dict(xaxis_title="x north [m]", yaxis_title="y east [m]", zaxis_title="z depth [m]",
                   zaxis=dict(autorange="reversed"), aspectmode="manual",
                   aspectratio=dict(x=float(ratio[0]), y=float(ratio[1]), z=float(ratio[2])),
                   camera=dict(eye=dict(x=-1.25, y=-1.25, z=0.75))))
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


def series_figure(ds, scenario, corners, max_points=MAX_POINTS):
    """The time series on one linked time axis (plotly Figure).

    Returns
    -------
    (Figure, (int, int), int)
        The figure, the bin sizes (away from and near the corners) and the
        largest number of points of a curve.
    """
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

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
    for label, tc in corners:
        fig.add_vline(x=tc, line=dict(color="#bbbbbb", width=1))
    # corner labels above the first panel
    for label, tc in corners:
        fig.add_annotation(x=tc, y=1.0, xref="x", yref="paper", text=label, showarrow=False, yanchor="bottom",
                           font=dict(size=11, color="#555555"))
    n = len(rows)
    fig.update_xaxes(rangeslider=dict(visible=True, thickness=0.035), row=n, col=1)
    fig.update_xaxes(title_text="time [s]", row=n, col=1)
    span = (float(t[0]), float(t[-1]))
    buttons = [dict(label="whole run", method="relayout", args=[{"xaxis.range": list(span)}])]
    buttons += [dict(label=f"corner {label}", method="relayout",
                     args=[{"xaxis.range": [max(span[0], tc - CORNER_BEFORE_S), min(span[1], tc + CORNER_AFTER_S)]}])
                for label, tc in corners]
    fig.update_layout(
        template=TEMPLATE, height=190 * n + 140, margin=dict(l=70, r=10, t=80, b=40), hovermode="x unified",
        title=dict(text="Time series (one time axis: drag to zoom, use the slider or the buttons; "
                        "vertical axes follow the shown range)", x=0.01, font=dict(size=14)),
        legend=dict(groupclick="toggleitem", tracegroupgap=8, font=dict(size=10)),
        updatemenus=[dict(type="buttons", direction="right", x=0.0, xanchor="left", y=1.0, yanchor="bottom",
                          pad=dict(t=28), buttons=buttons, showactive=False, font=dict(size=11))])
    return fig, bins, points


def corner_figure(ds, scenario, corners, max_points=MAX_CORNER_POINTS):
    """One row per corner: top view near it, errors, inputs as % of their limits (plotly Figure), and the step."""
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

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
    fig.update_layout(template=TEMPLATE, height=max(360, 330 * len(corners)), margin=dict(l=60, r=10, t=70, b=40),
                      title=dict(text=f"Corners, from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after "
                                 "(the corner is the grey line)", x=0.01, font=dict(size=14)),
                      legend=dict(font=dict(size=10)))
    fig.update_annotations(font_size=12)
    return fig, step_used


# ----------------------------------------------------------------------------------------------------
# tables and text


def _cell(v):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return ", ".join(_cell(x) for x in v)
    return str(v)


def metrics_tables(m):
    """HTML tables of a metrics dict: scalars in one table, each table of tables as one table."""
    scalars = [(k, v) for k, v in m.items() if not isinstance(v, dict) and k != "event"]
    parts = ["<table class='kv'><tbody>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(_cell(v))}</td></tr>" for k, v in scalars) + "</tbody></table>"]
    for name, value in m.items():
        if not isinstance(value, dict) or name == "event":
            continue
        if value and all(isinstance(v, dict) for v in value.values()):
            cols = []
            for v in value.values():
                cols += [c for c in v if c not in cols]
            head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
            body = "".join(f"<tr><th>{html.escape(str(k))}</th>" + "".join(
                f"<td>{html.escape(_cell(v.get(c)))}</td>" for c in cols) + "</tr>" for k, v in value.items())
            parts.append(f"<h3>{html.escape(name)}</h3><table><thead><tr><th></th>{head}</tr></thead>"
                         f"<tbody>{body}</tbody></table>")
        else:
            body = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(_cell(v))}</td></tr>"
                           for k, v in value.items())
            parts.append(f"<h3>{html.escape(name)}</h3><table class='kv'><tbody>{body}</tbody></table>")
    return "\n".join(parts)


def scenario_toml(ds):
    """The scenario table of a result (``scenario_json``) as TOML text."""
    import tomli_w  # noqa: PLC0415

    from ..campaign.report import toml_ready  # noqa: PLC0415

    return tomli_w.dumps(toml_ready(json.loads(ds.attrs["scenario_json"])))


def _event_html(ds):
    from ..core import results  # noqa: PLC0415

    event = results.event_of(ds)
    if event is None:
        return ""
    state = event.get("state") or {}
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(_cell(v))}</td></tr>" for k, v in state.items())
    return (f"<section class='event' id='event'><h2>The run ended early: {html.escape(str(event['name']))} at "
            f"t = {float(event['time']):.4g} s</h2><p>{html.escape(str(event.get('message', '')))}</p>"
            + (f"<details><summary>state at the end</summary><table class='kv'>{rows}</table></details>"
               if rows else "") + "</section>")


STYLE = """
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif; margin: 0 auto; max-width: 1400px;
       padding: 0 16px 40px; color: #222; }
h1 { font-size: 22px; margin: 18px 0 4px; } h2 { font-size: 18px; margin: 28px 0 8px; }
h3 { font-size: 14px; margin: 16px 0 4px; }
table { border-collapse: collapse; font-size: 13px; margin: 4px 0 8px; }
th, td { border: 1px solid #ddd; padding: 3px 8px; text-align: left; } td { font-variant-numeric: tabular-nums; }
table.kv th { background: #f6f6f6; font-weight: 600; }
thead th { background: #f0f0f0; }
pre { background: #f7f7f7; border: 1px solid #e3e3e3; padding: 10px; font-size: 12px; overflow-x: auto; }
.event { background: #fff1f0; border: 1px solid #f3b3ae; padding: 4px 14px 10px; margin: 12px 0; }
.note { color: #555; font-size: 13px; }
.plot { border: 1px solid #eee; margin: 6px 0 10px; }
"""

# Links the page's plots: the 3-D marker follows the time under the mouse in the time series, and the
# vertical axes of the time series fit the shown time range.  Uses plotly.js' documented events only.
SCRIPT = """
(function () {
  var ts = document.getElementById('timeseries'), p3 = document.getElementById('path3d');
  if (!ts || !p3 || !window.Plotly) { return; }
  var marker = p3.data.length - 1;
  function nearest(xs, t) {
    var lo = 0, hi = xs.length - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (xs[mid] < t) { lo = mid; } else { hi = mid; } }
    return (Math.abs(xs[hi] - t) < Math.abs(xs[lo] - t)) ? hi : lo;
  }
  ts.on('plotly_hover', function (ev) {
    if (!ev.points.length) { return; }
    var path = p3._fullData[0], i = nearest(path.customdata, ev.points[0].x);
    Plotly.restyle(p3, {x: [[path.x[i]]], y: [[path.y[i]]], z: [[path.z[i]]]}, [marker]);
  });
  var busy = false;
  function fit(range) {
    var update = {}, axes = {};
    ts._fullData.forEach(function (tr) {
      var ax = tr.yaxis.replace('y', 'yaxis'), xs = tr.x, ys = tr.y, lo = Infinity, hi = -Infinity;
      for (var i = 0; i < xs.length; i++) {
        if (range && (xs[i] < range[0] || xs[i] > range[1])) { continue; }
        var v = ys[i]; if (isFinite(v)) { if (v < lo) { lo = v; } if (v > hi) { hi = v; } }
      }
      var a = axes[ax] || (axes[ax] = [Infinity, -Infinity]);
      a[0] = Math.min(a[0], lo); a[1] = Math.max(a[1], hi);
    });
    (ts.layout.shapes || []).forEach(function (s) {  // keep the input limits in view
      if (s.type === 'line' && s.y0 === s.y1 && s.yref && s.yref !== 'paper') {
        var a = axes[s.yref.replace('y', 'yaxis')]; if (a) { a[0] = Math.min(a[0], s.y0); a[1] = Math.max(a[1], s.y0); }
      }
    });
    Object.keys(axes).forEach(function (ax) {
      var a = axes[ax]; if (!isFinite(a[0]) || !isFinite(a[1])) { return; }
      var pad = 0.06 * ((a[1] - a[0]) || Math.abs(a[1]) || 1);
      update[ax + '.range'] = [a[0] - pad, a[1] + pad];
    });
    busy = true;
    Plotly.relayout(ts, update).then(function () { busy = false; }, function () { busy = false; });
  }
  ts.on('plotly_relayout', function (ev) {
    if (busy) { return; }
    var keys = Object.keys(ev), range = null, changed = false;
    keys.forEach(function (k) {
      if (/^xaxis\\d*\\.range\\[0\\]$/.test(k)) { range = [ev[k], ev[k.replace('[0]', '[1]')]]; changed = true; }
      else if (/^xaxis\\d*\\.range$/.test(k)) { range = ev[k]; changed = true; }
      else if (/^xaxis\\d*\\.autorange$/.test(k)) { changed = true; }
    });
    if (changed) { fit(range); }
  });
  fit(null);
})();
"""


def figure_div(fig, div_id, height):
    import plotly.io as pio  # noqa: PLC0415

    return ("<div class='plot'>" + pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id,
                                               config=CONFIG, default_height=f"{height}px", default_width="100%")
            + "</div>")


def build_html(ds, scenario=None, metrics=None):
    """The report page of a run as one HTML string, and its :class:`Decimation`.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`auvsim.simulate` (or :func:`auvsim.core.results.load`).
    scenario : Scenario, optional
        The scenario it was run with (corners, limits); default: rebuilt from
        ``ds.attrs["scenario_json"]``.
    metrics : dict, optional
        :func:`auvsim.core.metrics.compute` of the run; computed when not given.
    """
    import plotly.offline  # noqa: PLC0415

    from ..core import metrics as metrics_module  # noqa: PLC0415
    from ..core import results  # noqa: PLC0415
    from .animate import scenario_of  # noqa: PLC0415

    if scenario is None:
        scenario = scenario_of(ds)
    note = ""
    if metrics is None:
        try:
            metrics = metrics_module.compute(ds, scenario)
        except ValueError as exc:
            metrics, note = None, str(exc)
    corners, corner_note = _corners(scenario, ds)
    t = ds["time"].values
    path_fig, path_points, path_step = path_figure(ds, scenario, corners)
    ts_fig, bins, points = series_figure(ds, scenario, corners)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else float(ds.attrs.get("h", 0.0))
    parts_corner, corner_step = "", 0
    if corners:
        c_fig, corner_step = corner_figure(ds, scenario, corners)
        parts_corner = figure_div(c_fig, "corners", c_fig.layout.height)
    else:
        parts_corner = "<p class='note'>The reference has no corners in this run.</p>"
    dec = Decimation(len(t), bins[0], bins[1], points, path_step, path_points, corner_step, dt)

    a = ds.attrs
    event = results.event_of(ds)
    status = "completed" if event is None else f"ended early: {event['name']} at t = {float(event['time']):.4g} s"
    law = scenario.law_description() if scenario is not None else a.get("law", "")
    info = [("scenario", a.get("scenario", "")), ("source", a.get("scenario_source", "")),
            ("law", law), ("variant", a.get("variant", "")), ("outcome", status),
            ("simulated", f"{float(t[0]):g} s to {float(t[-1]):g} s, h = {float(a.get('h', dt)):g} s, recorded every "
                          f"{int(a.get('record_every', 1))} step(s)"),
            ("backend", a.get("backend", "")), ("auvsim", a.get("auvsim_version", "")),
            ("wall time", f"{float(a.get('wall_time_s', float('nan'))):.3g} s")]
    info_html = "<table class='kv'><tbody>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in info if v != "") + \
        "</tbody></table>"
    title = f"auvsim run: {a.get('scenario', '')}"
    body = [f"<h1>{html.escape(title)}</h1>", info_html, _event_html(ds),
            "<p class='note' id='decimation'>" + html.escape(" ".join(dec.sentences())) + "</p>",
            "<p class='note' id='page-size'>__PAGE_SIZE__</p>",
            "<h2>Path</h2>", figure_div(path_fig, "path3d", path_fig.layout.height),
            "<h2>Time series</h2>",
            (f"<p class='note'>{html.escape(corner_note)}</p>" if corner_note else ""),
            figure_div(ts_fig, "timeseries", ts_fig.layout.height),
            "<h2>Corners</h2>", parts_corner,
            "<h2>Metrics</h2>",
            metrics_tables(metrics) if metrics is not None else f"<p class='note'>{html.escape(note)}</p>",
            "<h2>Scenario</h2>",
            "<p class='note'>The scenario table of the run (what differs from the defaults); "
            "<code>auvsim run FILE.toml</code> reruns it.</p>",
            f"<pre id='scenario-toml'>{html.escape(scenario_toml(ds))}</pre>",
            f"<p class='note'>Drawn with plotly.js {html.escape(plotly.offline.get_plotlyjs_version())}, embedded in "
            "this page: it opens without a network.</p>"]
    return page_html(title, body, "a page for a run of any length", script=SCRIPT), dec


def page_html(title, body, bound_of, style="", script=""):
    """One self-contained page: plotly.js inline, ``body`` (HTML pieces), and the page's own size.

    The element holding ``__PAGE_SIZE__`` in ``body`` is replaced by a statement of the page's
    size and its bound, ``bound_of`` naming what the bound holds for.
    """
    import plotly.offline  # noqa: PLC0415

    js = plotly.offline.get_plotlyjs()
    page = ("<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
            "<meta name='viewport' content='width=device-width, initial-scale=1'>"
            f"<title>{html.escape(title)}</title><style>{STYLE}{style}</style>"
            f"<script type='text/javascript'>{js}</script></head><body>\n"
            + "\n".join(body) + (f"\n<script>{script}</script>" if script else "") + "\n</body></html>\n")
    stated = (f"This page: {len(page.encode('utf-8')) / 1e6:.1f} MB, of which plotly.js "
              f"{len(js.encode('utf-8')) / 1e6:.1f} MB; {bound_of} stays under {PAGE_LIMIT_BYTES / 1e6:.0f} MB.")
    return page.replace("__PAGE_SIZE__", html.escape(stated), 1)


@dataclass(frozen=True)
class ReportInfo:
    """What :func:`write_report` wrote: the path, its size in bytes and the decimation."""

    path: Path
    bytes: int
    decimation: Decimation


def write_report(ds, scenario, path, metrics=None):
    """Write the self-contained report page of a run to ``path``, atomically.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`auvsim.simulate` (or :func:`auvsim.core.results.load`).
    scenario : Scenario or None
        The scenario it was run with; None: rebuilt from the result.
    path : str or Path
        The HTML file to write.
    metrics : dict, optional
        The run's :func:`auvsim.core.metrics.compute` (computed when not given).

    Returns
    -------
    ReportInfo
    """
    path = files.check_file(path)
    text, dec = build_html(ds, scenario, metrics)
    files.write_text_atomic(path, text)
    return ReportInfo(path, path.stat().st_size, dec)


# ----------------------------------------------------------------------------------------------------
# command line


def add_parser(subparsers):
    """Register ``auvsim report RESULT.nc [--out report.html]`` on an argparse ``subparsers``."""
    p = subparsers.add_parser("report", help="write the interactive report page (report.html) of a result",
                              description="One self-contained HTML page of a run: the 3-D path, linked time "
                              "series, per-corner panels, the metrics and the scenario. Opens without a network.")
    p.add_argument("result", help="a result.nc written by auvsim run")
    p.add_argument("--out", default=None, help="HTML file (default: report.html beside RESULT)")
    p.set_defaults(func=main)
    return p


def add_run_arguments(run_parser):
    """``auvsim run --html``."""
    run_parser.add_argument("--html", action="store_true",
                            help="also write report.html (interactive, self-contained; see auvsim report)")


def write_for_run(ds, scenario, args, path_for, metrics=None):
    """Write the report page of ``auvsim run --html``; return its path, or None.

    ``path_for`` maps a file name to the path to write
    (:meth:`auvsim.files.StagedOutputs.path`).  Like the figures, a page
    that fails to build costs a warning, not the result.
    """
    if not getattr(args, "html", False):
        return None
    try:
        return write_report(ds, scenario, path_for("report.html"), metrics=metrics).path
    except Exception as exc:  # noqa: BLE001  (a page must not cost the result)
        print(f"auvsim: warning: report.html could not be written ({type(exc).__name__}: {exc}); "
              "the result and the metrics are saved", file=sys.stderr)
        return None


def main(args):
    """``auvsim report``: load the result, write the page, say what was written."""
    from .animate import load_result  # noqa: PLC0415

    out = Path(args.out) if args.out else Path(args.result).with_name("report.html")
    files.check_file(out)
    ds = load_result(args.result)
    info = write_report(ds, None, out)
    print(f"wrote {info.path}: {info.bytes / 1e6:.1f} MB; {' '.join(info.decimation.sentences()[1:2])}",
          file=sys.stdout)
    return 0
