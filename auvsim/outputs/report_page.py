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
  percentage of their limits) from :data:`.decimation.CORNER_BEFORE_S`
  before to :data:`.decimation.CORNER_AFTER_S` after it (at most
  :data:`.report_figures.MAX_CORNER_PANELS` corners);
- for a run with the navigation filter, its errors (estimate - truth) at its
  instants against its own 3-sigma band (docs/navigation.md §5.6);
- the metrics table (:func:`auvsim.core.metrics.compute`) and the scenario as TOML.

**Decimation.** A 1600-s run recorded every step has 160 001 samples per
variable.  Each time-series curve is drawn with at most
:data:`.decimation.MAX_POINTS` points: the samples are cut into bins and the
minimum and maximum of each bin are kept, so no peak is lost.  The 3-D path
keeps every k-th sample (at most :data:`.decimation.MAX_PATH_POINTS`) and the
corners; the corner panels every k-th sample of their window (at most
:data:`.decimation.MAX_CORNER_POINTS`).  The page states what it did
(:class:`.decimation.Decimation`).  Data are stored as float32 (base64 typed
arrays).

**Size.** plotly.js (about 4.8 MB, minified) is embedded once, so the page
opens without a network; with the data bounded as above the page stays
under :data:`.html_page.PAGE_LIMIT_BYTES` whatever the length of the run,
and the page states its own size.

**Where things are.** The page is the template ``templates/run.html``
(extending the pages' ``base.html``: :mod:`.html_page`); this module prepares
what it shows, :mod:`.report_figures` draws the figures, :mod:`.decimation`
chooses their samples.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import files, formatting
from . import html_page
from .decimation import Decimation

__all__ = ["build_html", "write_report"]

# ----------------------------------------------------------------------------------------------------
# the page


def build_html(ds, scenario=None, metrics=None):
    """The report page of a run as one HTML string, and its :class:`.decimation.Decimation`.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`auvsim.simulate` (or :func:`auvsim.core.results.load`).
    scenario : Scenario, optional
        The scenario it was run with (corners, limits); default: rebuilt from
        ``ds.attrs["scenario_json"]``.
    metrics : dict, optional
        :func:`auvsim.core.metrics.compute` of the run; computed when not given.

    Returns
    -------
    (str, Decimation)
    """
    from ..core import metrics as metrics_module  # noqa: PLC0415  (xarray: imported when used, not by --help)
    from ..core import results  # noqa: PLC0415  (xarray: imported when used, not by --help)
    from . import report_figures  # noqa: PLC0415  (plotly: loaded when a page is built, not with the command line)

    if scenario is None:
        scenario = results.scenario_of(ds)
    metrics_note = ""
    if metrics is None:
        try:
            metrics = metrics_module.compute(ds, scenario)
        except ValueError as exc:  # the page says why there are no metrics
            metrics, metrics_note = None, str(exc)
    corners, corner_note = report_figures.corners_shown(scenario, ds)
    t = ds["time"].values
    path_fig, path_points, path_step = report_figures.path_figure(ds, scenario, corners)
    ts_fig, bins, points = report_figures.series_figure(ds, scenario, corners)
    corner_fig, corner_step = report_figures.corner_figure(ds, scenario, corners) if corners else (None, 0)
    navigation_fig = report_figures.navigation_figure(ds, scenario, corners)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else float(ds.attrs.get("h", 0.0))
    dec = Decimation(len(t), bins[0], bins[1], points, path_step, path_points, corner_step, dt)
    figures = {"path": html_page.figure(path_fig, "path3d"), "series": html_page.figure(ts_fig, "timeseries"),
               "corners": html_page.figure(corner_fig, "corners") if corner_fig is not None else None,
               "navigation": html_page.figure(navigation_fig, "navigation") if navigation_fig is not None else None}
    page = html_page.render("run.html", run=run_summary(ds, scenario, dt), event=event_summary(ds),
                            decimation=dec.sentences(), figures=figures, corner_note=corner_note,
                            metrics=metrics_tables(metrics) if metrics is not None else None,
                            metrics_note=metrics_note, scenario_toml=scenario_toml(ds))
    return page, dec


def run_summary(ds, scenario, dt):
    """What the page's first table says of the run, as data (``templates/run.html`` words it).

    Parameters
    ----------
    ds : xarray.Dataset
        The result.
    scenario : Scenario or None
        Its scenario (the law's description).
    dt : float
        Seconds between recorded samples (the step when the attributes do not say).

    Returns
    -------
    dict
    """
    a, t = ds.attrs, ds["time"].values
    return dict(scenario=a.get("scenario", ""), source=a.get("scenario_source", ""),
                law=scenario.law_description() if scenario is not None else a.get("law", ""),
                variant=a.get("variant", ""), backend=a.get("backend", ""), version=a.get("auvsim_version", ""),
                t_start=float(t[0]), t_stop=float(t[-1]), h=float(a.get("h", dt)),
                record_every=int(a.get("record_every", 1)), wall_time_s=float(a.get("wall_time_s", float("nan"))))


def _cell(v):
    """A value of the metrics or of the state as a table cell's text."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return ", ".join(_cell(x) for x in v)
    if isinstance(v, dict):  # a table inside a row (the measurement errors of the environment): name value, ...
        return ", ".join(f"{k} {_cell(x)}" for k, x in v.items())
    return str(v)


def _units_of_paths():
    """metrics.json path -> units, from the metrics' declarations (auvsim/metric_spec.py); a per-corner
    metric is under the path with ``"{corner}"``."""
    from ..core import metrics as metrics_module  # noqa: PLC0415  (xarray: imported when used, not by --help)

    return {m.path: m.units for m in metrics_module.declared()}


def _label(path, units):
    """A key of metrics.json with its units: ``E_max [m]`` (none for a count, a flag or a ratio)."""
    unit = units.get(tuple(path))
    return f"{path[-1]} [{unit}]" if unit and unit not in ("1", "-", "") else str(path[-1])



def metrics_tables(m):
    """A metrics dict as the page's tables: the scalars in one, each table of tables as one.

    Returns
    -------
    dict
        ``scalars``: [(name, text)], and ``tables``: one dict per table,
        ``{"name", "columns", "rows"}``: ``columns`` None for a table of
        names and values (``rows`` [(name, text)]), else the column names
        (``rows`` [(name, [text per column])]).
    """
    units = _units_of_paths()
    scalars = [(_label((k,), units), _cell(v)) for k, v in m.items() if not isinstance(v, dict) and k != "event"]
    tables = []
    for name, value in m.items():
        if not isinstance(value, dict) or name == "event":
            continue
        if value and all(isinstance(v, dict) for v in value.values()):
            columns = []
            for v in value.values():
                columns += [c for c in v if c not in columns and c != "units"]
            # a row's own units (the inputs: N, N m) or the declared ones of a per-corner column
            rows = [(f"{k} [{v['units']}]" if v.get("units") else str(k), [_cell(v.get(c)) for c in columns])
                    for k, v in value.items()]
            columns = [_label((name, "{corner}", c), units) for c in columns]
        else:
            columns, rows = None, [(_label((name, k), units), _cell(v)) for k, v in value.items()]
        tables.append({"name": name, "columns": columns, "rows": rows})
    return {"scalars": scalars, "tables": tables}


def scenario_toml(ds):
    """The scenario table of a result (``scenario_json``) as TOML text."""
    import tomli_w  # noqa: PLC0415  (imported when used, not by --help)

    return tomli_w.dumps(formatting.toml_ready(json.loads(ds.attrs["scenario_json"])))



def event_summary(ds):
    """The event that ended the run early, as the page shows it (None for a completed run).

    Returns
    -------
    dict or None
        ``name``, ``time`` [s], ``message`` and ``state``, [(name, text)]
        at the end of the run.
    """
    from ..core import results  # noqa: PLC0415  (xarray: imported when used, not by --help)

    event = results.event_of(ds)
    if event is None:
        return None
    state = event.get("state") or {}
    return dict(name=str(event["name"]), time=float(event["time"]), message=str(event.get("message", "")),
                state=[(k, _cell(v)) for k, v in state.items()])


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
    from ..core import results  # noqa: PLC0415  (xarray: imported when used, not by --help)

    out = Path(args.out) if args.out else Path(args.result).with_name("report.html")
    files.check_file(out)
    ds = results.load_result(args.result)
    info = write_report(ds, None, out)
    print(f"wrote {info.path}: {info.bytes / 1e6:.1f} MB; {' '.join(info.decimation.sentences()[1:2])}",
          file=sys.stdout)
    return 0
