"""How a metric of a run is declared: once, with everything that is derived from it.

A :class:`Metric` names where its value sits in ``metrics.json`` (``path``), its name in a
campaign's dataset (``flat``, or None where it is not a campaign variable), its units, its
description and how it is computed: from one statistic of the online monitor over a window
(:class:`Statistic`, which also says what the monitor must accumulate) or by a function of the
run (:class:`Value`).  :mod:`auvsim.core.metrics` holds the common declarations and builds
``metrics.json``, the flat metrics, the campaign variables' units and the monitor's statistics
from them; a plant adds its own (:attr:`auvsim.plants.base.PlantType.metrics`).  This module
imports nothing of auvsim, so that plants can declare metrics without importing the core.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: The monitor's statistic behind each kind of query (auvsim.core.monitor.Monitor).
STATISTICS_OF = {"maximum": ("max",), "minimum": ("min",), "peak": ("max", "min"), "total": ("sum",),
                 "rms": ("sumsq",)}
#: The windows a statistic may cover: the whole run, after the initial transient, from the first corner
#: on, and (for a metric per corner) from its corner to the next.
WINDOWS = ("run", "after_transient", "from_first_corner", "corner")


@dataclass(frozen=True, eq=False)
class Statistic:
    """``scale`` times the ``query`` (a key of :data:`STATISTICS_OF`) of a monitor channel over a window.

    ``scale`` is a number, or ``"h"`` (the step: a sum of flags becomes a time).  A window without
    states gives ``missing`` (NaN, or None: null in metrics.json).
    """

    query: str
    channel: str
    window: str = "run"
    scale: float | str = 1.0
    missing: float | None = math.nan

    def __post_init__(self):
        if self.query not in STATISTICS_OF or self.window not in WINDOWS:
            raise ValueError(f"unknown query {self.query!r} or window {self.window!r}")

    def needs(self):
        """{statistic: (channel,)}: what the monitor must accumulate for this value."""
        return {statistic: (self.channel,) for statistic in STATISTICS_OF[self.query]}


@dataclass(frozen=True, eq=False)
class Value:
    """A value computed by ``function(run)`` from a :class:`auvsim.core.metrics.RunSummary` (what ended the
    run, its end, a limit from its parameters, ...), with the monitor statistics it reads."""

    function: object
    reads: dict = field(default_factory=dict)

    def needs(self):
        return dict(self.reads)


@dataclass(frozen=True, eq=False)
class Metric:
    """One metric (see the module's docstring).

    ``path`` may hold ``"{corner}"``: the metric is then one value per corner of the reference (its
    window from the corner to the next), and ``flat`` names a variable with a corner dimension.
    """

    path: tuple
    flat: str | None
    units: str
    description: str
    compute: Statistic | Value

    @property
    def per_corner(self):
        return "{corner}" in self.path
