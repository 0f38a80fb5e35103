"""What both reports of a campaign write alike: numbers, intervals, setting labels, a run's telling values.

``report.md`` (:mod:`.report`) and ``report.html`` (:mod:`.html`) answer
the same questions (docs/campaigns.md) and word their numbers the same way
through these helpers.  Nothing here draws, so the page imports it without
matplotlib.
"""

from __future__ import annotations

import math

import numpy as np

#: The metrics whose Sobol indices both reports show, for a Saltelli design (:func:`.analysis.sobol_indices`).
SOBOL_METRICS = ("corner_E_max_worst", "E_max_after_100s", "tau_u_peak_commanded", "tau_q_peak_commanded",
                 "tau_r_peak_commanded", "completed")


def format_number(v, digits=3):
    """A number as the reports write it: ``digits`` significant digits for a float, ``-`` for none or non-finite."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def format_interval(iv, digits=3):
    """An interval (lo, hi) as ``[lo, hi]``, each end by :func:`format_number`."""
    return f"[{format_number(iv[0], digits)}, {format_number(iv[1], digits)}]"


def setting_label(campaign, s):
    """Setting ``s`` of the campaign's ``[compare]`` as ``key = value, ...`` (``base`` without one)."""
    setting = campaign.settings[s]
    return ", ".join(f"{k} = {v}" for k, v in setting.items()) or "base"


def tick_label(v):
    """A grid value as an axis tick (numbers to 4 significant digits)."""
    return format_number(float(v), 4) if isinstance(v, (int, float, np.floating)) else str(v)


def largest_departures(plan, run, count=5):
    """The varied values of ``run`` furthest in the tails of their distributions, and its grid and compare values.

    The draws are ranked by their percentile in the design (the ``count``
    furthest from the median are given); every grid or compare value of the
    run follows.

    Returns
    -------
    str
        ``"name = value (q % quantile); ..."``.
    """
    r = plan.runs[run]
    shown = []
    if plan.dimension_names:
        u = plan.unit_samples[r.condition // max(1, plan.n_conditions // len(plan.unit_samples))]
        order = np.argsort(-np.abs(u - 0.5))[:count]
        shown += [f"{plan.dimension_names[i]} = {format_number(r.coords[plan.dimension_names[i]], 4)} "
                  f"({100 * u[i]:.0f} % quantile)" for i in order]
    shown += [f"{k} = {v}" for k, v in r.coords.items() if k not in plan.dimension_names]
    return "; ".join(shown)
