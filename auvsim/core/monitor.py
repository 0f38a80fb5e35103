"""Online metrics: statistics of the step's auxiliary outputs, accumulated by the C loop at every step.

The metrics of a run (``auvsim.core.metrics``) need the largest error at each
corner, the peaks of the inputs and the time beyond the limits at every step,
not only at the recorded ones.  The compiled loop therefore accumulates, for
every accepted step and every channel of the step's auxiliary output
(``manifest.STEP_AUX``: det(I - G), the inputs, E, the velocity errors, the
regulated outputs, theta, the limit flags), the maximum, minimum, sum and sum
of squares, per *segment* of the horizon.  Segments start at step 0, at the
first step at or after every corner and at 100 s, so that every window the
metrics need is a union of whole segments.  The last accepted state (which
starts no accepted step) is added here, in Python, from the ``aux`` function:
the statistics then cover exactly the states a record of every step holds.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .. import manifest

#: Statistics per channel, in the order the C loop writes them.
STATISTICS = ("max", "min", "sum", "sumsq")
#: The initial transient that E_max_after_100s leaves out, s.
TRANSIENT_S = 100.0


def first_step_at(sc, t):
    """The first step index whose time t0 + k h is at or after ``t``."""
    steps = (t - sc.integrator.t_start) / sc.integrator.h
    return max(0, int(math.ceil(steps - 1e-9)))


class Monitor:
    """The accumulators of one run.

    Attributes
    ----------
    starts : ndarray (n_segments,)
        First step of every segment (float64, as the C loop reads them).
    stats : ndarray (n_segments, n_channels, 4)
    counts : ndarray (n_segments,)
    """

    def __init__(self, sc, statistics=None):
        h, t0 = sc.integrator.h, sc.integrator.t_start
        times = [t0 + TRANSIENT_S] + [t for _, t in sc.trajectory.corners]
        boundaries = {0} | {first_step_at(sc, t) for t in times if t > t0}
        self.starts = np.array(sorted(boundaries), dtype=float)
        self.aux = sc.layouts.step_aux
        self._set_ranges(statistic_ranges(self.aux.names, statistics))
        self.stats = np.where(self.accumulated, 0.0, np.nan)[None].repeat(len(self.starts), axis=0)
        self.counts = np.zeros(len(self.starts))
        self.h, self.t0 = h, t0
        self._masks = {}

    def _set_ranges(self, ranges):
        #: (4, 2): statistic k is accumulated for the channels ranges[k, 0] .. ranges[k, 1] - 1
        self.ranges = np.asarray(ranges, dtype=np.int64).reshape(len(STATISTICS), 2)
        channel = np.arange(len(self.aux))[:, None]
        #: (n_channels, 4): True where a statistic is accumulated (the others hold NaN)
        self.accumulated = (channel >= self.ranges[:, 0]) & (channel < self.ranges[:, 1])
        self._range_argument = self.ranges.ravel().astype(float)

    def buffers(self):
        """Copies for one rollout call, as its keyword arguments (``monitor_stats``, ``monitor_counts``,
        ``monitor_starts``, ``monitor_ranges``); committed with :meth:`commit` when the chunk is accepted."""
        return {"monitor_stats": self.stats.copy(), "monitor_counts": self.counts.copy(),
                "monitor_starts": self.starts, "monitor_ranges": self._range_argument}

    def commit(self, buffers):
        self.stats, self.counts = buffers["monitor_stats"], buffers["monitor_counts"]
        self._masks = {}

    def add(self, step, aux):
        """Add the auxiliary output ``aux`` of the state at ``step`` (non-finite channels are left out)."""
        segment = int(np.searchsorted(self.starts, step, side="right") - 1)
        block = self.stats[segment]
        finite = np.isfinite(aux)[:, None] & self.accumulated
        first = self.counts[segment] == 0
        f = finite[:, 0]
        block[f, 0] = aux[f] if first else np.maximum(block[f, 0], aux[f])
        f = finite[:, 1]
        block[f, 1] = aux[f] if first else np.minimum(block[f, 1], aux[f])
        f = finite[:, 2]
        block[f, 2] += aux[f]
        f = finite[:, 3]
        with np.errstate(over="ignore"):  # a huge final value (a diverging run) may overflow its square
            block[f, 3] += aux[f] ** 2
        self.counts[segment] += 1
        self._masks = {}

    # -- queries over a window [t_start, t_stop) (whole segments) -------------------------------
    def _step_at(self, t):
        """The first step at or after ``t`` (the segments start there: :func:`first_step_at`)."""
        if math.isinf(t):
            return t
        return max(0, int(math.ceil((t - self.t0) / self.h - 1e-9)))

    def _select(self, t_start=-math.inf, t_stop=math.inf):
        """The segments of the window that hold states (kept until the statistics change: the metrics
        ask for the same few windows many times)."""
        key = (t_start, t_stop)
        mask = self._masks.get(key)
        if mask is None:
            # in steps, so that a window between times off the step grid (a rounded corner) is whole segments
            upper = np.append(self.starts[1:], math.inf)
            mask = (self.starts >= self._step_at(t_start)) & (upper <= self._step_at(t_stop)) & (self.counts > 0)
            self._masks[key] = mask
        return mask

    def _channel(self, name, *statistics):
        c = self.aux.index(name)
        for statistic in statistics:
            if not self.accumulated[c, STATISTICS.index(statistic)]:
                raise ValueError(f"this run's monitor did not accumulate the {statistic} of {name} (it keeps only "
                                 "what the metrics need: auvsim.core.metrics.MONITOR_STATISTICS)")
        return c

    def has(self, name):
        """True when the run's auxiliary output has the channel ``name``."""
        return name in self.aux.names

    def maximum(self, name, **window):
        c = self._channel(name, "max")
        s = self._select(**window)
        return float(np.max(self.stats[s, c, 0])) if s.any() else None

    def minimum(self, name, **window):
        c = self._channel(name, "min")
        s = self._select(**window)
        return float(np.min(self.stats[s, c, 1])) if s.any() else None

    def peak(self, name, **window):
        """max |value| over the window."""
        c = self._channel(name, "max", "min")
        s = self._select(**window)
        if not s.any():
            return None
        return float(max(np.max(self.stats[s, c, 0]), -np.min(self.stats[s, c, 1])))

    def total(self, name, **window):
        c = self._channel(name, "sum")
        s = self._select(**window)
        return float(np.sum(self.stats[s, c, 2]))

    def rms(self, name, **window):
        c = self._channel(name, "sumsq")
        s = self._select(**window)
        n = float(np.sum(self.counts[s]))
        return math.sqrt(float(np.sum(self.stats[s, c, 3])) / n) if n else None

    # -- storage in a result dataset -------------------------------------------------------------
    def as_variables(self):
        """Variables for the result dataset (dimensions segment, channel, statistic).

        Only a monitor of every statistic is stored: a result's monitor is read back as one
        (:meth:`from_dataset`)."""
        if not self.accumulated.all():
            raise ValueError("this monitor accumulates only some statistics (a metrics-only run); a result "
                             "dataset stores the full monitor")
        return {
            "monitor_stats": (("segment", "channel", "statistic"), self.stats,
                              {"units": "mixed", "long_name": "max, min, sum and sum of squares of every step's "
                               "auxiliary output, per segment of the horizon (auvsim.core.monitor)"}),
            "monitor_count": (("segment",), self.counts, {"units": "1", "long_name": "states per segment"}),
            "segment_start_step": (("segment",), self.starts, {"units": "1", "long_name": "first step of the segment"}),
        }, {"channel": np.array(self.aux.names, dtype=object),
            "statistic": np.array(STATISTICS, dtype=object)}

    @classmethod
    def from_dataset(cls, ds):
        """The monitor stored in a result dataset (or None for a result without one)."""
        if "monitor_stats" not in ds:
            return None
        m = cls.__new__(cls)
        m.stats = ds["monitor_stats"].values
        m.counts = ds["monitor_count"].values
        m.starts = ds["segment_start_step"].values
        m.h, m.t0 = float(ds.attrs["h"]), float(ds.attrs["t_start"])
        m._masks = {}
        names = tuple(str(c) for c in ds["channel"].values)
        m.aux = manifest.family_layouts(ds.attrs.get("family", "paper")).step_aux
        if names != m.aux.names:
            raise ValueError(f"the result's monitor channels {names} are not this version's {m.aux.names}")
        m._set_ranges(statistic_ranges(names, None))  # a result's monitor holds every statistic
        return m


def statistic_ranges(channels, statistics=None):
    """The channel range (lo, hi) of every statistic, shape (4, 2).

    ``statistics``: None (every statistic of every channel), or a mapping from
    a statistic of :data:`STATISTICS` to the channel names it is needed for (a
    name ending in ``*`` stands for every channel it begins); each statistic is
    accumulated over the smallest range of channels that holds its names
    (none: an empty range), so that the compiled loop updates contiguous,
    vectorisable rows.  Names a layout does not have are left out.
    """
    if statistics is None:
        return np.array([[0, len(channels)]] * len(STATISTICS))
    unknown = set(statistics) - set(STATISTICS)
    if unknown:
        raise ValueError(f"unknown monitor statistics {sorted(unknown)}; allowed: {', '.join(STATISTICS)}")
    wanted = tuple(tuple(statistics.get(statistic, ())) for statistic in STATISTICS)
    return np.array(_ranges(tuple(channels), wanted))


@functools.lru_cache(maxsize=32)
def _ranges(channels, wanted):
    """:func:`statistic_ranges` of hashable arguments (every run of a campaign asks the same)."""
    out = []
    for names in wanted:
        hits = [c for c, name in enumerate(channels)
                if any(name.startswith(w[:-1]) if w.endswith("*") else name == w for w in names)]
        out.append((min(hits), max(hits) + 1) if hits else (0, 0))
    return tuple(out)
