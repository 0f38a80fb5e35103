"""Reference trajectories and their jets p_d, p_d', p_d'', p_d''' (docs/reference.md §2, §4).

Every reference maps an array of times to an ``(n, 12)`` array, the jet in the
order of the jet layout (``auvsim.manifest.JET``), evaluated in NumPy a chunk at a time
so that the generated code never needs regeneration for a new trajectory.
At a corner the jet is the one-sided jet of the piece that starts there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import libm
from ..manifest import JET

JET_SIZE = len(JET)
#: Slices of the derivative levels 0..3 of p_d in a jet row, each (x, y, z).
LEVEL = tuple(JET.slice(f"p_d{k}") for k in range(4))


#: Column of axis a (0, 1, 2 for x, y, z) of level k in a jet row: COLUMN[k][a].
COLUMN = tuple(tuple(range(s.start, s.stop)) for s in LEVEL)


def jet_output(n, out=None):
    """A zeroed ``(n, JET_SIZE)`` array to fill: ``out`` (a view the caller owns, e.g. the jet columns
    of the exogenous rows), or a new one."""
    if out is None:
        return np.zeros((n, JET_SIZE))
    out[...] = 0.0
    return out


class Reference:
    """Base class.  Subclasses implement :meth:`jet`."""

    #: (label, time) of the corners (switching points) of the reference.
    corners: tuple = ()

    def jet(self, t, out=None):
        """Return the ``(len(t), 12)`` jet at the times ``t`` (written into ``out`` if given)."""
        raise NotImplementedError

    def position(self, t):
        return self.jet(np.atleast_1d(np.asarray(t, dtype=float)))[:, LEVEL[0]]

    def discontinuity(self, t0, t1, spacing=None):
        """Where the reference is not continuous on [t0, t1] (a text), or None: between the points of
        :meth:`check_grid` the built-in references are smooth by construction.  ``spacing``: the loop's
        half step, the resolution of a numeric scan."""
        return None

    def check_grid(self, t0, t1, n=4001):
        """The times at which a scenario checks the reference: a grid of [t0, t1] and the corners."""
        grid = np.linspace(t0, t1, n)
        extra = [t for _, t in self.corners if t0 <= t <= t1]
        return np.concatenate([grid, extra]) if extra else grid

    def min_horizontal_speed(self, t0, t1, n=4001):
        """Smallest v_t = sqrt(xd'^2 + yd'^2) on :meth:`check_grid`.

        Returns (v_t_min, t_at_min).  The control law divides by v_t (Eq. 23).
        """
        t = self.check_grid(t0, t1, n)
        return slowest_horizontal_speed(t, self.jet(t))


def horizontal_speed(jet):
    """v_t = sqrt(xd'^2 + yd'^2) at every row of a jet."""
    rate = jet[:, LEVEL[1]]
    return np.hypot(rate[:, 0], rate[:, 1])


def slowest_horizontal_speed(t, jet):
    """(v_t_min, t_at_min) of a jet at the times ``t`` (:meth:`Reference.min_horizontal_speed`)."""
    return slowest_speed(t, horizontal_speed(jet))


def _dot(a, b):
    """The dot product of two 3-vectors, summed in order (np.dot hands it to a BLAS kernel chosen by the CPU)."""
    return float(a[0]) * float(b[0]) + float(a[1]) * float(b[1]) + float(a[2]) * float(b[2])


def slowest_speed(t, v_t):
    """(v_t_min, t_at_min) of the horizontal speeds ``v_t`` at the times ``t``."""
    i = int(np.argmin(v_t))
    return float(v_t[i]), float(t[i])


@dataclass(frozen=True)
class Helix(Reference):
    """x = xc + R sin(w t + phase), y = yc + R cos(w t + phase), z = z0 + climb t.

    The paper's spiral dive (Section 5) is Helix(R=100, w=0.01, climb=0.1).
    """

    center: tuple = (0.0, 0.0)
    radius: float = 100.0
    omega: float = 0.01
    climb: float = 0.1
    z0: float = 0.0
    phase: float = 0.0
    corners: tuple = ()

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        out = jet_output(t.size, out)
        a = self.omega * t + self.phase
        s, c = libm.sin(a), libm.cos(a)
        R, w = self.radius, self.omega
        (x0, y0, z0), (x1, y1, z1), (x2, y2, _), (x3, y3, _) = COLUMN
        out[:, x0], out[:, y0], out[:, z0] = self.center[0] + R * s, self.center[1] + R * c, self.z0 + self.climb * t
        out[:, x1], out[:, y1], out[:, z1] = R * w * c, -R * w * s, self.climb
        out[:, x2], out[:, y2] = -R * w**2 * s, -R * w**2 * c
        out[:, x3], out[:, y3] = -R * w**3 * c, R * w**3 * s
        return out


@dataclass(frozen=True)
class Waypoints(Reference):
    """A polyline through ``points`` at constant ``speed`` from ``t_start``.

    Each interior point is a corner.  Before the first and after the last
    point the first and last segments are extended at the same speed, so
    the speed never drops to zero.

    ``corner_radius`` > 0 rounds every interior corner into the circular arc
    of that radius tangent to both segments (docs/reference.md §4): the
    reference leaves the straight line ``R tan(phi / 2)`` before the point
    (``phi`` the turn angle), turns at ``speed / R`` and joins the next
    segment as far after it, at the same constant speed; the jet on an arc
    is that of uniform circular motion.  The corner's time is then the start
    of its arc (where p_d'' jumps; it jumps back at the arc's end), and the
    path, shorter than the polyline, reaches the later points earlier.  A
    radius whose arcs do not fit the segments is refused.
    """

    points: tuple = ()
    speed: float = 1.0
    t_start: float = 0.0
    labels: tuple = ()
    corner_radius: float = 0.0
    corners: tuple = field(init=False, default=())

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 2:
            raise ValueError("waypoints need at least two points of 3 coordinates")
        lengths = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(lengths <= 0):
            raise ValueError("consecutive waypoints must differ")
        if not (np.isfinite(self.corner_radius) and self.corner_radius >= 0):
            raise ValueError(f"corner_radius must be finite and >= 0, got {self.corner_radius}")
        dirs = np.diff(pts, axis=0) / lengths[:, None]
        labels = self.labels or tuple(f"p{i}" for i in range(len(pts)))
        pieces = _rounded_pieces(pts, dirs, lengths, self.corner_radius, labels)
        # piece k: (kind, start point or centre, a, b, path length); its start time from the lengths
        starts = self.t_start + np.concatenate([[0.0], np.cumsum([piece[4] for piece in pieces[:-1]])]) / self.speed
        times = self.t_start + np.concatenate([[0.0], np.cumsum(lengths) / self.speed])
        for array in (pts, times, dirs, starts):  # a built reference is shared (scenario._checked_base)
            array.setflags(write=False)
        object.__setattr__(self, "_pts", pts)
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_dirs", dirs)
        object.__setattr__(self, "_pieces", pieces)
        object.__setattr__(self, "_starts", starts)
        if self.corner_radius > 0:
            corners = tuple((piece[5], float(t)) for piece, t in zip(pieces, starts) if piece[0] == "arc")
        else:
            corners = tuple((labels[i], float(times[i])) for i in range(1, len(pts) - 1))
        object.__setattr__(self, "corners", corners)

    @property
    def times(self):
        """Times at which the points are reached (of the polyline; the rounded path passes beside the
        interior points)."""
        return self._times

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        out = jet_output(t.size, out)
        if self.corner_radius == 0:
            seg = np.clip(np.searchsorted(self._times, t, side="right") - 1, 0, len(self._dirs) - 1)
            vel = self.speed * self._dirs[seg]
            out[:, LEVEL[0]] = self._pts[seg] + vel * (t - self._times[seg])[:, None]
            out[:, LEVEL[1]] = vel
            return out
        which = np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0, len(self._pieces) - 1)
        v = self.speed
        for k in np.unique(which):
            mask = which == k
            kind, origin, a, b, _, _ = self._pieces[k]
            tau = (t[mask] - self._starts[k])[:, None]
            if kind == "line":  # origin + v tau a
                out[mask, LEVEL[0]] = origin + v * tau * a
                out[mask, LEVEL[1]] = v * a
            else:  # centre + R (cos w tau a + sin w tau b), w = v / R (a: centre to start, b: the direction there)
                R = self.corner_radius
                w = v / R
                c, s_ = libm.cos(w * tau), libm.sin(w * tau)
                out[mask, LEVEL[0]] = origin + R * (c * a + s_ * b)
                out[mask, LEVEL[1]] = v * (-s_ * a + c * b)
                out[mask, LEVEL[2]] = -v * w * (c * a + s_ * b)
                out[mask, LEVEL[3]] = -v * w * w * (-s_ * a + c * b)
        return out


def _rounded_pieces(pts, dirs, lengths, radius, labels):
    """Lines and arcs of a polyline whose interior corners are rounded to ``radius`` (0: lines only).

    Each piece is ``(kind, origin, a, b, length, label)``: a line from ``origin`` along the unit
    vector ``a``; an arc about the centre ``origin`` from ``origin + R a`` with the unit tangent ``b``
    there. Raises ValueError when the arcs do not fit between the points.
    """
    n = len(pts)
    cut = np.zeros(n)  # distance from each point at which its arc starts and ends
    turn = np.zeros(n)
    for i in range(1, n - 1):
        cosine = min(1.0, max(-1.0, _dot(dirs[i - 1], dirs[i])))
        turn[i] = math.acos(cosine)
        if radius > 0 and turn[i] > 1e-12:
            if np.pi - turn[i] < 1e-9:
                raise ValueError(f"corner_radius: the path turns back on itself at {labels[i]}")
            cut[i] = radius * math.tan(turn[i] / 2)
    for i in range(n - 1):
        if cut[i] + cut[i + 1] > lengths[i] * (1 + 1e-12):
            raise ValueError(f"corner_radius {radius:g} m: the arcs at {labels[i]} and {labels[i + 1]} need "
                             f"{cut[i] + cut[i + 1]:.3g} m of the {lengths[i]:.3g} m between them")
    pieces = []
    for i in range(n - 1):
        start = pts[i] + cut[i] * dirs[i]
        length = lengths[i] - cut[i] - cut[i + 1]
        pieces.append(("line", start, dirs[i], None, max(length, 0.0), labels[i]))
        j = i + 1
        if j < n - 1 and cut[j] > 0:
            tangent_in, tangent_out = dirs[i], dirs[j]
            toward = tangent_out - _dot(tangent_out, tangent_in) * tangent_in  # in the plane, normal to a
            toward /= math.sqrt(_dot(toward, toward))
            begin = pts[j] - cut[j] * tangent_in
            centre = begin + radius * toward
            pieces.append(("arc", centre, -toward, tangent_in, radius * turn[j], labels[j]))
    return pieces


@dataclass(frozen=True)
class Sequence(Reference):
    """Pieces switched at given start times: piece i holds on [starts[i], starts[i+1]).

    ``blends`` (one duration per switch, default none): the switch at ``starts[i]`` becomes a
    smooth transition over ``[starts[i] - T/2, starts[i] + T/2]``, ``p = p_prev + g(x) (p_next -
    p_prev)`` with the C3 step ``g = 35 x^4 - 84 x^5 + 70 x^6 - 20 x^7`` of :class:`ShapedStart`
    (each piece evaluated beyond its own interval), the jet by Leibniz's rule: the jet stays
    continuous through the switch.
    """

    starts: tuple = ()
    pieces: tuple = ()
    corners: tuple = ()
    blends: tuple = ()

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        which = np.clip(np.searchsorted(np.asarray(self.starts), t, side="right") - 1, 0, len(self.pieces) - 1)
        blending = self._blend_windows(t)
        if t.size and which.min() == which.max() and not blending:  # one piece (the usual chunk): no masks
            return self.pieces[which[0]].jet(t, out)
        out = jet_output(t.size, out)
        for i, piece in enumerate(self.pieces):
            mask = which == i
            if np.any(mask):
                out[mask] = piece.jet(t[mask])
        for i, mask in blending:
            out[mask] = _blended(self.pieces[i - 1], self.pieces[i], t[mask], self.starts[i], self.blends[i - 1])
        return out

    def _blend_windows(self, t):
        windows = []
        for i, duration in enumerate(self.blends, start=1):
            if duration > 0:
                mask = np.abs(t - self.starts[i]) < duration / 2
                if np.any(mask):
                    windows.append((i, mask))
        return windows


def smooth_step(x, T):
    """g(x) = 35 x^4 - 84 x^5 + 70 x^6 - 20 x^7 and its first three time derivatives (x = (t - t0) / T).

    The C3 step of the shaped start (:class:`ShapedStart`) and of the blended switches of
    :class:`Sequence`.  The powers from the third on are the C library's (:mod:`auvsim.libm`), as
    NumPy's ``x**k`` would compute them without SIMD; ``x**2`` is NumPy's exactly rounded square.
    """
    x = np.asarray(x, dtype=float)
    p = {k: libm.power(x, float(k)) for k in range(3, 8)}
    return (35 * p[4] - 84 * p[5] + 70 * p[6] - 20 * p[7],
            (140 * p[3] - 420 * p[4] + 420 * p[5] - 140 * p[6]) / T,
            (420 * x**2 - 1680 * p[3] + 2100 * p[4] - 840 * p[5]) / T**2,
            (840 * x - 5040 * x**2 + 8400 * p[3] - 4200 * p[4]) / T**3)


def _blended(before, after, t, switch, T):
    """The jet of ``before + g (after - before)`` over the window of length T centred on ``switch``."""
    a, b = before.jet(t), after.jet(t)
    g = smooth_step((t - switch + T / 2) / T, T)
    out = a.copy()
    binomial = ((1,), (1, 1), (1, 2, 1), (1, 3, 3, 1))
    for k in range(4):  # d^k/dt^k (g d) = sum_j C(k, j) g^(j) d^(k - j), d = after - before
        for j in range(k + 1):
            out[:, LEVEL[k]] += binomial[k][j] * g[j][:, None] * (b[:, LEVEL[k - j]] - a[:, LEVEL[k - j]])
    return out


#: Switching points a-f of Section 5 (corrected coordinates, docs/reference.md §1).
SECTION5_POINTS = (
    ("a", (-54.4, -84.0, 100.0)),
    ("b", (-104.4, -84.0, 100.0)),
    ("c", (-104.4, 66.0, 100.0)),
    ("d", (-154.4, 66.0, 100.0)),
    ("e", (-154.4, -84.0, 100.0)),
    ("f", (-204.4, -84.0, 100.0)),
    ("end", (-204.4, 66.0, 100.0)),
)


def section5_reference(corner_radius=0.0):
    """The corrected Section 5 reference (docs/reference.md §1): spiral dive, then the polyline a-f.

    The spiral ends 0.093 m from a (rounding in the paper): a harmless step at
    t = 1000 s, kept as the paper has it.  ``corner_radius`` > 0 rounds the
    right-angle corners b-f into arcs (:class:`Waypoints`; a departure from the
    paper for a vehicle that cannot turn on the spot, docs/remus100_study.md);
    a, where the spiral ends 33 deg off the first leg, becomes a smooth blend of
    the two (:class:`Sequence`) centred on t = 1000 s, long enough that its
    peak turn rate is the arcs' v / R: ``T = 35/16 R phi / v`` (31.5 s for
    R = 25 m; corner a's time is the blend's start).
    """
    spiral = Helix(center=(0.0, 0.0), radius=100.0, omega=0.01, climb=0.1)
    labels = tuple(label for label, _ in SECTION5_POINTS)
    line = Waypoints(points=tuple(p for _, p in SECTION5_POINTS), speed=1.0, t_start=1000.0, labels=labels,
                     corner_radius=corner_radius)
    if corner_radius == 0:
        return Sequence(starts=(-np.inf, 1000.0), pieces=(spiral, line), corners=(("a", 1000.0),) + line.corners)
    # a: the spiral's end turns 33 deg onto the first leg; blended so that the blend's peak turn rate,
    # max g' = 35/16 per T times the turn, is the arcs' v / R
    v_spiral, v_line = spiral.jet([1000.0])[0, LEVEL[1]], line.jet([1000.0])[0, LEVEL[1]]
    norms = math.sqrt(_dot(v_spiral, v_spiral)) * math.sqrt(_dot(v_line, v_line))
    turn = math.acos(_dot(v_spiral, v_line) / norms)
    blend = float(35 / 16 * corner_radius * turn / line.speed)
    corners = (("a", 1000.0 - blend / 2),) + line.corners
    return Sequence(starts=(-np.inf, 1000.0), pieces=(spiral, line), corners=corners, blends=(blend,))


class Expression(Reference):
    """x_d, y_d, z_d as expressions of t (text); the jet by SymPy differentiation.

    The text is parsed by :func:`auvsim.signals.expressions.parse`, which evaluates
    nothing and accepts only numbers, ``t``, ``pi``, arithmetic and a named set
    of functions (docs/reference.md §4).
    """

    def __init__(self, x, y, z, corners=()):
        import sympy as sp  # noqa: PLC0415  (only this reference needs SymPy at run time)

        from .expressions import check_finite, parse, to_numpy  # noqa: PLC0415

        t = sp.Symbol("t", real=True)
        self.source = (x, y, z)
        self.corners = tuple(corners)
        levels = [[e.diff(t, k) for e in (parse(text) for text in (x, y, z))] for k in range(4)]
        for level in levels:
            for e in level:
                check_finite(e)
        self._levels = levels
        self._funcs = [[to_numpy(e) for e in level] for level in levels]

    def discontinuity(self, t0, t1, spacing=None):
        """SymPy's proof (:func:`auvsim.signals.expressions.discontinuity`, one deadline for the three
        axes), then a scan at ``spacing`` (the loop's half step) for a pole that SymPy did not decide: between
        two samples the position moved against the direction its rate gives at both (an odd pole such as
        tan's; a smooth reference would have to turn twice within half a step)."""
        import time  # noqa: PLC0415

        from .expressions import CONTINUITY_DEADLINE_S, discontinuity  # noqa: PLC0415

        started = time.perf_counter()
        for axis, e, text in zip("xyz", self._levels[0], self.source):
            left = CONTINUITY_DEADLINE_S - (time.perf_counter() - started)
            found = discontinuity(e, t0, t1, deadline_s=max(left, 0.05))
            if found:
                return f"{axis} = {text!r} {found}"
        return self._pole_between_samples(t0, t1, spacing)

    #: The most samples of the scan (a horizon of more rows is scanned coarser).
    SCAN_SAMPLES = 2_000_000

    def _pole_between_samples(self, t0, t1, spacing):
        n = self.SCAN_SAMPLES if spacing is None else min(self.SCAN_SAMPLES, int((t1 - t0) / spacing) + 1)
        for first in range(0, n, 200_000):  # in blocks, to bound the memory
            t = t0 + (t1 - t0) * np.arange(first, min(n, first + 200_001)) / max(n - 1, 1)
            with np.errstate(all="ignore"):
                for axis, (f, rate), text in zip("xyz", zip(self._funcs[0], self._funcs[1]), self.source):
                    p = _real(f(t), t.shape)
                    v = _real(rate(t), t.shape)
                    against = (np.sign(v[:-1]) == np.sign(v[1:])) & (np.sign(np.diff(p)) == -np.sign(v[:-1])) \
                        & (v[:-1] != 0)
                    if against.any():
                        k = int(np.flatnonzero(against)[0])
                        return (f"{axis} = {text!r} has a pole between t = {t[k]:.6g} s and {t[k + 1]:.6g} s, or "
                                "changes faster than the loop's half step samples it (it jumps against its own rate)")
        return None

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        out = jet_output(t.size, out)
        with np.errstate(all="ignore"):  # overflow or a pole gives inf / nan, which the scenario rejects
            for k, fs in enumerate(self._funcs):
                for axis, f in enumerate(fs):
                    out[:, COLUMN[k][axis]] = _real(f(t), t.shape)
        return out


def _real(value, shape):
    """A real array of ``shape``: complex values (a root of a negative number) become NaN."""
    value = np.asarray(value)
    if np.iscomplexobj(value):
        value = np.where(np.imag(value) == 0, np.real(value), np.nan)
    return np.broadcast_to(value.astype(float), shape)


@dataclass(frozen=True)
class ShapedStart(Reference):
    """A reference that starts at the vehicle and blends onto ``base`` over ``duration``.

    p_d*(t) = p_d(t) + (p0 - p_d(t0)) s((t - t0) / T), with s = 1 - (35 x^4 -
    84 x^5 + 70 x^6 - 20 x^7) on [0, 1] and 0 after: s and its first three
    derivatives are continuous, so the jet the law needs stays continuous.
    Reference shaping of the initial transient: a departure from the paper
    (docs/default_scenario.md, D6).
    """

    base: Reference = None
    start: tuple = (0.0, 0.0, 0.0)
    duration: float = 60.0
    t0: float = 0.0
    corners: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "corners", self.base.corners)

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        return self.add_blend(t, self.base.jet(t, out))

    def blends_at(self, t):
        """True at the times that the blend changes (the others are the base reference's)."""
        return (np.asarray(t, dtype=float) - self.t0) < self.duration

    def blend_weights(self, t):
        """The weights 1 - s and -s', -s'', -s^(3) at the times ``t``, shape (len(t), 4), C-contiguous
        (one row per time, as the compiled loop reads them): they do not depend on the start, so
        that runs from different starts can share them."""
        t = np.asarray(t, dtype=float)
        T = self.duration
        x = np.clip((t - self.t0) / T, 0.0, 1.0)
        inside = ((t - self.t0) < T).astype(float)
        g0, g1, g2, g3 = smooth_step(x, T)
        g1, g2, g3 = g1 * inside, g2 * inside, g3 * inside
        return np.ascontiguousarray(np.stack([1 - g0, -g1, -g2, -g3], axis=1))

    def blend_offset(self):
        """p0 - p_d(t0): the start's offset from the base reference, which the blend carries off."""
        return np.asarray(self.start, dtype=float) - self.base.jet([self.t0])[0, LEVEL[0]]

    def add_blend(self, t, out, weights=None):
        """Add the blend to ``out``, the base reference's jet at the times ``t``; return ``out``.

        Rows at or after the blend's end are the base reference itself and are
        left as they are.  ``weights``: :meth:`blend_weights` at ``t``, when the
        caller has them.
        """
        inside = np.flatnonzero(self.blends_at(t))
        if not inside.size:
            return out  # after the blend: the base reference itself
        weights = self.blend_weights(t[inside]) if weights is None else np.asarray(weights)[inside]
        if inside[-1] - inside[0] + 1 == inside.size:  # a run of rows (times in order): a view, in place
            add_blend_rows(out[inside[0]:inside[-1] + 1], weights, self.blend_offset())
        else:
            out[inside] = add_blend_rows(out[inside], weights, self.blend_offset())
        return out


def add_blend_rows(jet, weights, offset):
    """Add the shaped start to the rows of ``jet`` in place: level k gets ``weights[:, k]`` times
    ``offset`` (:meth:`ShapedStart.add_blend`).  The compiled loop adds a split chunk's blend with the
    same products and sums (``exo_fill`` in ``_loop_common.h``), so the rows agree bit for bit."""
    for k in range(weights.shape[1]):
        jet[:, LEVEL[k]] += np.outer(weights[:, k], offset)
    return jet
