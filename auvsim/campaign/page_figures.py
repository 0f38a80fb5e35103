"""The interactive figures of a campaign's page (plotly), and the bounds that keep the page small.

:mod:`.html` builds the page from them (its docstring says what each shows
and why the page stays under its size bound whatever the number of runs).
Every figure draws at most :data:`MAX_SETTINGS_DRAWN` settings; ECDF curves
keep evenly spaced ranks (:data:`MAX_ECDF_POINTS`, :data:`ECDF_POINTS_PER_PANEL`),
scatter panels a sample of the runs (:func:`sample_runs`), histograms are
binned before they are drawn, and an axis ends at a quantile where a few
values lie far out (:func:`view_range`).  Data are stored as float32 or
int32 (plotly writes them as base64 typed arrays).

This module imports plotly; :mod:`.html` imports it when a page is built,
not when the command line is set up.
"""

from __future__ import annotations

import html
import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from ..outputs.html_page import PLOTLY_TEMPLATE
from . import analysis
from . import design as campaign_design
from .outcomes import OUTCOMES, THRESHOLD_M
from .report_text import setting_label, tick_label

#: Points per ECDF curve at most (evenly spaced ranks of the sorted values) ...
MAX_ECDF_POINTS = 1500
#: ... and per panel, shared by the settings drawn.
ECDF_POINTS_PER_PANEL = 4000
#: Runs drawn per scatter panel at most.
MAX_SCATTER_RUNS = 2000
#: Conditions drawn in a paired scatter at most.
MAX_PAIRED_POINTS = 1000
#: Parameters that get a scatter panel at most (ordered by failure-driver p-value).
MAX_DRIVER_PANELS = 30
#: Cells of a success map at most (over the first two grid keys).
MAX_MAP_CELLS = 2500
#: Settings drawn in the figures at most (the tables list every setting).
MAX_SETTINGS_DRAWN = 8
#: Bins of a histogram of paired differences.
HISTOGRAM_BINS = 40
#: Share of the differences left out on each side of a histogram's range (counted in its end bins).
HISTOGRAM_TAIL = 0.01
#: An axis ends at this quantile of its values (and starts at 1 minus it) when the values beyond lie far out.
VIEW_QUANTILE = 0.995
#: The Sobol panels' vertical axis shows at most this range (indices lie in [0, 1]; their intervals may not).
SOBOL_AXIS = (-0.25, 1.25)
#: Seed of the sample of runs drawn in the scatter panels (the page is the same for the same dataset).
SAMPLE_SEED = 0

#: Metrics shown as distributions: (name, axis label).
DISTRIBUTIONS = (("corner_E_max_worst", "largest corner error b-f [m]"),
                 ("E_max_after_100s", "largest E after 100 s [m]"),
                 ("theta_max_deg", "largest |theta| [deg]"),
                 ("tau_u_peak_commanded", "peak commanded tau_u [N]"),
                 ("tau_q_peak_commanded", "peak commanded tau_q [N m]"),
                 ("tau_r_peak_commanded", "peak commanded tau_r [N m]"))
#: One colour per setting drawn.
SETTING_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")


# ----------------------------------------------------------------------------------------------------
# what is drawn, and the pieces the figures share


def sample_runs(ds, outcome, limit, seed=SAMPLE_SEED):
    """Indices of at most about ``limit`` runs: the conditions with a run that ended early or raised first,
    then a random sample of the others; whole conditions, so that the settings of a condition stay together."""
    n = ds.sizes["run"]
    if n <= limit:
        return np.arange(n)
    condition = ds["condition"].values
    conditions = np.unique(condition)
    keep = max(1, int(limit * conditions.size // n))
    bad = np.unique(condition[np.isin(outcome, ("ended", "raised"))])
    rng = np.random.default_rng(seed)
    order = np.concatenate([rng.permutation(bad), rng.permutation(np.setdiff1d(conditions, bad))])
    return np.flatnonzero(np.isin(condition, order[:keep]))


def view_range(values, lower=True):
    """(lo, hi, capped): the range of the finite ``values``, ending at the :data:`VIEW_QUANTILE` quantile (and,
    with ``lower``, starting at the opposite one) where a few values lie further out than half the range, so
    that one outlier does not squeeze the rest into a line."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size:
        return 0.0, 1.0, False
    lo, hi = float(v.min()), float(v.max())
    q_lo, q_hi = (float(x) for x in np.quantile(v, [1 - VIEW_QUANTILE, VIEW_QUANTILE]))
    capped = False
    if hi > q_hi + 0.5 * (q_hi - lo) and q_hi > lo:
        hi, capped = q_hi, True
    if lower and lo < q_lo - 0.5 * (hi - q_lo) and hi > q_lo:
        lo, capped = q_lo, True
    return lo, hi, capped


def _spacing(px, height, margins, n):
    """A subplot spacing (fraction of the plot area) of about ``px`` pixels, for ``n`` rows or columns."""
    if n < 2:
        return 0.0
    return min(px / max(1.0, height - margins), 0.8 / (n - 1))


def _legend_above(fig, labels, width=1300):
    """Put the legend in rows above the plot area (and its subplot titles), with room made for it."""
    rows = 1
    used = 0.0
    for label in labels:
        w = 40 + 6.5 * len(label)
        if used + w > width and used:
            rows, used = rows + 1, 0.0
        used += w
    top = 36 + 21 * rows
    bottom = fig.layout.margin.b if fig.layout.margin.b is not None else 40
    plot = max(100.0, fig.layout.height - top - bottom)
    fig.update_layout(margin=dict(t=top), legend=dict(orientation="h", x=0.0, xanchor="left", y=1 + 30 / plot,
                                                      yanchor="bottom", font=dict(size=11)))


def _line(index, *, x=None, y=None, **line):
    """A vertical (``x``) or horizontal (``y``) line across subplot ``index`` (1-based, row-major), as a shape."""
    suffix = "" if index == 1 else str(index)
    if x is not None:
        return dict(type="line", x0=x, x1=x, xref=f"x{suffix}", y0=0, y1=1, yref=f"y{suffix} domain", line=line)
    return dict(type="line", y0=y, y1=y, yref=f"y{suffix}", x0=0, x1=1, xref=f"x{suffix} domain", line=line)


def _band(index, x0, x1, color, opacity):
    """A vertical band across subplot ``index``, below the data."""
    suffix = "" if index == 1 else str(index)
    return dict(type="rect", x0=x0, x1=x1, xref=f"x{suffix}", y0=0, y1=1, yref=f"y{suffix} domain", fillcolor=color,
                opacity=opacity, line=dict(width=0), layer="below")

def settings_drawn(plan):
    """How many settings the figures draw (the first ones)."""
    return min(plan.n_settings, MAX_SETTINGS_DRAWN)


# ----------------------------------------------------------------------------------------------------
# figures


def outcome_figure(ds, campaign, plan, outcome):
    """Stacked bars: the share of every outcome, per setting (plotly Figure)."""
    settings = list(range(settings_drawn(plan)))
    labels = [setting_label(campaign, s) for s in settings] if plan.n_settings > 1 else ["all runs"]
    fig = go.Figure()
    for key, (text, color) in OUTCOMES.items():
        counts = [int(np.sum((outcome == key) & (ds["setting"].values == s))) for s in settings]
        runs = [int(np.sum(ds["setting"].values == s)) for s in settings]
        if not any(counts):
            continue
        fig.add_trace(go.Bar(y=labels, x=[100.0 * c / max(1, r) for c, r in zip(counts, runs)], orientation="h",
                             name=text, marker_color=color, customdata=np.array(counts),
                             hovertemplate="%{x:.1f} % (%{customdata} runs)<extra>" + html.escape(text) + "</extra>"))
    fig.update_layout(template=PLOTLY_TEMPLATE, barmode="stack", height=120 + 40 * len(settings),
                      margin=dict(l=10, r=10, b=45), xaxis=dict(title="share of the runs [%]", range=[0, 100]),
                      yaxis=dict(automargin=True, autorange="reversed"))
    _legend_above(fig, [t.name for t in fig.data])
    return fig


def _ecdf_points(values, max_points):
    """(x, y) of the ECDF of the finite ``values``: at most ``max_points`` points, exact steps there."""
    v = np.sort(values[np.isfinite(values)])
    if not v.size:
        return v, v
    idx = np.unique(np.concatenate([np.arange(0, v.size, max(1, math.ceil(v.size / max_points))), [v.size - 1]]))
    return v[idx], (idx + 1) / v.size


def distributions_figure(ds, campaign, plan):
    """ECDFs of :data:`DISTRIBUTIONS`, one curve per setting (plotly Figure) and the largest curve's points."""
    panels = [(n, label) for n, label in DISTRIBUTIONS if n == "corner_E_max_worst" or n in ds]
    cols = 3
    rows = math.ceil(len(panels) / cols)
    height = 300 * rows + 60
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=[label for _, label in panels],
                        horizontal_spacing=0.06, vertical_spacing=_spacing(75, height, 100, rows))
    settings = list(range(settings_drawn(plan)))
    per_curve = min(MAX_ECDF_POINTS, ECDF_POINTS_PER_PANEL // len(settings))
    limits = _base_limits(campaign)
    largest, thinned, shapes, cut = 0, False, [], False
    for k, (name, label) in enumerate(panels):
        r, c = divmod(k, cols)
        values = analysis.metric(ds, name)
        for s in settings:
            select = ds["setting"].values == s
            x, y = _ecdf_points(values[select], per_curve)
            largest = max(largest, x.size)
            thinned = thinned or x.size < np.isfinite(values[select]).sum()
            text = setting_label(campaign, s) if plan.n_settings > 1 else "all runs"
            fig.add_trace(go.Scatter(x=np.asarray(x, np.float32), y=np.asarray(y, np.float32), mode="lines",
                                     line=dict(shape="hv", width=1.6, color=SETTING_COLORS[s % len(SETTING_COLORS)]),
                                     name=text, legendgroup=f"s{s}", showlegend=k == 0 and plan.n_settings > 1,
                                     hovertemplate=f"{html.escape(text)}<br>{html.escape(label)}: %{{x:.4g}}<br>"
                                                   f"fraction <= x: %{{y:.3f}}<br>({int(np.isfinite(values[select]).sum())} "
                                                   f"of {int(select.sum())} runs gave a value)<extra></extra>"),
                          row=r + 1, col=c + 1)
        if name == "corner_E_max_worst":
            shapes.append(_line(k + 1, x=THRESHOLD_M, color="#d62728", width=1, dash="dot"))
        axis = name[4] if name.startswith("tau_") else None
        if axis is not None and limits is not None:
            limit = limits["uqr".index(axis)]
            if math.isfinite(limit):
                shapes.append(_line(k + 1, x=limit, color="#555555", width=1, dash="dot"))
        lo, hi, capped = view_range(values[ds["setting"].values < len(settings)])
        if capped:
            cut = True
            pad = 0.03 * ((hi - lo) or 1.0)
            fig.update_xaxes(range=[lo - pad, hi + pad], row=r + 1, col=c + 1)
        fig.update_yaxes(title_text="fraction <= x" if c == 0 else None, range=[0, 1.02], row=r + 1, col=c + 1)
    fig.update_layout(template=PLOTLY_TEMPLATE, height=height, margin=dict(l=60, r=10, t=40, b=40), shapes=shapes)
    fig.update_annotations(font_size=12)
    if plan.n_settings > 1:
        _legend_above(fig, [t.name for t in fig.data if t.showlegend])
    return fig, largest, thinned, cut


def _base_limits(campaign):
    """The base scenario's input limits, unless the campaign varies them."""
    keys = [d.key for d in campaign.vary] + [k for k, _ in campaign.grid] + [k for k, _ in campaign.compare]
    if any(k.startswith("limits.tau_max") for k in keys):
        return None
    return campaign.base_scenario().limits.tau_max


def _parameters(ds, campaign, plan):
    """[(coordinate name, p-value or None)] of the varied parameters, failure drivers first."""
    names = list(plan.dimension_names) + [k for k, _ in campaign.grid if k in ds.coords]
    ranked = {d["parameter"]: d["p_value"] for d in analysis.failure_drivers(ds, plan, top=len(names) or 1)}
    order = sorted(names, key=lambda n: (n not in ranked, ranked.get(n, 0.0), names.index(n)))
    return [(n, ranked.get(n)) for n in order], bool(ranked)


def _axis_values(values):
    """Numeric x values of a coordinate; text values become positions 0, 1, ... (with their tick texts)."""
    if values.dtype.kind == "f":
        return values.astype(float), None
    categories = list(dict.fromkeys(str(v) for v in values))
    return np.array([categories.index(str(v)) for v in values], dtype=float), categories


def _driver_hover(custom, select, name, metric_label):
    """A scatter panel's hover for the runs ``select``: its lines and its customdata.

    ``custom`` maps what the hover shows beside x (``run``, ``setting``,
    ``ended at``, ``value``: the metric of a run drawn above the axis) to
    its values for every run drawn; the metric is y when neither of the last
    two is given.
    """
    names = list(custom)
    hover = [f"{html.escape(name)} = %{{x:.4g}}"]
    for j, column in enumerate(names):
        ref = f"%{{customdata[{j}]}}" if len(names) > 1 else "%{customdata}"
        hover.append({"run": f"run {ref}", "setting": f"setting {ref}",
                      "ended at": f"ended at {ref[:-1]}:.4g}} s",
                      "value": f"{html.escape(metric_label)} = {ref[:-1]}:.4g}}"}[column])
    if "ended at" not in custom and "value" not in custom:
        hover.append(f"{html.escape(metric_label)} = %{{y:.4g}}")
    data = np.column_stack([custom[n][select] for n in names]) if len(names) > 1 else \
        custom["run"][select].astype(np.int32)
    return hover, data


def drivers_figure(ds, campaign, plan, outcome, metric_name, metric_label, metric_values):
    """Each varied parameter against the main metric, runs coloured by outcome (plotly Figure).

    Returns
    -------
    (Figure or None, int, int, int, bool, int)
        The figure, the runs drawn, the panels, the parameters, whether the
        panels are ranked by failure drivers, and the runs drawn above the axis.
    """
    params, ranked = _parameters(ds, campaign, plan)
    if not params:
        return None, 0, 0, 0, False, 0
    shown = params[:MAX_DRIVER_PANELS]
    idx = sample_runs(ds, outcome, MAX_SCATTER_RUNS)
    y = metric_values[idx]
    lo, hi, _ = view_range(y, lower=False)
    if metric_name == "corner_E_max_worst":
        lo, hi = min(lo, THRESHOLD_M), max(hi, THRESHOLD_M)
    span = (hi - lo) or max(abs(hi), 1.0)
    top = hi + 0.12 * span  # runs without a value, or above the axis, are drawn on this line
    inside = np.isfinite(y) & (y <= hi)
    y_drawn = np.where(inside, y, top).astype(np.float32)
    cols = 4 if len(shown) > 6 else min(3, len(shown))
    rows = math.ceil(len(shown) / cols)
    titles = [f"{name}" + (f" (p = {p:.2g})" if p is not None else "") for name, p in shown]
    height = 250 * rows + 60
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=titles, horizontal_spacing=0.05,
                        vertical_spacing=_spacing(55, height, 100, rows))
    o = outcome[idx]
    columns = {"run": ds["run"].values[idx].astype(np.float32)}  # what the hover shows beside x and y
    if plan.n_settings > 1:
        columns["setting"] = ds["setting"].values[idx].astype(np.float32)
    event_time = ds["event_time"].values[idx].astype(np.float32)
    value = y.astype(np.float32)
    shapes = []
    for k, (name, _) in enumerate(shown):
        r, c = divmod(k, cols)
        x, categories = _axis_values(ds.coords[name].values[idx])
        if categories is not None:  # a little spread, so that runs of one value do not hide each other
            x = x + np.random.default_rng(SAMPLE_SEED).uniform(-0.25, 0.25, x.size)
        for key, (text, color) in OUTCOMES.items():
            select = o == key
            if not select.any():
                continue
            custom = dict(columns)
            if key == "ended":
                custom["ended at"] = event_time
            elif not np.all(inside[select]):  # some are drawn above the axis: the hover gives their value
                custom["value"] = value
            hover, data = _driver_hover(custom, select, name, metric_label)
            fig.add_trace(go.Scattergl(
                x=x[select].astype(np.float32), y=y_drawn[select], mode="markers", name=text, legendgroup=key,
                showlegend=k == 0, marker=dict(color=color, size=5, opacity=0.65), customdata=data,
                hovertemplate="<br>".join(hover) + f"<extra>{html.escape(text)}</extra>"), row=r + 1, col=c + 1)
        if categories is not None:
            fig.update_xaxes(tickvals=list(range(len(categories))), ticktext=categories, row=r + 1, col=c + 1)
        if metric_name == "corner_E_max_worst":
            shapes.append(_line(k + 1, y=THRESHOLD_M, color="#d62728", width=1, dash="dot"))
        shapes.append(_line(k + 1, y=hi + 0.06 * span, color="#bbbbbb", width=1))
        fig.update_yaxes(range=[lo - 0.04 * span, top + 0.05 * span], title_text=metric_label if c == 0 else None,
                         title_font=dict(size=10), row=r + 1, col=c + 1)
    fig.update_layout(template=PLOTLY_TEMPLATE, height=height, margin=dict(l=60, r=10, b=40), shapes=shapes)
    fig.update_annotations(font_size=11)
    _legend_above(fig, [t.name for t in fig.data if t.showlegend])
    fig.update_layout(legend=dict(itemsizing="constant"))
    return fig, len(idx), len(shown), len(params), ranked, int(np.sum(np.isfinite(y) & ~inside))


def paired_figure(p, campaign, s):
    """Histograms of the paired differences setting ``s`` - setting 0 (plotly Figure)."""
    names = [n for n in p if p[n]["pairs"]]
    cols = 4
    rows = max(1, math.ceil(len(names) / cols))
    height = 230 * rows + 40
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=names, horizontal_spacing=0.06,
                        vertical_spacing=_spacing(60, height, 70, rows))
    shapes = []
    for k, name in enumerate(names):
        r, c = divmod(k, cols)
        d = np.asarray(p[name]["differences"], dtype=float)
        lo, hi = np.quantile(d, [HISTOGRAM_TAIL, 1 - HISTOGRAM_TAIL])
        if not hi > lo:
            lo, hi = float(d.min()) - 0.5, float(d.max()) + 0.5
        counts, edges = np.histogram(np.clip(d, lo, hi), bins=HISTOGRAM_BINS, range=(lo, hi))
        centres = 0.5 * (edges[1:] + edges[:-1])
        fig.add_trace(go.Bar(x=centres.astype(np.float32), y=counts.astype(np.int32), width=float(edges[1] - edges[0]),
                             marker_color="#1f77b4", opacity=0.85, name="pairs", showlegend=False,
                             hovertemplate="%{x:.3g}: %{y} pairs<extra></extra>"), row=r + 1, col=c + 1)
        shapes.append(_line(k + 1, x=0.0, color="black", width=1))
        m_lo, m_hi = p[name]["median_interval"]
        if math.isfinite(m_lo) and math.isfinite(m_hi):
            shapes.append(_band(k + 1, m_lo, m_hi, "#ff7f0e", 0.3))
        shapes.append(_line(k + 1, x=p[name]["median"], color="#ff7f0e", width=1.5))
    fig.update_layout(template=PLOTLY_TEMPLATE, height=height, margin=dict(l=50, r=10, t=40, b=30), bargap=0.0,
                      shapes=shapes)
    fig.update_annotations(font_size=11)
    return fig


def paired_scatter_figure(ds, campaign, s, metric_label, metric_values):
    """The paired difference of the main metric (setting ``s`` - setting 0) against its value under setting 0,
    condition by condition (plotly Figure); the conditions drawn, those of the sample without a value under
    one setting, the conditions run under both, and whether the axes end at quantiles."""
    setting, condition = ds["setting"].values, ds["condition"].values
    ia = {c: i for i, (c, x) in enumerate(zip(condition, setting)) if x == s}
    ib = {c: i for i, (c, x) in enumerate(zip(condition, setting)) if x == 0}
    common = np.array(sorted(set(ia) & set(ib)), dtype=np.int64)
    total = int(common.size)
    if common.size > MAX_PAIRED_POINTS:
        common = np.sort(np.random.default_rng(SAMPLE_SEED).permutation(common)[:MAX_PAIRED_POINTS])
    a = np.array([metric_values[ia[c]] for c in common], dtype=float)
    b = np.array([metric_values[ib[c]] for c in common], dtype=float)
    both = np.isfinite(a) & np.isfinite(b)
    d = a - b
    first, second = (setting_label(campaign, i) for i in (s, 0))
    fig = go.Figure()
    fig.add_trace(go.Scattergl(x=b[both].astype(np.float32), y=d[both].astype(np.float32), mode="markers",
                               marker=dict(size=5, color=np.where(d[both] < 0, "#2ca02c", "#d62728").tolist(),
                                           opacity=0.6), name="conditions",
                               customdata=common[both].astype(np.int32),
                               hovertemplate="condition %{customdata}<br>" + html.escape(second) + ": %{x:.4g}<br>"
                                             "difference: %{y:.4g}<extra></extra>"))
    x_lo, x_hi, x_cut = view_range(b[both])
    y_lo, y_hi, y_cut = view_range(d[both])
    y_lo, y_hi = min(y_lo, 0.0), max(y_hi, 0.0)
    pad_x, pad_y = 0.03 * ((x_hi - x_lo) or 1.0), 0.05 * ((y_hi - y_lo) or 1.0)
    fig.update_layout(template=PLOTLY_TEMPLATE, height=480, margin=dict(l=80, r=10, t=20, b=50), showlegend=False,
                      xaxis=dict(title=f"{metric_label}: {second}", range=[x_lo - pad_x, x_hi + pad_x]),
                      yaxis=dict(title=f"({first}) - ({second})", range=[y_lo - pad_y, y_hi + pad_y],
                                 zeroline=True, zerolinecolor="black", zerolinewidth=1))
    return fig, int(both.sum()), int((~both).sum()), total, x_cut or y_cut


def sobol_figure(indices):
    """Bars of the first-order and total Sobol indices with their 95 % intervals, one panel per metric."""
    names = list(indices)
    cols = 2 if len(names) > 1 else 1
    rows = math.ceil(len(names) / cols)
    height = 300 * rows + 40
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=names, horizontal_spacing=0.08,
                        vertical_spacing=_spacing(130, height, 100, rows))
    for k, name in enumerate(names):
        r, c = divmod(k, cols)
        v = indices[name]
        params = sorted(v["ST"], key=lambda q: -v["ST"][q])
        for which, color in (("S1", "#1f77b4"), ("ST", "#ff7f0e")):
            fig.add_trace(go.Bar(x=params, y=[v[which][q] for q in params], name="first order S1" if which == "S1"
                                 else "total ST", marker_color=color, legendgroup=which, showlegend=k == 0,
                                 error_y=dict(type="data", array=[v[f"{which}_conf"][q] for q in params],
                                              thickness=1, width=2),
                                 hovertemplate="%{x}: %{y:.3f}<extra>" + which + "</extra>"), row=r + 1, col=c + 1)
        fig.update_xaxes(tickangle=-35, tickfont=dict(size=9), row=r + 1, col=c + 1)
        ends = [v[w][q] + sign * v[f"{w}_conf"][q] for w in ("S1", "ST") for q in params for sign in (-1, 1)]
        fig.update_yaxes(range=[max(SOBOL_AXIS[0], min(0.0, *ends)), min(SOBOL_AXIS[1], max(0.05, *ends))],
                         row=r + 1, col=c + 1)
    fig.update_layout(template=PLOTLY_TEMPLATE, barmode="group", height=height, margin=dict(l=50, r=10, b=100))
    fig.update_annotations(font_size=12)
    _legend_above(fig, ["first order S1", "total ST"])
    return fig


def success_map_figure(ds, campaign, plan):
    """Fraction completed and largest corner error over the first two grid keys, per setting (plotly Figure)."""
    (x, x_values), (y, y_values) = campaign.grid[:2]
    order = [[campaign_design.coordinate(v) for v in values] for values in (x_values, y_values)]
    settings = list(range(settings_drawn(plan)))
    titles = []
    for s in settings:
        label = setting_label(campaign, s) if plan.n_settings > 1 else ""
        titles += [f"fraction completed {label}".strip(), f"largest corner error b-f [m] {label}".strip()]
    height = 420 * len(settings) + 40
    fig = make_subplots(rows=len(settings), cols=2, subplot_titles=titles, horizontal_spacing=0.14,
                        vertical_spacing=_spacing(110, height, 100, len(settings)))
    for k, s in enumerate(settings):
        sub = ds.isel(run=np.flatnonzero(ds["setting"].values == s))
        for c, (value, scale, bounds) in enumerate((("completed", "RdYlGn", (0.0, 1.0)),
                                                    ("corner_E_max_worst", "Viridis", (None, None)))):
            xs, ys, table = analysis.success_map(sub, x, y, value, *order)
            ticks = [[tick_label(v) for v in vals] for vals in (xs, ys)]
            bar_y = 1.0 - (k + 0.5) / len(settings)
            fig.add_trace(go.Heatmap(z=table.astype(np.float32), x=ticks[0], y=ticks[1], colorscale=scale, zmin=bounds[0], zmax=bounds[1],
                                     texttemplate="%{z:.2g}", textfont=dict(size=9), hoverongaps=False,
                                     colorbar=dict(len=0.9 / len(settings), y=bar_y, x=0.43 if c == 0 else 1.0,
                                                   thickness=12),
                                     hovertemplate=f"{html.escape(x)} = %{{x}}<br>{html.escape(y)} = %{{y}}<br>"
                                                   "%{z:.3g}<extra></extra>"), row=k + 1, col=c + 1)
            fig.update_xaxes(title_text=x, type="category", row=k + 1, col=c + 1)
            fig.update_yaxes(title_text=y, type="category", row=k + 1, col=c + 1)
    fig.update_layout(template=PLOTLY_TEMPLATE, height=height, margin=dict(l=90, r=10, t=40, b=60))
    fig.update_annotations(font_size=12)
    return fig


