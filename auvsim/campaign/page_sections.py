"""The sections of a campaign's page, as data for ``templates/campaign.html`` (:mod:`.html` renders it).

Each function gives what one section shows: its figures (plotly's markup,
:func:`auvsim.outputs.html_page.figure`), its tables' rows as text (numbers
worded by :mod:`.report_text`, as in report.md) and the numbers its prose
states; the template words them.  :class:`Shown` is what the page says it
drew of the runs.  This module imports plotly (through :mod:`.page_figures`).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w

from .. import formatting
from ..formatting import toml_ready
from ..outputs import html_page
from . import analysis, page_figures
from .outcomes import THRESHOLD_M, main_metric, outcome_of_runs
from .page_figures import MAX_ECDF_POINTS, MAX_MAP_CELLS, SAMPLE_SEED, settings_drawn
from .report_text import SOBOL_METRICS, format_interval, format_number, largest_departures, setting_label

#: Settings named one by one in the failure drivers' caption (then "...").
SETTINGS_NAMED = 12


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
        """The statement of the page, as a list of sentences."""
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


def page_context(ds, campaign, plan, timings=None):
    """Everything the campaign's page shows, for ``templates/campaign.html``, and :class:`Shown`.

    Parameters
    ----------
    ds : xarray.Dataset
        The consolidated result, with as many runs as ``plan``.
    campaign : Campaign
    plan : Plan
    timings : xarray.Dataset, optional
        ``timings.nc`` of the folder (wall time per run).

    Returns
    -------
    (dict, Shown)
    """
    outcome = outcome_of_runs(ds)
    name, label, values = main_metric(ds)
    rob = analysis.robustness(ds)
    dist_fig, ecdf_points, thinned, cut = page_figures.distributions_figure(ds, campaign, plan)
    drivers, drawn = drivers_section(ds, campaign, plan, outcome, name, label, values)
    shown = Shown(ds.sizes["run"], ecdf_points, thinned, *drawn, settings_drawn(plan), plan.n_settings, name)
    context = dict(
        summary=summary(ds, campaign, plan, timings, name, label), shown=shown.sentences(),
        outcome=outcome_section(ds, campaign, plan, outcome, rob),
        distributions={"figure": html_page.figure(dist_fig, "distributions"), "cut": cut}, drivers=drivers,
        paired=paired_sections(ds, campaign, plan, label, values), sobol=sobol_section(ds, campaign, plan),
        success_map=success_map_section(ds, campaign, plan), worst=worst_section(rob, ds, campaign, plan),
        sources=sources(campaign), metric_label=label,
        limits=dict(threshold_m=THRESHOLD_M, view_quantile_pct=100 * page_figures.VIEW_QUANTILE,
                    histogram_tail_pct=100 * page_figures.HISTOGRAM_TAIL,
                    max_paired_points=page_figures.MAX_PAIRED_POINTS, max_map_cells=MAX_MAP_CELLS,
                    sobol_axis=page_figures.SOBOL_AXIS))
    return context, shown


def summary(ds, campaign, plan, timings, metric_name, metric_label):
    """What the page's first table says of the campaign, as data (the template words each row)."""
    a = ds.attrs
    return dict(description=campaign.description, runs=ds.sizes["run"], conditions=plan.n_conditions,
                design=campaign.design, seed=campaign.seed, samples=campaign.samples,
                replicates=campaign.replicates, settings=plan.n_settings, base_source=campaign.base_source,
                varied=list(plan.dimension_names), grid=[(k, len(v)) for k, v in campaign.grid],
                compare=[(k, [str(x) for x in v]) for k, v in campaign.compare], kept=a.get("keep", campaign.keep),
                wall_time=wall_time(timings), metric_label=metric_label,
                metric_at_corners=metric_name == "corner_E_max_worst", fingerprint=a.get("fingerprint", ""))


def wall_time(timings):
    """The runs' wall times of ``timings.nc`` (the total as text, :func:`auvsim.formatting.duration`; median
    and longest [s]), or None without them."""
    if timings is None or "wall_time_s" not in timings:
        return None
    w = np.asarray(timings["wall_time_s"].values, dtype=float)
    w = w[np.isfinite(w)]
    if not w.size:
        return None
    return {"total": formatting.duration(np.sum(w)), "median_s": np.median(w), "longest_s": np.max(w)}


# ----------------------------------------------------------------------------------------------------
# the sections


def _percent(value, interval):
    return f"{100 * value:.1f} % {format_interval([100 * x for x in interval])}"


def outcome_section(ds, campaign, plan, outcome, rob_all):
    """The outcome: its figure, per setting (and over all runs) the outcome with its 95 % intervals
    (:func:`.analysis.robustness`; ``rob_all`` is that of all runs), and E per corner over all runs."""
    figure = html_page.figure(page_figures.outcome_figure(ds, campaign, plan, outcome), "outcomes")
    groups = [(s, np.flatnonzero(ds["setting"].values == s)) for s in range(plan.n_settings)] \
        if plan.n_settings > 1 else []
    groups.append((None, None))
    rows = []
    for s, select in groups:
        rob = rob_all if select is None else analysis.robustness(ds.isel(run=select))
        rows.append(dict(label="all runs" if s is None else setting_label(campaign, s), runs=rob["runs"],
                         completed=_percent(rob["completed"], rob["completed_interval"]),
                         within=_percent(rob["within"], rob["within_interval"]), events=list(rob["events"].items()),
                         errors=rob["errors"], worst=rob["worst_corner"] or None))
    corners = [dict(corner=c, reached=v["reached"], median=format_number(v["median"]), q95=format_number(v["q95"]),
                    max=format_number(v["max"])) for c, v in rob_all["corners"].items()]
    return {"figure": figure, "rows": rows, "corners": corners}


def drivers_section(ds, campaign, plan, outcome, metric_name, metric_label, metric_values):
    """The failure drivers (None when no parameter is varied across conditions), and for :class:`Shown` the
    runs drawn per panel, the panels and the varied parameters."""
    fig, runs, panels, parameters, ranked, above = page_figures.drivers_figure(
        ds, campaign, plan, outcome, metric_name, metric_label, metric_values)
    if fig is None:
        return None, (runs, panels, parameters)
    named = [(s, setting_label(campaign, s)) for s in range(min(plan.n_settings, SETTINGS_NAMED))]
    section = dict(figure=html_page.figure(fig, "drivers"), ranked=ranked, above=above,
                   settings=named if plan.n_settings > 1 else [], more_settings=plan.n_settings > SETTINGS_NAMED)
    return section, (runs, panels, parameters)


def paired_sections(ds, campaign, plan, metric_label, metric_values):
    """Every setting against the first (:func:`.analysis.paired`): the table, and for the settings drawn the
    histograms and the scatter of the main metric's difference."""
    sections = []
    for s in range(1, plan.n_settings):
        p = analysis.paired(ds, s, 0, names=analysis.paired_metrics(campaign))
        rows = [dict(name=name, pairs=v["pairs"], dropped=v["dropped"], median=format_number(v["median"]),
                     median_interval=format_interval(v["median_interval"]),
                     relative_median=format_number(100 * v["relative_median"]), mean=format_number(v["mean"]),
                     mean_interval=format_interval(v["mean_interval"]), a_better=format_number(100 * v["a_better"]),
                     b_better=format_number(100 * v["b_better"])) for name, v in p.items()]
        drawn = None
        if s < settings_drawn(plan):
            histograms = html_page.figure(page_figures.paired_figure(p, campaign, s), f"paired-{s}")
            fig, conditions, missing, total, cut = page_figures.paired_scatter_figure(ds, campaign, s, metric_label,
                                                                                       metric_values)
            drawn = dict(histograms=histograms, scatter=html_page.figure(fig, f"paired-scatter-{s}"),
                         conditions=conditions, missing=missing, total=total, cut=cut)
        sections.append(dict(first=setting_label(campaign, s), second=setting_label(campaign, 0), rows=rows,
                             drawn=drawn))
    return sections


def sobol_section(ds, campaign, plan):
    """With a Saltelli design, the Sobol indices (:func:`.analysis.sobol_indices`): the figure (None when no
    metric had a value) and one table per metric, parameters by total index; None for other designs."""
    if campaign.design != "saltelli":
        return None
    indices = analysis.sobol_indices(ds, plan, SOBOL_METRICS)
    if not indices:
        return {"figure": None, "tables": []}
    tables = [dict(name=name, replaced=v["replaced"],
                   rows=[dict(parameter=k, S1=v["S1"][k], S1_conf=v["S1_conf"][k], ST=v["ST"][k],
                              ST_conf=v["ST_conf"][k]) for k in sorted(v["ST"], key=lambda k: -v["ST"][k])])
              for name, v in indices.items()]
    return {"figure": html_page.figure(page_figures.sobol_figure(indices), "sobol"), "tables": tables}


def success_map_section(ds, campaign, plan):
    """With a grid of two keys or more, the success map over the first two (its figure None when it has more
    than :data:`.page_figures.MAX_MAP_CELLS` cells); None otherwise."""
    if len(campaign.grid) < 2:
        return None
    (x, x_values), (y, y_values) = campaign.grid[:2]
    cells = len(x_values) * len(y_values)
    if not cells:
        return None
    figure = html_page.figure(page_figures.success_map_figure(ds, campaign, plan), "success-map") \
        if cells <= MAX_MAP_CELLS else None
    return dict(x=x, y=y, cells=cells, figure=figure)


def worst_section(rob, ds, campaign, plan):
    """The worst runs (:func:`.analysis.robustness`), as report.md lists them, with their settings when there
    are several."""
    rows = []
    for w in rob["worst_runs"]:
        i = int(np.flatnonzero(ds["run"].values == w["run"])[0])
        setting = setting_label(campaign, int(ds["setting"].values[i])) if plan.n_settings > 1 else None
        rows.append(dict(run=w["run"], setting=setting,
                         outcome=w["outcome"], event_time=w["event_time"] if math.isfinite(w["event_time"]) else None,
                         worst_corner_E=format_number(w["worst_corner_E"]),
                         departures=largest_departures(plan, w["run"])))
    return {"rows": rows, "settings": plan.n_settings > 1}


def campaign_toml(campaign):
    """The campaign file's text if it still holds what was run (its comments kept), else the campaign as TOML;
    and the file's path in the first case, None in the second."""
    path = Path(campaign.source)
    try:
        text = path.read_text()
        if tomllib.loads(text) == campaign.raw:
            return text, path
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        pass
    return tomli_w.dumps(toml_ready(campaign.raw)), None


def sources(campaign):
    """The campaign and its base scenario as TOML, for the page's last section."""
    text, path = campaign_toml(campaign)
    return dict(campaign_toml=text, campaign_file=path, base_source=campaign.base_source,
                base_toml=tomli_w.dumps(toml_ready(campaign.base_raw)))
