"""``DIR/report.md`` and the figures of a campaign: distributions, paired differences, sensitivity, maps.

What is analysed follows the design: the robustness summary always; the
paired differences when there are several settings (each against the
first); Sobol indices for a Saltelli design; a success map when a grid has
two numeric keys.  The worst runs are written as scenario files
(``DIR/worst/run-N.toml``) that ``auvsim run`` accepts.  The numbers are
worded as on the campaign's page (:mod:`.report_text`); docs/campaigns.md.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tomli_w  # noqa: E402

from .. import files, formatting  # noqa: E402
from ..core import metrics as core_metrics  # noqa: E402
from ..formatting import markdown_cell, toml_ready  # noqa: E402
from ..outputs.plots import DPI, plain  # noqa: E402
from . import analysis  # noqa: E402
from . import design as campaign_design  # noqa: E402
from .report_text import (  # noqa: E402
    SOBOL_METRICS,
    format_interval,
    format_number,
    largest_departures,
    setting_label,
    tick_label,
)


def write(ds, campaign, folder):
    """Write report.md, the figures, worst-case scenarios and analysis.json into ``folder``; return the paths.

    Parameters
    ----------
    ds : xarray.Dataset
        The consolidated result of :func:`auvsim.campaign.run`.
    campaign : Campaign
        The campaign it ran.
    folder : str or Path
        The campaign's folder (``DIR``).

    Returns
    -------
    list of Path
        ``report.md``, ``analysis.json`` and the figures (the worst runs' scenario files are in ``DIR/worst/``).
    """
    folder = Path(folder)
    plan = campaign_design.plan(campaign)
    rob = analysis.robustness(ds)
    result = {"robustness": rob}
    lines = [f"# Campaign {markdown_cell(campaign.name)}", "", markdown_cell(campaign.description), "",
             f"{ds.sizes['run']} runs: {plan.n_conditions} conditions ({campaign.design} design, seed "
             f"{campaign.seed}) x {plan.n_settings} setting(s), base scenario `{campaign.base_source}`.", ""]
    lines += _robustness_lines(rob)
    lines += _worst_runs(rob, campaign, plan, folder / "worst")
    result["failure_drivers"] = drivers = analysis.failure_drivers(ds, plan)
    lines += _driver_lines(drivers)
    paths = [_figure_distributions(ds, campaign, folder)]
    if plan.n_settings > 1:
        lines += _setting_lines(ds, campaign, plan)
        result["paired"], paired_lines, paired_paths = _paired(ds, campaign, plan, folder)
        lines += paired_lines
        paths += paired_paths
    if campaign.design == "saltelli":
        result["sobol"] = indices = analysis.sobol_indices(ds, plan, SOBOL_METRICS)
        lines += _sobol_lines(indices)
        paths.append(_figure_sobol(indices, folder))
    if len(campaign.grid) >= 2:
        map_lines, map_paths = _success_maps(ds, campaign, plan, folder)
        lines += map_lines
        paths += map_paths
    lines += ["", "## Figures", ""] + [f"- `{p.name}`" for p in paths]
    report = folder / "report.md"
    files.write_text_atomic(report, "\n".join(lines) + "\n")
    files.write_text_atomic(folder / "analysis.json", formatting.to_json(result))
    return [report, folder / "analysis.json", *paths]


def _robustness_lines(rob):
    """report.md's robustness table and E per corner (:func:`.analysis.robustness` of all runs)."""
    none = [] if rob["corners_reached"] else [
        "", "**No run reaches a right-angle corner** (the horizon ends before corner b): the share within "
        f"{rob['threshold_m']:g} m at every corner says nothing about corners; lengthen t_final.", ""]
    lines = ["## Robustness", *none, "",
             "| quantity | value |", "|---|---|",
             f"| runs | {rob['runs']} |",
             f"| completed | {100 * rob['completed']:.1f} % {format_interval([100 * x for x in rob['completed_interval']])} |",
             f"| completed with E <= {rob['threshold_m']:g} m at every right-angle corner | "
             f"{100 * rob['within']:.1f} % {format_interval([100 * x for x in rob['within_interval']])} |",
             f"| runs that raised | {rob['errors']} |",
             f"| events | {markdown_cell(', '.join(f'{k}: {v}' for k, v in rob['events'].items()) or 'none')} |"]
    for q, v in rob["worst_corner"].items():
        lines.append(f"| largest corner error b-f, {q[1:]} % quantile (completed runs) | {v:.3f} m |")
    lines += ["", "Intervals: 95 % percentile bootstrap.", "", "| corner | reached | median E [m] | 95 % [m] | max [m] |",
              "|---|---|---|---|---|"]
    for c, v in rob["corners"].items():
        lines.append(f"| {c} | {v['reached']} | {format_number(v['median'])} | {format_number(v['q95'])} | {format_number(v['max'])} |")
    return lines


def _worst_runs(rob, campaign, plan, worst_dir):
    """Write each worst run's scenario file (``worst_dir/run-N.toml``); return report.md's table of them."""
    worst_dir.mkdir(parents=True, exist_ok=True)
    lines = ["", "Worst runs (rerun with `auvsim run DIR/worst/run-N.toml`):", "",
             "| run | outcome | largest corner E [m] | the values furthest in their distributions' tails (all in the file) |",
             "|---|---|---|---|"]
    for w in rob["worst_runs"]:
        table = campaign_design.scenario_table(campaign, plan.runs[w["run"]])
        files.write_text_atomic(worst_dir / f"run-{w['run']}.toml", tomli_w.dumps(toml_ready(table)))
        values = largest_departures(plan, w["run"])
        lines.append(f"| {w['run']} | {markdown_cell(w['outcome'])} | {format_number(w['worst_corner_E'])} | "
                     f"{markdown_cell(values)} |")
    return lines


def _driver_lines(drivers):
    """report.md's failure drivers (:func:`.analysis.failure_drivers`), or nothing when there are none."""
    if not drivers:
        return []
    return (["", f"What separates the {drivers[0]['failed']} runs that end early from the others (the draw's "
             "quantile among them; Mann-Whitney test against the completed runs):", "",
             "| parameter | median quantile of the failed runs' draws | p-value |", "|---|---|---|"]
            + [f"| {d['parameter']} | {100 * d['median_quantile_failed']:.0f} % | {d['p_value']:.2g} |" for d in drivers])


def _setting_lines(ds, campaign, plan):
    """report.md's robustness per setting."""
    lines = ["", "## Per setting", "", "| setting | runs | completed | completed, E <= 2 m at b-f |", "|---|---|---|---|"]
    for s in range(plan.n_settings):
        r = analysis.robustness(ds.isel(run=np.flatnonzero(ds["setting"].values == s)))
        lines.append(f"| {markdown_cell(setting_label(campaign, s))} | {r['runs']} | "
                     f"{100 * r['completed']:.1f} % {format_interval([100 * x for x in r['completed_interval']])} | "
                     f"{100 * r['within']:.1f} % {format_interval([100 * x for x in r['within_interval']])} |")
    return lines


def _paired(ds, campaign, plan, folder):
    """Every setting against the first (:func:`.analysis.paired`): the summaries for analysis.json, report.md's
    tables and the figures' paths."""
    summaries, lines, paths = {}, ["", "## Paired comparison", ""], []
    for s in range(1, plan.n_settings):
        p = analysis.paired(ds, s, 0, names=analysis.paired_metrics(campaign))
        summaries[f"{s}-0"] = {k: {kk: vv for kk, vv in v.items() if kk != "differences"} for k, v in p.items()}
        first, second = (markdown_cell(setting_label(campaign, i)) for i in (s, 0))
        lines += [f"Differences ({first}) - ({second}) per condition, over the same conditions (negative: "
                  f"smaller with {first}). Intervals: 95 % bootstrap.", "",
                  "| metric | pairs | median difference | interval | relative median | mean difference | "
                  f"interval | smaller with {first} | smaller with {second} |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for name, v in p.items():
            lines.append(
                f"| {name} | {v['pairs']} (+{v['dropped']} dropped) | {format_number(v['median'])} | "
                f"{format_interval(v['median_interval'])} | {format_number(100 * v['relative_median'], 3)} % | "
                f"{format_number(v['mean'])} | {format_interval(v['mean_interval'])} | "
                f"{format_number(100 * v['a_better'], 3)} % | {format_number(100 * v['b_better'], 3)} % |")
        paths.append(_figure_paired(p, campaign, s, folder))
        lines.append("")
    return summaries, lines, paths


def _sobol_lines(indices):
    """report.md's Sobol indices, one table per metric, parameters by total index."""
    lines = ["", "## Sensitivity (Sobol indices, SALib; 95 % intervals)", ""]
    for name, v in indices.items():
        ranking = sorted(v["ST"], key=lambda k: -v["ST"][k])
        lines += [f"### {name}" + (f" ({v['replaced']} runs without a value counted as the worst)"
                                     if v["replaced"] else ""), "",
                  "| parameter | first order S1 | total ST |", "|---|---|---|"]
        for k in ranking:
            lines.append(f"| {k} | {v['S1'][k]:.3f} ± {v['S1_conf'][k]:.3f} | "
                         f"{v['ST'][k]:.3f} ± {v['ST_conf'][k]:.3f} |")
        lines.append("")
    return lines


def _success_maps(ds, campaign, plan, folder):
    """The success map over the first two grid keys, per setting: report.md's tables and the figures' paths."""
    (x, x_values), (y, y_values) = campaign.grid[:2]
    order = [[campaign_design.coordinate(v) for v in values] for values in (x_values, y_values)]
    lines, paths = ["", f"## Success map over {x} and {y}", ""], []
    for s in range(plan.n_settings):
        sub = ds.isel(run=np.flatnonzero(ds["setting"].values == s))
        path = _figure_map(sub, x, y, folder, f"success_map_{s}", f"{campaign.name}: {setting_label(campaign, s)}",
                           *order)
        paths.append(path)
        lines += _map_table(sub, x, y, *order)
        lines.append(f"- `{path.name}`: fraction completed and the largest corner error "
                     f"({markdown_cell(setting_label(campaign, s))})")
    return lines, paths


def _save(fig, folder, name):
    path = Path(folder) / f"{name}.png"
    with files.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    plt.close(fig)
    return path


def _ecdf(ax, values, label):
    v = np.sort(values[np.isfinite(values)])
    if v.size:
        ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=f"{label} (n = {v.size})")


def _figure_distributions(ds, campaign, folder):
    fig, axes = plt.subplots(2, 2, figsize=(11, 8), layout="constrained")
    settings = sorted(set(ds["setting"].values.tolist()))
    panels = [("corner_E_max_worst", "largest corner error b-f [m]"), ("E_max_after_100s", "largest E after 100 s [m]"),
              ("tau_r_peak_commanded", "peak commanded tau_r [N m]"), ("theta_max_deg", "largest |theta| [deg]")]
    for ax, (name, label) in zip(axes.ravel(), panels):
        for s in settings:
            select = ds["setting"].values == s
            _ecdf(ax, analysis.metric(ds, name)[select], plain(setting_label(campaign, s)))
        if name == "corner_E_max_worst":
            ax.axvline(2.0, color="tab:red", ls=":", lw=1, label="2 m (the paper's claim)")
        ax.set_xlabel(label)
        ax.set_ylabel("fraction of runs <= x")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{plain(campaign.name)}: distributions over {ds.sizes['run']} runs (runs that did not reach a "
                 "value are left out)", fontsize=9)
    return _save(fig, folder, "distributions")


def _unit(name):
    """The units of a campaign metric (for the axes of the paired figure): its declaration's
    (``auvsim.core.metrics.METRIC_INFO``); the derived worst corner error is in metres."""
    if name == "corner_E_max_worst":
        return "m"
    units = core_metrics.METRIC_INFO.get(name, ("",))[0]
    return "" if units in ("", "1") else units


def _figure_paired(p, campaign, s, folder):
    names = [n for n in p if p[n]["pairs"]]
    fig, axes = plt.subplots(int(math.ceil(len(names) / 3)), 3, figsize=(12, 2.8 * math.ceil(len(names) / 3)),
                             layout="constrained", squeeze=False)
    for ax, name in zip(axes.ravel(), names):
        d = np.asarray(p[name]["differences"], dtype=float)
        # the central 98 % of the differences: a few outlying pairs would squeeze the rest into one bar
        shown_lo, shown_hi = np.quantile(d, [0.01, 0.99])
        if shown_hi <= shown_lo:
            shown_lo, shown_hi = d.min() - 1e-12, d.max() + 1e-12
        shown = (d >= shown_lo) & (d <= shown_hi)
        ax.hist(d[shown], bins=40, color="tab:blue", alpha=0.8)
        ax.axvline(0.0, color="black", lw=0.8)
        lo, hi = p[name]["median_interval"]
        ax.axvspan(lo, hi, color="tab:orange", alpha=0.3, label="median, 95 % interval")
        ax.axvline(p[name]["median"], color="tab:orange", lw=1.2)
        outside = int((~shown).sum())
        ax.set_title(name + (f" ({outside} of {d.size} pairs outside the range shown)" if outside else ""),
                     fontsize=8)
        ax.set_xlabel(f"difference [{_unit(name)}]" if _unit(name) else "difference", fontsize=8)
        ax.legend(fontsize=6)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"paired differences: ({plain(setting_label(campaign, s))}) - "
                 f"({plain(setting_label(campaign, 0))}), per condition", fontsize=9)
    return _save(fig, folder, f"paired_{s}")


def _figure_sobol(indices, folder):
    names = list(indices)
    fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.4 * len(names) + 0.5), layout="constrained", squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        v = indices[name]
        params = sorted(v["ST"], key=lambda k: -v["ST"][k])
        x = np.arange(len(params))
        ax.bar(x - 0.2, [v["S1"][k] for k in params], 0.4, yerr=[v["S1_conf"][k] for k in params], label="S1")
        ax.bar(x + 0.2, [v["ST"][k] for k in params], 0.4, yerr=[v["ST_conf"][k] for k in params], label="ST")
        ax.set_xticks(x, params, rotation=20, ha="right", fontsize=7)
        ax.set_ylabel(name, fontsize=7)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("Sobol indices (first order S1, total ST; bars: 95 % intervals)", fontsize=9)
    return _save(fig, folder, "sensitivity")


def _map_table(ds, x, y, xs, ys):
    """The success map as Markdown: outcome per cell (fraction completed, largest corner error)."""
    _, _, done = analysis.success_map(ds, x, y, "completed", xs, ys)
    _, _, worst = analysis.success_map(ds, x, y, "corner_E_max_worst", xs, ys)
    lines = ["", f"Rows {markdown_cell(y)}, columns {markdown_cell(x)}: fraction completed / largest corner error "
             "b-f [m].", "", "| | " + " | ".join(markdown_cell(tick_label(v)) for v in xs) + " |",
             "|---|" + "---|" * len(xs)]
    for j, yv in enumerate(ys):
        cells = [f"{format_number(done[j, i], 2)} / {format_number(worst[j, i], 3)}" for i in range(len(xs))]
        lines.append(f"| {markdown_cell(tick_label(yv))} | " + " | ".join(cells) + " |")
    return lines + [""]


def _figure_map(ds, x, y, folder, name, title, xs=None, ys=None):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    for ax, (value, label, cmap) in zip(axes, (("completed", "fraction completed", "RdYlGn"),
                                               ("corner_E_max_worst", "largest corner error b-f [m]", "viridis"))):
        xs_, ys_, table = analysis.success_map(ds, x, y, value, xs, ys)
        image = ax.pcolormesh(np.arange(len(xs_) + 1), np.arange(len(ys_) + 1), table, cmap=cmap, shading="flat",
                              vmin=0.0 if value == "completed" else None, vmax=1.0 if value == "completed" else None)
        ax.set_xticks(np.arange(len(xs_)) + 0.5, [tick_label(v) for v in xs_], rotation=45, fontsize=7, ha="right")
        ax.set_yticks(np.arange(len(ys_)) + 0.5, [tick_label(v) for v in ys_], fontsize=7)
        xs, ys = xs_, ys_
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        bar = fig.colorbar(image, ax=ax, label=label)
        bar.formatter.set_useOffset(False)
        bar.update_ticks()
        for j in range(len(ys)):
            for i in range(len(xs)):
                if np.isfinite(table[j, i]):
                    ax.text(i + 0.5, j + 0.5, f"{table[j, i]:.2g}", ha="center", va="center", fontsize=6)
    fig.suptitle(plain(title), fontsize=9)
    return _save(fig, folder, name)

