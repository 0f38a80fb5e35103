"""What the run page draws of the recorded samples: the decimation, bounded whatever the length of the run.

A 1600-s run recorded every step has 160 001 samples per variable.  Each
time-series curve of the page is drawn with at most :data:`MAX_POINTS`
points: the samples are cut into bins and the minimum and maximum of each
bin are kept (:func:`minmax_indices`), so no peak is lost; the bins are
smaller from :data:`CORNER_BEFORE_S` before to :data:`CORNER_AFTER_S` after
each corner.  The 3-D path keeps every k-th sample (at most
:data:`MAX_PATH_POINTS`) and the corners (:func:`stride_indices`); the
corner panels every k-th sample of their window (at most
:data:`MAX_CORNER_POINTS`).  :class:`Decimation` is what was done, as the
page states it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Points per time-series curve (min/max of bins of recorded samples).
MAX_POINTS = 4000
#: Points of the 3-D path and of the reference drawn with it.
MAX_PATH_POINTS = 4000
#: Points per curve of a corner panel.
MAX_CORNER_POINTS = 800
#: Corner panels span from this many seconds before each corner ...
CORNER_BEFORE_S = 10.0
#: ... to this many after.
CORNER_AFTER_S = 30.0


@dataclass(frozen=True)
class Decimation:
    """How the recorded samples were thinned for display (stated on the page).

    Attributes
    ----------
    samples : int
        Recorded samples per variable.
    bin : int
        Samples per bin of a time-series curve (1: every sample drawn) ...
    corner_bin : int
        ... and near the corners (from ``CORNER_BEFORE_S`` before to ``CORNER_AFTER_S`` after).
    points : int
        The largest number of points of a time-series curve.
    path_step : int
        Every ``path_step``-th sample is drawn in the 3-D path (plus the corners).
    path_points : int
    corner_step : int
        Every ``corner_step``-th sample is drawn in a corner panel (0: no corner panels).
    dt : float
        Seconds between recorded samples.
    """

    samples: int
    bin: int
    corner_bin: int
    points: int
    path_step: int
    path_points: int
    corner_step: int
    dt: float

    def sentences(self):
        """The statement of the page (and of ``auvsim report``'s summary line), as a list of sentences."""
        dt = self.dt
        out = [f"Recorded: {self.samples:,} samples per variable, every {_seconds(dt)}."]
        if self.bin > 1:
            near = (f"; from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after each corner, of every bin of "
                    f"{self.corner_bin:,} ({_seconds(self.corner_bin * dt)})" if self.corner_bin != self.bin else "")
            out.append(f"Time series: each curve shows the minimum and the maximum of every bin of {self.bin:,} "
                       f"samples ({_seconds(self.bin * dt)}){near}; at most {self.points:,} points per curve, "
                       "so that no peak is lost.")
        else:
            out.append("Time series: every recorded sample.")
        out.append(f"3-D path: {_every(self.path_step)}"
                   + (f" ({_seconds(self.path_step * dt)})" if self.path_step > 1 else "")
                   + f" and the corners, {self.path_points:,} points.")
        if self.corner_step:
            out.append(f"Corner panels: {_every(self.corner_step)}"
                       + (f" ({_seconds(self.corner_step * dt)})" if self.corner_step > 1 else "")
                       + f" from {CORNER_BEFORE_S:g} s before to {CORNER_AFTER_S:g} s after each corner.")
        return out


def _seconds(s):
    """'0.01 s'."""
    return f"{s:.3g} s"


def _every(k):
    """'every 41st sample'."""
    if k == 1:
        return "every recorded sample"
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"every {k:,}{suffix} sample"


def _minmax(values, offset, max_points):
    """Indices (from ``offset``) of the minimum and maximum of every bin of ``values``; the bin size."""
    n = values.size
    if n <= max_points:
        return offset + np.arange(n), 1
    size = math.ceil(2 * n / max(2, max_points - 2))
    m = n // size
    body = values[: m * size].reshape(m, size)
    finite = np.isfinite(body)
    lo = np.where(finite, body, np.inf).argmin(axis=1)  # an all-NaN bin gives its first sample: a gap stays
    hi = np.where(finite, body, -np.inf).argmax(axis=1)
    base = np.arange(m) * size
    idx = [base + lo, base + hi, [0, n - 1]]
    rest = values[m * size:]
    if rest.size and np.isfinite(rest).any():
        idx.append(m * size + np.array([np.nanargmin(rest), np.nanargmax(rest)]))
    return offset + np.unique(np.concatenate(idx)), size


def minmax_indices(values, max_points, fine=(), fine_share=0.6):
    """Indices of the samples that keep the shape of ``values`` in about ``max_points`` points.

    The samples are cut into bins, and in each the samples of its minimum
    and of its maximum are kept (in time order), so no peak is lost.  The
    spans ``fine`` (index ranges ``(a, b)``, e.g. around the corners) get
    ``fine_share`` of the points and so smaller bins than the rest.

    Returns
    -------
    (ndarray of int, int, int)
        The sorted indices, the bin size outside ``fine`` and inside it (1: every sample).
    """
    values = np.asarray(values, dtype=float)
    n = values.size
    if n <= max_points:
        return np.arange(n), 1, 1
    mask = np.zeros(n, dtype=bool)
    for a, b in fine:
        mask[max(0, a):min(n, b)] = True
    n_fine = int(mask.sum())
    if n_fine == 0 or n_fine == n:
        idx, size = _minmax(values, 0, max_points)
        return idx, size, size
    edges = np.flatnonzero(np.diff(np.r_[False, mask, False]))  # starts and stops of the fine runs
    runs = list(zip(edges[::2], edges[1::2]))
    coarse_points = int(max_points * (1 - fine_share))
    fine_points = max_points - coarse_points
    parts, sizes = [], {True: 1, False: 1}
    starts = [0] + [b for _, b in runs]
    stops = [a for a, _ in runs] + [n]
    for a, b in zip(starts, stops):  # coarse pieces, each its share of the coarse points
        if b > a:
            i, size = _minmax(values[a:b], a, max(4, round(coarse_points * (b - a) / (n - n_fine))))
            parts.append(i)
            sizes[False] = max(sizes[False], size)
    for a, b in runs:
        i, size = _minmax(values[a:b], a, max(4, round(fine_points * (b - a) / n_fine)))
        parts.append(i)
        sizes[True] = max(sizes[True], size)
    return np.unique(np.concatenate(parts)), sizes[False], sizes[True]


def stride_indices(n, max_points, keep=()):
    """Every k-th of ``n`` samples (at most about ``max_points``), the last one and ``keep``.

    Returns
    -------
    (ndarray of int, int)
        The sorted indices and k.
    """
    step = max(1, math.ceil(n / max_points))
    idx = np.unique(np.concatenate([np.arange(0, n, step), [n - 1], np.asarray(keep, dtype=int)]))
    return idx, step
