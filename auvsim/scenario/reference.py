"""[reference]: the reference trajectory, one settings class per type (docs/reference.md), and its checks.

A built reference is checked on a grid of the horizon (finite with its first three derivatives,
v_t > 0: the law divides by it, Eq. 23).  The base reference (without the shaped start) and its
checks are shared by every scenario of the same settings and horizon (a small cache: the runs of a
campaign build the same reference thousands of times); the rows that a shaped start changes are
checked per scenario.
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import checks
from ..checks import NONNEGATIVE, POSITIVE, number, setting, vector
from ..signals import references

#: The longest initial_blend_time [s]: a year (its derivatives scale as 1/T, 1/T^2, 1/T^3).
MAX_BLEND_TIME = 3.2e7


@dataclass(frozen=True)
class ReferenceSettings:
    """[reference]: keys common to every type (docs/reference.md)."""

    SECTION: ClassVar[str] = "reference"
    type: str = setting("section5", checks.STRING, doc="section5 | helix | waypoints | expression")
    # at most a year: the blend's third derivative scales as 1/T^3 (1e308 s overflowed)
    initial_blend_time: float = setting(0.0, number(lo=0.0, hi=MAX_BLEND_TIME), "s",
                                        "> 0: start at the vehicle and blend onto the reference")
    corner_radius: float = setting(0.0, number(**NONNEGATIVE), "m",
                                   "> 0: the corners of section5 and waypoints rounded into arcs of this radius "
                                   "(docs/reference.md §4)")

    def build(self, where):
        """The :class:`~auvsim.signals.references.Reference` these settings describe."""
        raise NotImplementedError

    def check(self, where):
        if self.corner_radius > 0 and self.type not in ("section5", "waypoints"):
            where.at("corner_radius").fail(f"is {self.corner_radius:g} m, but a {self.type} reference has no corners "
                                           "to round", "0 (or type section5 or waypoints)")


@dataclass(frozen=True)
class Section5Reference(ReferenceSettings):
    """type = "section5": the paper's spiral dive and five corners, corrected (docs/reference.md §1)."""

    def build(self, where):
        try:
            return references.section5_reference(self.corner_radius)
        except ValueError as exc:
            where.at("corner_radius").fail(str(exc), "at most 25 m (the shortest legs are 50 m)")


@dataclass(frozen=True)
class HelixReference(ReferenceSettings):
    """type = "helix": x = xc + R sin(w t + phase), y = yc + R cos(w t + phase), z = z0 + climb t."""

    type: str = setting("helix", checks.STRING)
    center: tuple = setting((0.0, 0.0), vector(2), "m", "centre (x, y)")
    radius: float = setting(100.0, number(**POSITIVE), "m", "radius")
    omega: float = setting(0.01, number(), "rad/s", "angular rate")
    climb: float = setting(0.1, number(), "m/s", "dive rate (z down)")
    z0: float = setting(0.0, number(), "m", "depth at t = 0")
    phase: float = setting(0.0, number(), "rad", "phase at t = 0")

    def build(self, where):
        return references.Helix(center=self.center, radius=self.radius, omega=self.omega, climb=self.climb,
                                z0=self.z0, phase=self.phase)


@dataclass(frozen=True)
class WaypointsReference(ReferenceSettings):
    """type = "waypoints": a polyline at constant speed; every interior point is a corner."""

    type: str = setting("waypoints", checks.STRING)
    points: tuple = setting(None, checks.optional(checks.points), "m", "[x, y, z] points, at least two",
                            required=True)
    speed: float = setting(1.0, number(**POSITIVE), "m/s", "speed along the polyline")
    t_start: float = setting(0.0, number(), "s", "time at the first point")
    labels: tuple = setting(None, checks.optional(checks.strings), "", "a label per point")

    def check(self, where):
        if self.points is None:
            where.at("points").fail("missing: waypoints need a list of [x, y, z] points")
        if self.labels and len(self.labels) != len(self.points):
            where.at("labels").fail(f"has {len(self.labels)} labels for {len(self.points)} points")

    def build(self, where):
        try:
            return references.Waypoints(points=self.points, speed=self.speed, t_start=self.t_start,
                                        labels=tuple(self.labels or ()), corner_radius=self.corner_radius)
        except ValueError as exc:
            where.at("corner_radius" if str(exc).startswith("corner_radius") else "points").fail(str(exc))


def _expression_of_t(value, where):
    """An expression of t (text), parsed without evaluating anything (auvsim.signals.expressions)."""
    from ..signals import expressions  # noqa: PLC0415  (SymPy is imported only where expressions are used)

    checks.STRING(value, where)
    try:
        expressions.parse(value)
    except expressions.ExpressionError as exc:
        shown = value if len(value) <= 60 else value[:57] + "..."
        where.fail(f"{shown!r} {exc}")
    return value


_expression_of_t.describe = lambda: "an expression of t"


@dataclass(frozen=True)
class ExpressionReference(ReferenceSettings):
    """type = "expression": x, y, z as expressions of t; the jet by symbolic differentiation."""

    type: str = setting("expression", checks.STRING)
    x: str = setting(None, checks.optional(_expression_of_t), "m", "x_d(t)", required=True)
    y: str = setting(None, checks.optional(_expression_of_t), "m", "y_d(t)", required=True)
    z: str = setting(None, checks.optional(_expression_of_t), "m", "z_d(t)", required=True)
    corner_times: tuple = setting(None, checks.optional(checks.numbers_list), "s", "times to treat as corners")

    def check(self, where):
        super().check(where)
        missing = [k for k in "xyz" if getattr(self, k) is None]
        if missing:
            where.at(missing[0]).fail("missing: an expression of t is needed for each of x, y, z")

    def build(self, where):
        try:
            return references.Expression(self.x, self.y, self.z,
                                         corners=tuple((f"t={t:g}", t) for t in self.corner_times or ()))
        except ValueError as exc:  # ExpressionError; the checker parsed the same text already
            where.at("type").fail(f"expression reference cannot be built: {exc}")


#: [reference] type -> its settings class.
REFERENCE_TYPES = {"section5": Section5Reference, "helix": HelixReference, "waypoints": WaypointsReference,
                   "expression": ExpressionReference}



#: Built base references (without the shaped start) and their checks on the check grid, by settings
#: and horizon: the runs of a campaign share them whatever their vehicle, gains or start.  References
#: are immutable; a few entries (a campaign over a few references) are kept.
_BASE_CACHE_ENTRIES = 16
_base_cache = {}
_base_lock = threading.Lock()


@dataclass(frozen=True)
class _CheckedBase:
    """A base reference, its check grid, whether each grid row of its jet is finite, and v_t there."""

    reference: references.Reference
    grid: np.ndarray
    finite: np.ndarray
    v_t: np.ndarray
    jet: np.ndarray


def _checked_base(settings, t0, t1, where, h=None):
    key = (dataclasses.replace(settings, initial_blend_time=0.0), t0, t1, h)
    with _base_lock:
        hit = _base_cache.get(key)
    if hit is not None:
        return hit
    reference = settings.build(where)  # a bad setting raises here, naming this scenario: nothing is kept
    found = reference.discontinuity(t0, t1, spacing=None if h is None else h / 2)
    if found:  # between two points of the check grid, where the loop would step across it
        where.at("type").fail(f"the reference: {found}", f"a reference continuous over [{t0:g}, {t1:g}] s")
    grid = reference.check_grid(t0, t1)
    jet = reference.jet(grid)
    hit = _CheckedBase(reference, grid, np.all(np.isfinite(jet), axis=1), references.horizontal_speed(jet), jet)
    for array in (hit.grid, hit.finite, hit.v_t, hit.jet):
        array.setflags(write=False)
    with _base_lock:
        if len(_base_cache) >= _BASE_CACHE_ENTRIES:
            _base_cache.pop(next(iter(_base_cache)))
        _base_cache[key] = hit
    return hit


def build_trajectory(sc, where):
    """The reference of ``sc`` (with its shaped start), checked on its grid: finite with its first three
    derivatives, and v_t > 0 (Eq. 23 divides by it).  The base reference's checks are shared (cached);
    the grid rows that the shaped start changes are checked per scenario."""
    base = _checked_base(sc.reference, sc.integrator.t_start, sc.integrator.t_final, where, sc.integrator.h)
    reference, grid, finite, v_t = base.reference, base.grid, base.finite, base.v_t
    if sc.reference.initial_blend_time > 0:
        reference = references.ShapedStart(base=reference, start=tuple(sc.initial.position),
                                           duration=sc.reference.initial_blend_time, t0=sc.integrator.t_start)
        # the blend is added row by row, so the blended rows are those the whole blended jet holds
        inside = np.flatnonzero(reference.blends_at(grid))
        if inside.size:
            blended = reference.add_blend(grid[inside], base.jet[inside].copy())
            finite, v_t = finite.copy(), v_t.copy()
            finite[inside] = np.all(np.isfinite(blended), axis=1)
            v_t[inside] = references.horizontal_speed(blended)
    bad = ~finite
    if bad.any():
        where.at("type").fail(f"the reference or one of its first three derivatives is not finite at "
                              f"t = {grid[bad][0]:g} s (overflow, a pole or the root of a negative number)",
                              "a reference that is finite over the whole horizon")
    v_min, t_min = references.slowest_speed(grid, v_t)  # on the same grid
    if not np.isfinite(v_min) or v_min < 1e-6:
        where.at("type").fail(
            f"horizontal reference speed v_t = sqrt(xd'^2 + yd'^2) is {v_min:.3g} m/s at t = {t_min:g} s; "
            "the law divides by v_t (Eq. 23)", "a reference with v_t > 0 at every time")
    return reference
