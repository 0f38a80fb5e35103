"""``DIR/report.html`` of a campaign: one self-contained interactive page (plotly, embedded).

``auvsim campaign FILE --out DIR --html`` writes it beside ``report.md``
(:mod:`.report`); it answers the same questions with the same analysis
(:mod:`.analysis`), as plots one can hover, zoom and filter.  From the top:

- what was run (design, runs, conditions and settings, base scenario, varied
  keys, wall time) and the page's own size and what it shows of the runs;
- the outcome: per setting (and over all runs when there are several) the
  fraction of runs that complete and that complete with E <= 2 m at every
  right-angle corner (b-f), with their 95 % bootstrap intervals, the events,
  quantiles of the largest corner error, and E per corner;
- distributions: ECDFs of the largest corner error, E after 100 s, the peak
  commanded inputs and the largest pitch, one curve per setting;
- failure drivers: every varied parameter against the main metric, each run
  coloured by its outcome; the panels are ordered by the Mann-Whitney p-value
  of the parameter's draws between the runs that end early and those that
  complete (:func:`.analysis.failure_drivers`);
- with ``[compare]``: the paired differences of every setting against the
  first (:func:`.analysis.paired`: table and histograms), and the difference
  of the main metric against its value under the first, condition by condition;
- with ``design = "saltelli"``: the Sobol indices (:func:`.analysis.sobol_indices`);
- with a ``[grid]`` of two keys or more: the success map over the first two;
- the worst runs (their scenario files are ``DIR/worst/run-N.toml``), the
  campaign file and the base scenario as TOML.

**Main metric.** The largest E over the right-angle corners b-f
(``corner_E_max_worst``), the quantity of the paper's claim of E within 2 m
at those corners (its Section 5; :data:`.analysis.RIGHT_ANGLE_CORNERS`); in a
campaign whose runs reach no such corner (a short ``t_final``, a reference
without corners) the largest E after 100 s, or else the largest E.  The
page says which.

**Size.** plotly.js (about 4.8 MB) is embedded once.  Whatever the number of
runs, an ECDF panel has at most :data:`ECDF_POINTS_PER_PANEL` points and a
curve at most :data:`MAX_ECDF_POINTS` (evenly spaced ranks of the sorted
values, so its steps stay exact there), a scatter panel shows at most
:data:`MAX_SCATTER_RUNS` runs (the conditions with a run that ended early or
raised first, then a seeded random sample of the others; all settings of a
condition together) and a paired scatter at most :data:`MAX_PAIRED_POINTS`
conditions, at most :data:`MAX_DRIVER_PANELS` parameters get a panel,
histograms are binned before they are drawn, and figures draw at most
:data:`MAX_SETTINGS_DRAWN` settings.  The page therefore stays under
:data:`auvsim.outputs.report_page.PAGE_LIMIT_BYTES` for any number of runs (what
still grows are the tables, one row per setting, and the campaign file's
text), and states its size and what it left out.
"""

from __future__ import annotations

import html
import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import files
from ..outputs import report_page
from ..outputs.report_page import TEMPLATE, ReportError
from . import analysis
from . import design as campaign_design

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
#: The paper's claim: E within this many metres at the right-angle corners (analysis.robustness's threshold).
THRESHOLD_M = 2.0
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
#: Outcome of a run: key -> (legend text, colour).
OUTCOMES = {
    "within": (f"completes, E <= {THRESHOLD_M:g} m at b-f", "#2ca02c"),
    "above": (f"completes, E > {THRESHOLD_M:g} m at a corner", "#ff7f0e"),
    "unreached": ("completes, corners b-f not all reached", "#1f77b4"),
    "ended": ("ended early (an event)", "#d62728"),
    "raised": ("raised an error", "#7f7f7f"),
}
EXTRA_STYLE = (".caption { font-size: 13px; margin: 10px 0 2px; color: #333; }"
               " #campaign-toml, #base-toml { max-height: 520px; overflow: auto; }")
SETTING_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")

# ----------------------------------------------------------------------------------------------------
# what the page shows


@dataclass(frozen=True)
class Shown:
    """What the page drew of the campaign's runs (stated on the page).

    Attributes
    ----------
    runs : int
        Runs in the campaign.
    ecdf_points : int
        The largest number of points of an ECDF curve.
    ecdf_thinned : bool
        Whether a curve has fewer points than values.
    scatter_runs : int
        Runs drawn in each scatter panel.
    panels, parameters : int
        Parameters with a scatter panel, and varied parameters in all.
    settings_drawn, settings : int
        Settings drawn in the figures, and in all.
    main_metric : str
        The metric of the scatter panels and the paired scatter.
    """

    runs: int
    ecdf_points: int
    ecdf_thinned: bool
    scatter_runs: int
    panels: int
    parameters: int
    settings_drawn: int
    settings: int
    main_metric: str

    def sentences(self):
        out = []
        out.append("Distributions: " + (f"the values of the runs at evenly spaced ranks, at most {MAX_ECDF_POINTS:,} "
                                        f"points per curve (here {self.ecdf_points:,})." if self.ecdf_thinned else
                                        "every value of every run."))
        if self.parameters:
            out.append(f"Scatter panels: {self.panels} of {self.parameters} varied parameters, "
                       + (f"all {self.runs:,} runs." if self.scatter_runs >= self.runs else
                          f"{self.scatter_runs:,} of {self.runs:,} runs (the conditions with a run that ended "
                          f"early or raised first, then a random sample of the others, seed {SAMPLE_SEED}; all "
                          "settings of a condition together)."))
        if self.settings_drawn < self.settings:
            out.append(f"Figures draw the first {self.settings_drawn} of {self.settings} settings; the tables list all.")
        return out


def main_metric(ds):
    """(name, label, values per run) of the page's main metric (see the module's docstring)."""
    for name, label in (("corner_E_max_worst", "largest corner error b-f [m]"),
                        ("E_max_after_100s", "largest E after 100 s [m]"), ("E_max", "largest E [m]")):
        if name == "corner_E_max_worst" or name in ds:
            values = analysis.metric(ds, name)
            if np.isfinite(values).any():
                return name, label, values
    return "E_max", "largest E [m]", analysis.metric(ds, "E_max")


def outcome_of_runs(ds, threshold=THRESHOLD_M):
    """The outcome (a key of :data:`OUTCOMES`) of every run, as an array of str.

    ``within`` and ``above`` split the completed runs as
    :func:`.analysis.robustness` does (largest E over b-f against ``threshold``).
    """
    completed = ds["completed"].values.astype(bool)
    ok = np.array([s == "ok" for s in ds["status"].values])
    worst = analysis.worst_corner_error(ds)
    with np.errstate(invalid="ignore"):
        out = np.where(worst <= threshold, "within", np.where(worst > threshold, "above", "unreached"))
    out = np.where(completed, out, "ended")
    return np.where(ok, out, "raised").astype(object)


def _sample_runs(ds, outcome, limit, seed=SAMPLE_SEED):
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


def _report():
    """:mod:`.report` (imported when a page is built: it brings matplotlib, which ``auvsim --help`` need not load)."""
    from . import report  # noqa: PLC0415

    return report


def setting_label(campaign, s):
    return _report().setting_label(campaign, s)


def _settings_drawn(plan):
    return min(plan.n_settings, MAX_SETTINGS_DRAWN)


# ----------------------------------------------------------------------------------------------------
# figures


def outcome_figure(ds, campaign, plan, outcome):
    """Stacked bars: the share of every outcome, per setting (plotly Figure)."""
    import plotly.graph_objects as go  # noqa: PLC0415

    settings = list(range(_settings_drawn(plan)))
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
    fig.update_layout(template=TEMPLATE, barmode="stack", height=120 + 40 * len(settings),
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
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

    panels = [(n, label) for n, label in DISTRIBUTIONS if n == "corner_E_max_worst" or n in ds]
    cols = 3
    rows = math.ceil(len(panels) / cols)
    height = 300 * rows + 60
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=[label for _, label in panels],
                        horizontal_spacing=0.06, vertical_spacing=_spacing(75, height, 100, rows))
    settings = list(range(_settings_drawn(plan)))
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
    fig.update_layout(template=TEMPLATE, height=height, margin=dict(l=60, r=10, t=40, b=40), shapes=shapes)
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


def drivers_figure(ds, campaign, plan, outcome, metric_name, metric_label, metric_values):
    """Each varied parameter against the main metric, runs coloured by outcome (plotly Figure).

    Returns
    -------
    (Figure or None, int, int, int, bool, int)
        The figure, the runs drawn, the panels, the parameters, whether the
        panels are ranked by failure drivers, and the runs drawn above the axis.
    """
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

    params, ranked = _parameters(ds, campaign, plan)
    if not params:
        return None, 0, 0, 0, False, 0
    shown = params[:MAX_DRIVER_PANELS]
    idx = _sample_runs(ds, outcome, MAX_SCATTER_RUNS)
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
    fig.update_layout(template=TEMPLATE, height=height, margin=dict(l=60, r=10, b=40), shapes=shapes)
    fig.update_annotations(font_size=11)
    _legend_above(fig, [t.name for t in fig.data if t.showlegend])
    fig.update_layout(legend=dict(itemsizing="constant"))
    return fig, len(idx), len(shown), len(params), ranked, int(np.sum(np.isfinite(y) & ~inside))


def paired_figure(p, campaign, s):
    """Histograms of the paired differences setting ``s`` - setting 0 (plotly Figure)."""
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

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
    fig.update_layout(template=TEMPLATE, height=height, margin=dict(l=50, r=10, t=40, b=30), bargap=0.0,
                      shapes=shapes)
    fig.update_annotations(font_size=11)
    return fig


def paired_scatter_figure(ds, campaign, s, metric_label, metric_values):
    """The paired difference of the main metric (setting ``s`` - setting 0) against its value under setting 0,
    condition by condition (plotly Figure); the conditions drawn, those of the sample without a value under
    one setting, the conditions run under both, and whether the axes end at quantiles."""
    import plotly.graph_objects as go  # noqa: PLC0415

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
    fig.update_layout(template=TEMPLATE, height=480, margin=dict(l=80, r=10, t=20, b=50), showlegend=False,
                      xaxis=dict(title=f"{metric_label}: {second}", range=[x_lo - pad_x, x_hi + pad_x]),
                      yaxis=dict(title=f"({first}) - ({second})", range=[y_lo - pad_y, y_hi + pad_y],
                                 zeroline=True, zerolinecolor="black", zerolinewidth=1))
    return fig, int(both.sum()), int((~both).sum()), total, x_cut or y_cut


def sobol_figure(indices):
    """Bars of the first-order and total Sobol indices with their 95 % intervals, one panel per metric."""
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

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
    fig.update_layout(template=TEMPLATE, barmode="group", height=height, margin=dict(l=50, r=10, b=100))
    fig.update_annotations(font_size=12)
    _legend_above(fig, ["first order S1", "total ST"])
    return fig


def success_map_figure(ds, campaign, plan):
    """Fraction completed and largest corner error over the first two grid keys, per setting (plotly Figure)."""
    import plotly.graph_objects as go  # noqa: PLC0415
    from plotly.subplots import make_subplots  # noqa: PLC0415

    (x, x_values), (y, y_values) = campaign.grid[:2]
    order = [[campaign_design.coordinate(v) for v in values] for values in (x_values, y_values)]
    settings = list(range(_settings_drawn(plan)))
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
            ticks = [[_report().tick_label(v) for v in vals] for vals in (xs, ys)]
            bar_y = 1.0 - (k + 0.5) / len(settings)
            fig.add_trace(go.Heatmap(z=table.astype(np.float32), x=ticks[0], y=ticks[1], colorscale=scale, zmin=bounds[0], zmax=bounds[1],
                                     texttemplate="%{z:.2g}", textfont=dict(size=9), hoverongaps=False,
                                     colorbar=dict(len=0.9 / len(settings), y=bar_y, x=0.43 if c == 0 else 1.0,
                                                   thickness=12),
                                     hovertemplate=f"{html.escape(x)} = %{{x}}<br>{html.escape(y)} = %{{y}}<br>"
                                                   "%{z:.3g}<extra></extra>"), row=k + 1, col=c + 1)
            fig.update_xaxes(title_text=x, type="category", row=k + 1, col=c + 1)
            fig.update_yaxes(title_text=y, type="category", row=k + 1, col=c + 1)
    fig.update_layout(template=TEMPLATE, height=height, margin=dict(l=90, r=10, t=40, b=60))
    fig.update_annotations(font_size=12)
    return fig


# ----------------------------------------------------------------------------------------------------
# tables and text


def _percent(value, interval):
    return f"{100 * value:.1f} % {_report().format_interval([100 * x for x in interval])}"


def outcome_table(ds, campaign, plan, rob_all):
    """HTML table: per setting (and over all runs), the outcome with its 95 % intervals (analysis.robustness;
    ``rob_all`` is that of all runs)."""
    rows = []
    groups = [(s, np.flatnonzero(ds["setting"].values == s)) for s in range(plan.n_settings)] \
        if plan.n_settings > 1 else []
    groups.append((None, None))
    for s, select in groups:
        rob = rob_all if select is None else analysis.robustness(ds.isel(run=select))
        events = ", ".join(f"{k}: {v}" for k, v in rob["events"].items()) or "none"
        q = rob["worst_corner"]
        worst = (f"{q['q50']:.3f} m [{q['q05']:.3f}, {q['q95']:.3f}]" if q else "-")
        label = "all runs" if s is None else setting_label(campaign, s)
        rows.append(f"<tr><th>{html.escape(label)}</th><td>{rob['runs']:,}</td>"
                    f"<td>{html.escape(_percent(rob['completed'], rob['completed_interval']))}</td>"
                    f"<td>{html.escape(_percent(rob['within'], rob['within_interval']))}</td>"
                    f"<td>{html.escape(events)}</td><td>{rob['errors']}</td><td>{html.escape(worst)}</td></tr>")
    head = ("<tr><th>setting</th><th>runs</th><th>completed [95 % interval]</th>"
            f"<th>completed with E &lt;= {THRESHOLD_M:g} m at every right-angle corner (b-f) [95 % interval]</th>"
            "<th>ended early by</th><th>raised</th><th>largest corner error b-f of the completed runs: median "
            "[5 %, 95 %]</th></tr>")
    return f"<table id='outcome'><thead>{head}</thead><tbody>{''.join(rows)}</tbody></table>"


def corner_table(rob):
    """HTML table: E per corner over all runs."""
    fmt = _report().format_number
    body = "".join(f"<tr><th>{html.escape(c)}</th><td>{v['reached']:,}</td><td>{fmt(v['median'])}</td>"
                   f"<td>{fmt(v['q95'])}</td><td>{fmt(v['max'])}</td></tr>" for c, v in rob["corners"].items())
    return ("<table id='corners'><thead><tr><th>corner</th><th>runs that reached it</th><th>median E [m]</th>"
            f"<th>95 % quantile [m]</th><th>max [m]</th></tr></thead><tbody>{body}</tbody></table>")


def paired_table(p, campaign, s):
    fmt, interval = _report().format_number, _report().format_interval
    first, second = (html.escape(setting_label(campaign, i)) for i in (s, 0))
    head = ("<tr><th>metric</th><th>pairs</th><th>median difference</th><th>95 % interval</th>"
            "<th>relative median</th><th>mean difference</th><th>95 % interval</th>"
            f"<th>smaller with {first}</th><th>smaller with {second}</th></tr>")
    body = "".join(
        f"<tr><th>{html.escape(name)}</th><td>{v['pairs']:,} (+{v['dropped']} dropped)</td><td>{fmt(v['median'])}</td>"
        f"<td>{interval(v['median_interval'])}</td><td>{fmt(100 * v['relative_median'])} %</td>"
        f"<td>{fmt(v['mean'])}</td><td>{interval(v['mean_interval'])}</td>"
        f"<td>{fmt(100 * v['a_better'])} %</td><td>{fmt(100 * v['b_better'])} %</td></tr>" for name, v in p.items())
    return (f"<p class='note'>Differences ({first}) - ({second}) per condition, over the conditions run under both "
            f"(negative: smaller with {first}; lower is better for every metric here). Intervals: 95 % percentile "
            f"bootstrap.</p><table class='paired'><thead>{head}</thead><tbody>{body}</tbody></table>")


def sobol_tables(indices):
    parts = []
    for name, v in indices.items():
        ranking = sorted(v["ST"], key=lambda k: -v["ST"][k])
        body = "".join(f"<tr><th>{html.escape(k)}</th><td>{v['S1'][k]:.3f} ± {v['S1_conf'][k]:.3f}</td>"
                       f"<td>{v['ST'][k]:.3f} ± {v['ST_conf'][k]:.3f}</td></tr>" for k in ranking)
        note = f" ({v['replaced']} runs without a value counted as the worst)" if v["replaced"] else ""
        parts.append(f"<h3>{html.escape(name)}{html.escape(note)}</h3><table><thead><tr><th>parameter</th>"
                     f"<th>first order S1</th><th>total ST</th></tr></thead><tbody>{body}</tbody></table>")
    return "<details><summary>the indices as tables</summary>" + "\n".join(parts) + "</details>"


def worst_table(rob, ds, campaign, plan):
    fmt = _report().format_number
    rows = []
    for w in rob["worst_runs"]:
        i = int(np.flatnonzero(ds["run"].values == w["run"])[0])
        setting = (f"<td>{html.escape(setting_label(campaign, int(ds['setting'].values[i])))}</td>"
                   if plan.n_settings > 1 else "")
        ended = f" at {w['event_time']:.4g} s" if math.isfinite(w["event_time"]) else ""
        values = _report().largest_departures(plan, w["run"])
        rows.append(f"<tr><th>{w['run']}</th>{setting}"
                    f"<td>{html.escape(w['outcome'] + ended)}</td><td>{fmt(w['worst_corner_E'])}</td>"
                    f"<td>{html.escape(values)}</td><td><code>auvsim run worst/run-{w['run']}.toml</code></td></tr>")
    return ("<table id='worst-runs'><thead><tr><th>run</th>" + ("<th>setting</th>" if plan.n_settings > 1 else "")
            + "<th>outcome</th>"
            "<th>largest corner E [m]</th><th>the varied values furthest in their distributions' tails</th>"
            f"<th>rerun (in this folder)</th></tr></thead><tbody>{''.join(rows)}</tbody></table>")


def campaign_toml(campaign):
    """The campaign file's text if it still holds what was run (its comments kept), else the campaign as TOML;
    and a sentence saying which."""
    import tomli_w  # noqa: PLC0415

    path = Path(campaign.source)
    try:
        text = path.read_text()
        if tomllib.loads(text) == campaign.raw:
            return text, f"The campaign file {path}, as run."
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        pass
    return tomli_w.dumps(_report().toml_ready(campaign.raw)), "The campaign as run (written from its table)."


def _wall_time(timings):
    if timings is None or "wall_time_s" not in timings:
        return ""
    w = np.asarray(timings["wall_time_s"].values, dtype=float)
    w = w[np.isfinite(w)]
    if not w.size:
        return ""
    return f"{np.sum(w) / 60:.3g} min over all runs (median {np.median(w):.3g} s, longest {np.max(w):.3g} s)"


# ----------------------------------------------------------------------------------------------------
# the page


def _div(fig, div_id):
    return report_page.figure_div(fig, div_id, fig.layout.height)


def _caption(text):
    return f"<p class='caption'>{html.escape(text)}</p>"



def build_html(ds, campaign, plan=None, timings=None):
    """The campaign's page as one HTML string, and what it shows (:class:`Shown`).

    Parameters
    ----------
    ds : xarray.Dataset
        The consolidated result of :func:`auvsim.campaign.run` (or :func:`auvsim.campaign.load_result`).
    campaign : Campaign
        The campaign it ran (:func:`auvsim.campaign.load`).
    plan : Plan, optional
        Its plan (default: :func:`auvsim.campaign.plan`).
    timings : xarray.Dataset, optional
        ``timings.nc`` of the folder (wall time per run), stated when given.

    Raises
    ------
    ReportError
        When the dataset holds another number of runs than the campaign plans.
    """
    import plotly  # noqa: PLC0415
    import plotly.offline  # noqa: PLC0415
    import tomli_w  # noqa: PLC0415

    plan = campaign_design.plan(campaign) if plan is None else plan
    if ds.sizes["run"] != len(plan.runs):
        raise ReportError(f"{campaign.source}: the dataset has {ds.sizes['run']} runs, the campaign plans "
                          f"{len(plan.runs)}; give the campaign file that made it")
    outcome = outcome_of_runs(ds)
    name, label, values = main_metric(ds)
    rob = analysis.robustness(ds)
    body_figures = []

    dist_fig, ecdf_points, thinned, cut = distributions_figure(ds, campaign, plan)
    drivers, scatter_runs, panels, parameters, ranked, above = drivers_figure(ds, campaign, plan, outcome, name, label,
                                                                             values)
    shown = Shown(ds.sizes["run"], ecdf_points, thinned, scatter_runs, panels, parameters, _settings_drawn(plan),
                  plan.n_settings, name)

    a = ds.attrs
    varied = list(plan.dimension_names)
    info = [("description", campaign.description),
            ("runs", f"{ds.sizes['run']:,}: {plan.n_conditions:,} conditions ({campaign.design} design, seed "
                     f"{campaign.seed}"
                     + (f", {campaign.samples:,} samples" if campaign.design != "grid" else "")
                     + (f", {campaign.replicates} replicates" if campaign.replicates > 1 else "")
                     + f") x {plan.n_settings} setting(s)"),
            ("base scenario", campaign.base_source),
            ("varied", f"{len(varied)} drawn parameters: " + ", ".join(varied) if varied else ""),
            ("grid", "; ".join(f"{k}: {len(v)} values" for k, v in campaign.grid)),
            ("compare", "; ".join(f"{k} = {', '.join(map(str, v))}" for k, v in campaign.compare)),
            ("kept", a.get("keep", campaign.keep)),
            ("wall time", _wall_time(timings)),
            ("main metric", label + ("" if name == "corner_E_max_worst" else
                                     " (no run reached every right-angle corner b-f)")),
            ("fingerprint", a.get("fingerprint", ""))]
    info_html = "<table class='kv'><tbody>" + "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in info if v) + \
        "</tbody></table>"

    body_figures += ["<h2 id='outcome-heading'>Outcome</h2>",
                     _div(outcome_figure(ds, campaign, plan, outcome), "outcomes"),
                     outcome_table(ds, campaign, plan, rob),
                     "<p class='note'>Intervals: 95 % percentile bootstrap over the runs (seeded). A run that ends "
                     "early counts as not within 2 m.</p>",
                     "<h3>E per corner (every run that reached the corner)</h3>", corner_table(rob),
                     "<h2>Distributions</h2>",
                     _caption("ECDFs: the fraction of the runs with a value at most x, among the runs that gave a "
                              f"value (a run that ended early has no corner value). Dotted: {THRESHOLD_M:g} m (the "
                              "paper's claim) and the base scenario's input limits."
                              + (f" Where a few values lie far out, the x axis ends at their {100 * VIEW_QUANTILE:g} "
                                 "% quantile (zoom out to see them)." if cut else "")),
                     _div(dist_fig, "distributions")]
    body_figures.append("<h2>Failure drivers</h2>")
    if drivers is not None:
        order = ("Panels by the p-value (in their titles) of a Mann-Whitney test of the parameter's draws between the "
                 "runs that end early and those that complete." if ranked else
                 "Panels in the design's order: the failure-driver test needs at least 3 runs that end early and 3 "
                 "that complete, over a drawn design.")
        settings_note = (" The runs of every setting are drawn together (the hover names the setting: "
                         + "; ".join(f"{s} = {setting_label(campaign, s)}" for s in range(min(plan.n_settings, 12)))
                         + ("; ..." if plan.n_settings > 12 else "") + "); the paired comparison below "
                         "sets them side by side.") if plan.n_settings > 1 else ""
        body_figures += [_caption(f"Each varied parameter against the {label}, every run coloured by its outcome."
                                  + f"{settings_note} {order} "
                                  "Runs without a value are drawn above the grey line"
                                  + (f", and so are the {above} runs beyond the axis, which ends at the "
                                     f"{100 * VIEW_QUANTILE:g} % quantile (hover: their value)" if above else "")
                                  + ". Drag to zoom, double-click to reset, click a legend entry to hide those runs."),
                         _div(drivers, "drivers")]
    else:
        body_figures.append("<p class='note'>No parameter is varied across conditions (only [compare] settings).</p>")

    if plan.n_settings > 1:
        body_figures.append("<h2>Paired comparison</h2>")
        for s in range(1, plan.n_settings):
            p = analysis.paired(ds, s, 0)
            body_figures.append(f"<h3>{html.escape(setting_label(campaign, s))} against "
                                f"{html.escape(setting_label(campaign, 0))}</h3>")
            body_figures.append(paired_table(p, campaign, s))
            if s < _settings_drawn(plan):
                first, second = (setting_label(campaign, i) for i in (s, 0))
                fig = paired_figure(p, campaign, s)
                body_figures += [_caption(f"Paired differences ({first}) - ({second}), condition by condition. "
                                          "Orange: the median and its 95 % interval; black: zero. The "
                                          f"{100 * HISTOGRAM_TAIL:g} % tails on each side are counted in the end "
                                          "bins."), _div(fig, f"paired-{s}")]
                fig, drawn, missing, total, cut = paired_scatter_figure(ds, campaign, s, label, values)
                sample = (f" of a random sample of {MAX_PAIRED_POINTS:,} of the {total:,} conditions"
                          if total > MAX_PAIRED_POINTS else "")
                body_figures += [_caption(f"The difference of the {label}, ({first}) - ({second}), against its "
                                          f"value under {second}, condition by condition ({drawn:,} conditions"
                                          f"{sample}; {missing:,} without a value under one of them are not drawn). "
                                          "Green, "
                                          f"below zero: smaller with {first}."
                                          + (f" The axes end at the {100 * VIEW_QUANTILE:g} % quantiles (zoom out "
                                             "to see the rest)." if cut else "")),
                                 _div(fig, f"paired-scatter-{s}")]
    if campaign.design == "saltelli":
        indices = analysis.sobol_indices(ds, plan, _report().SOBOL_METRICS)
        body_figures.append("<h2>Sensitivity (Sobol indices)</h2>")
        if indices:
            fig = sobol_figure(indices)
            body_figures += [_caption("First-order (S1) and total (ST) Sobol indices from SALib, with their 95 % "
                                      "intervals; parameters by total index. A run without a value counts as the "
                                      f"worst value of the metric. The axes show {SOBOL_AXIS[0]:g} to "
                                      f"{SOBOL_AXIS[1]:g} at most: a wider interval runs off the panel (then more "
                                      "samples are needed)."),
                             _div(fig, "sobol"), sobol_tables(indices)]
        else:
            body_figures.append("<p class='note'>No metric had a value in any run.</p>")
    cells = len(campaign.grid[0][1]) * len(campaign.grid[1][1]) if len(campaign.grid) >= 2 else 0
    if cells > MAX_MAP_CELLS:
        body_figures += ["<h2>Success map</h2>", f"<p class='note'>The first two grid keys have {cells:,} cells, more "
                         f"than the {MAX_MAP_CELLS:,} a map on this page draws: see report.md.</p>"]
    elif cells:
        fig = success_map_figure(ds, campaign, plan)
        (x, _), (y, _) = campaign.grid[:2]
        body_figures += ["<h2>Success map</h2>",
                         _caption(f"Over {x} and {y}: the fraction of the runs of each cell that complete, and their "
                                  "largest corner error b-f (mean over the runs of the cell)."),
                         _div(fig, "success-map")]

    toml_text, toml_note = campaign_toml(campaign)
    base_text = tomli_w.dumps(_report().toml_ready(campaign.base_raw))
    body_figures += ["<h2>Worst runs</h2>",
                     "<p class='note'>Runs that ended early first, then by the largest corner error; "
                     "<code>auvsim run worst/run-N.toml</code> in this folder reruns one (written with "
                     "report.md).</p>", worst_table(rob, ds, campaign, plan),
                     "<h2>Campaign</h2>", f"<p class='note'>{html.escape(toml_note)} "
                     "<code>auvsim campaign FILE --out DIR</code> reruns it (into the same folder: resumes).</p>",
                     f"<pre id='campaign-toml'>{html.escape(toml_text)}</pre>",
                     f"<details><summary>the base scenario ({html.escape(campaign.base_source)}) as TOML</summary>"
                     f"<pre id='base-toml'>{html.escape(base_text)}</pre></details>",
                     f"<p class='note'>Drawn with plotly.js {html.escape(plotly.offline.get_plotlyjs_version())}, "
                     "embedded in this page: it opens without a network.</p>"]
    title = f"auvsim campaign: {campaign.name}"
    body = [f"<h1>{html.escape(title)}</h1>", info_html,
            "<p class='note' id='shown'>" + html.escape(" ".join(shown.sentences())) + "</p>",
            "<p class='note' id='page-size'>__PAGE_SIZE__</p>", *body_figures]
    return report_page.page_html(title, body, "a page for a campaign of any number of runs",
                                 style=EXTRA_STYLE), shown


@dataclass(frozen=True)
class PageInfo:
    """What :func:`write_report` wrote: the path, its size in bytes and what it shows."""

    path: Path
    bytes: int
    shown: Shown


def write_report(ds, campaign, path, plan=None, timings=None):
    """Write the campaign's page to ``path``, atomically; return :class:`PageInfo`."""
    path = files.check_file(path)
    text, shown = build_html(ds, campaign, plan, timings)
    files.write_text_atomic(path, text)
    return PageInfo(path, path.stat().st_size, shown)


# ----------------------------------------------------------------------------------------------------
# command line


def add_campaign_arguments(campaign_parser):
    """``auvsim campaign --html``."""
    campaign_parser.add_argument("--html", action="store_true",
                                 help="also write report.html (interactive, self-contained: outcome, distributions, "
                                      "failure drivers, paired differences, Sobol indices, worst runs)")


def write_for_campaign(ds, campaign, args, folder):
    """Write ``folder/report.html`` for ``auvsim campaign --html``; return its path, or None.

    A page that fails to build costs a warning, not the campaign (its
    dataset and report.md are written before).
    """
    if not getattr(args, "html", False):
        return None
    folder = Path(folder)
    timings = None
    try:
        if (folder / "timings.nc").is_file():
            import xarray as xr  # noqa: PLC0415

            with xr.open_dataset(folder / "timings.nc", engine="h5netcdf") as t:
                timings = t.load()
        return write_report(ds, campaign, folder / "report.html", timings=timings).path
    except Exception as exc:  # noqa: BLE001  (a page must not cost the campaign)
        print(f"auvsim: warning: report.html could not be written ({type(exc).__name__}: {exc}); "
              "the campaign's dataset and report.md are saved", file=sys.stderr)
        return None
