"""The outcome of each run of a campaign and the page's main metric (:mod:`.html`; docs/campaigns.md).

A run completes with E within :data:`THRESHOLD_M` at every right-angle
corner b-f (the paper's claim, its Section 5), completes above it at some
corner, completes without reaching all of b-f, ends early (an event), or
raised an error: :data:`OUTCOMES`.  The main metric is the largest E over
b-f, or, in a campaign whose runs reach no such corner, the largest E after
100 s, or else the largest E (:func:`main_metric`).
"""

from __future__ import annotations

import numpy as np

from . import analysis

#: The paper's claim: E within this many metres at the right-angle corners (analysis.robustness's threshold).
THRESHOLD_M = 2.0

#: Outcome of a run: key -> (legend text, colour).
OUTCOMES = {
    "within": (f"completes, E <= {THRESHOLD_M:g} m at b-f", "#2ca02c"),
    "above": (f"completes, E > {THRESHOLD_M:g} m at a corner", "#ff7f0e"),
    "unreached": ("completes, corners b-f not all reached", "#1f77b4"),
    "ended": ("ended early (an event)", "#d62728"),
    "raised": ("raised an error", "#7f7f7f"),
}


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
