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
runs, an ECDF panel has at most :data:`.page_figures.ECDF_POINTS_PER_PANEL`
points and a curve at most :data:`.page_figures.MAX_ECDF_POINTS` (evenly
spaced ranks of the sorted values, so its steps stay exact there), a scatter
panel shows at most :data:`.page_figures.MAX_SCATTER_RUNS` runs (the
conditions with a run that ended early or raised first, then a seeded random
sample of the others; all settings of a condition together) and a paired
scatter at most :data:`.page_figures.MAX_PAIRED_POINTS` conditions, at most
:data:`.page_figures.MAX_DRIVER_PANELS` parameters get a panel, histograms
are binned before they are drawn, and figures draw at most
:data:`.page_figures.MAX_SETTINGS_DRAWN` settings.  The page therefore stays
under :data:`auvsim.outputs.html_page.PAGE_LIMIT_BYTES` for any number of runs
(what still grows are the tables, one row per setting, and the campaign
file's text), and states its size and what it left out.

**Where things are.** The page is the template ``auvsim/outputs/templates/campaign.html``
(extending the pages' ``base.html``: :mod:`auvsim.outputs.html_page`);
:mod:`.page_sections` prepares what each section shows, :mod:`.page_figures`
draws the figures, :mod:`.outcomes` gives each run's outcome and the main
metric, and :mod:`.report_text` words the numbers as report.md does.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from .. import files
from ..outputs import html_page
from ..outputs.html_page import ReportError
from . import design as campaign_design

if TYPE_CHECKING:  # page_sections brings plotly: imported when a page is built
    from .page_sections import Shown

# ----------------------------------------------------------------------------------------------------
# the page


def build_html(ds, campaign, plan=None, timings=None):
    """The campaign's page as one HTML string, and what it shows (:class:`.page_sections.Shown`).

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

    Returns
    -------
    (str, Shown)

    Raises
    ------
    ReportError
        When the dataset holds another number of runs than the campaign plans.
    """
    from . import page_sections  # noqa: PLC0415  (plotly: loaded when a page is built, not with the command line)

    plan = campaign_design.plan(campaign) if plan is None else plan
    if ds.sizes["run"] != len(plan.runs):
        raise ReportError(f"{campaign.source}: the dataset has {ds.sizes['run']} runs, the campaign plans "
                          f"{len(plan.runs)}; give the campaign file that made it")
    context, shown = page_sections.page_context(ds, campaign, plan, timings)
    return html_page.render("campaign.html", campaign_name=campaign.name, **context), shown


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
    import xarray as xr  # noqa: PLC0415  (xarray: imported when used, not by --help)

    if not getattr(args, "html", False):
        return None
    folder = Path(folder)
    timings = None
    try:
        if (folder / "timings.nc").is_file():
            with xr.open_dataset(folder / "timings.nc", engine="h5netcdf") as t:
                timings = t.load()
        return write_report(ds, campaign, folder / "report.html", timings=timings).path
    except Exception as exc:  # noqa: BLE001  (a page must not cost the campaign)
        print(f"auvsim: warning: report.html could not be written ({type(exc).__name__}: {exc}); "
              "the campaign's dataset and report.md are saved", file=sys.stderr)
        return None
