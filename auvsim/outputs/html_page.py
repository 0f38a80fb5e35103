"""The self-contained interactive pages: Jinja2 templates, plotly.js embedded, the page's own size.

Both pages, a run's (:mod:`.report_page`: ``auvsim report``, ``run --html``) and a campaign's
(:mod:`auvsim.campaign.html`: ``campaign --html``), are templates in ``auvsim/outputs/templates/``
that extend ``base.html``: the page's skeleton, its style (``page.css``), plotly.js inline (about
4.8 MB, minified: the page opens without a network), the statement of the page's size against
:data:`PAGE_LIMIT_BYTES`, and the page's script.  ``macros.html`` holds the pieces both pages
use (a figure, a table of names and values).  The templates hold the prose and the markup; the
modules prepare the data: numbers, labels, and each figure as plotly's markup (:func:`figure`).

**Escaping.** Autoescaping is on: every value a template shows is escaped as :func:`html.escape`
escapes it (``'`` as ``&#x27;``, ``"`` as ``&quot;``, as the pages always did), so user text such
as a scenario's name shows as text and never as markup; what is markup already (a figure, a
block of the page) is marked so and kept.

The templates are read from the package's resources (as :mod:`auvsim.scenario` reads its
built-in scenarios), so they load from an installed wheel, a source tree and meson-python's
editable install alike (``jinja2.PackageLoader`` does not find the last).
"""

from __future__ import annotations

import functools
import html
from importlib import resources

from markupsafe import Markup

from ..exceptions import AuvsimError

#: A page is smaller than this (plotly.js included), for a run of any length and a campaign of any size.
PAGE_LIMIT_BYTES = 8_000_000
#: plotly's options of every figure on the pages (no logo; images saved as PNG at twice the size).
CONFIG = {"displaylogo": False, "responsive": True, "toImageButtonOptions": {"format": "png", "scale": 2}}
#: plotly's template (its look) of every figure on the pages.
PLOTLY_TEMPLATE = "plotly_white"


class ReportError(AuvsimError):
    """A page cannot be written as asked."""


def _template_source(name):
    """The text of the template ``name`` in ``auvsim/outputs/templates/``, or None when there is none."""
    file = resources.files(__package__).joinpath("templates", name)
    return file.read_text(encoding="utf-8") if file.is_file() else None


def _shown(value):
    """A value as a template shows it: markup kept, anything else as text escaped by :func:`html.escape`."""
    return value if hasattr(value, "__html__") else Markup(html.escape(str(value)))


@functools.cache
def environment():
    """The Jinja2 environment of the pages.

    Autoescaped (:func:`_shown` escapes as :func:`html.escape`), strict
    about undefined names, block tags take their line with them; the
    filter ``fmt`` formats a number with a Python format specification
    (``{{ t | fmt(".4g") }}``, ``{{ runs | fmt(",") }}``).
    """
    import jinja2  # noqa: PLC0415  (about 60 ms: loaded when a page is built, not with the command line)

    env = jinja2.Environment(loader=jinja2.FunctionLoader(_template_source), autoescape=True, finalize=_shown,
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True)
    env.filters["fmt"] = format
    return env


def figure(fig, div_id):
    """A plotly figure as markup for a page: its ``<div id=div_id>`` and the script that draws it there.

    plotly.js itself is not included (the page embeds it once); the figure
    is as high as its layout says and as wide as the page.
    """
    import plotly.io as pio  # noqa: PLC0415  (plotly: loaded when a page is built)

    return Markup(pio.to_html(fig, full_html=False, include_plotlyjs=False, div_id=div_id, config=CONFIG,
                              default_height=f"{fig.layout.height}px", default_width="100%"))


def render(template, **context):
    """A whole page: ``template`` (which extends ``base.html``) rendered with ``context``, plotly.js inline.

    The page states its own size: it is rendered once without the
    statement to measure it, then with it (the statement's few bytes are
    not counted).

    Parameters
    ----------
    template : str
        The template's name in ``auvsim/outputs/templates/`` (``"run.html"``, ``"campaign.html"``).
    **context
        What the template shows.

    Returns
    -------
    str
    """
    import plotly.offline  # noqa: PLC0415  (plotly: loaded when a page is built)

    js = plotly.offline.get_plotlyjs()
    page = environment().get_template(template)
    common = dict(plotly_js=Markup(js), plotly_version=plotly.offline.get_plotlyjs_version(),
                  limit_mb=PAGE_LIMIT_BYTES / 1e6)
    measured = page.render(**common, size=None, **context)
    size = dict(page_mb=len(measured.encode("utf-8")) / 1e6, plotly_mb=len(js.encode("utf-8")) / 1e6)
    return page.render(**common, size=size, **context)
