"""Scenarios: TOML files (or dicts) validated into typed, frozen sections.

A scenario names everything a run needs: vehicle, controller (law variant,
regulator, gains), reference, initial state, disturbances, limits,
integrator, events and output.  Each TOML section is one frozen dataclass
below, its keys declared with :func:`auvsim.checks.setting` (default,
checker, unit, description, and the layout entries the value sets).  Every
key defaults to the faithful paper scenario (``paper_exact``: the values of
the paper's Section 5 as corrected in docs/model.md §4 and docs/law.md §8),
so a file need only say what it changes.  Invalid input raises
:class:`~auvsim.exceptions.ScenarioError` naming the file, the key, what is
wrong and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import threading
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import ClassVar

import numpy as np

from derivation import remus100_parameters

from .. import checks, manifest
from ..checks import NONNEGATIVE, POSITIVE, Where, number, setting, vector
from ..exceptions import ScenarioError
from ..signals import references

_LAW = manifest.law_option_values()
#: Largest step count of a run (step * h stays exact in float64).
MAX_STEPS = 2**53
#: The options whose first value is the paper's own law (the others choose between compared laws).
_PAPER_OPTIONS = ("derivatives", "rate_error", "position_coupling", "velocity_feedforward", "virtual_velocity_limit")


def _law_option(name, doc):
    return setting(_LAW[name][0], checks.choice(_LAW[name]), doc=doc)


def _axes(prefix, axes="uqr"):
    return tuple(f"{prefix}_{a}" for a in axes)


def _mass(default, doc):
    return setting(default, number(**POSITIVE), "kg", doc)


def _inertia(default, doc):
    return setting(default, number(**POSITIVE), "kg m^2", doc)


def _damping(default, unit, doc):
    return setting(default, number(**NONNEGATIVE), unit, doc)


# --- sections ------------------------------------------------------------------
@dataclass(frozen=True)
class ScenarioInfo:
    """[scenario]: name and description."""

    SECTION: ClassVar[str] = "scenario"
    name: str = setting("unnamed", checks.STRING, doc="name shown in outputs")
    description: str = setting("", checks.STRING, doc="one line on what the scenario is")
    base: str = setting(None, checks.optional(checks.STRING), "",
                        "a built-in name or a TOML path (relative to this file) whose values this file changes")
    seed: int = setting(0, number(lo=0, hi=2**63 - 1, integer=True), "",
                        "seed of the scenario's random processes (numpy.random.SeedSequence)")


@dataclass(frozen=True)
class Vehicle:
    """[vehicle]: Eq. (4) parameters, d_ii = linear + quadratic |.| (docs/model.md §3-4)."""

    SECTION: ClassVar[str] = "vehicle"
    m11: float = _mass(215.0, "surge mass incl. added mass")
    m22: float = _mass(265.0, "sway mass incl. added mass")
    m33: float = _mass(265.0, "heave mass incl. added mass (m - Z_wdot; Eq. 4 misprints N_rdot)")
    m55: float = _inertia(80.0, "pitch inertia incl. added inertia")
    m66: float = _inertia(80.0, "yaw inertia incl. added inertia")
    X_u: float = _damping(70.0, "kg/s", "linear surge damping")
    X_uu: float = _damping(100.0, "kg/m", "quadratic surge damping")
    Y_v: float = _damping(100.0, "kg/s", "linear sway damping")
    Y_vv: float = _damping(200.0, "kg/m", "quadratic sway damping")
    Z_w: float = _damping(100.0, "kg/s", "linear heave damping")
    Z_ww: float = _damping(200.0, "kg/m", "quadratic heave damping")
    M_q: float = _damping(50.0, "kg m^2/s", "linear pitch damping")
    M_qq: float = _damping(100.0, "kg m^2", "quadratic pitch damping")
    N_r: float = _damping(50.0, "kg m^2/s", "linear yaw damping")
    N_rr: float = _damping(100.0, "kg m^2", "quadratic yaw damping")
    W_GM: float = setting(
        36.3, number(), "N m", "rho g Nabla GM_L, pitch restoring (an assumption: docs/model.md §4)")
    m: float = _mass(185.0, "rigid-body mass (Section 5): the inertia of the water's acceleration in a current")


# --- the plant: the paper's vehicle or the REMUS 100 (docs/remus100.md) -------------------------------
_REMUS_ACTUATORS = remus100_parameters.actuator_values()
_REMUS_PARAMS = remus100_parameters.values()


def _remus100_parameters(value, where):
    """[plant.parameters]: REMUS 100 parameters that differ from derivation/remus100_parameters.py."""
    if not isinstance(value, dict):
        where.fail(f"expected a table of REMUS 100 parameters, got {value!r}")
    out = {}
    for key, v in value.items():
        if key not in _REMUS_PARAMS:
            where.at(key).fail("is not a REMUS 100 parameter", ", ".join(_REMUS_PARAMS))
        out[key] = number()(v, where.at(key))
    return out


_remus100_parameters.describe = lambda: "a table of REMUS 100 parameters (derivation/remus100_parameters.py)"


def _remus_setting(names, unit, doc, degrees=False, allow_inf=False):
    """A [plant] actuator setting: default from derivation/remus100_parameters.py ACTUATORS."""
    values = tuple(_REMUS_ACTUATORS[n] for n in names)
    check = number(allow_inf=allow_inf, **POSITIVE) if len(names) == 1 else vector(len(names), allow_inf=allow_inf,
                                                                                   **POSITIVE)
    source = "; ".join(f"{n}: {remus100_parameters.ACTUATORS[n][2]}" for n in names)
    return setting(values[0] if len(names) == 1 else values, check, unit, f"{doc} ({source})", params=names,
                   to_vector=np.deg2rad if degrees else None)


@dataclass(frozen=True)
class Plant:
    """[plant]: the vehicle the law drives: the paper's ([vehicle]) or the REMUS 100 (docs/remus100.md).

    For ``model = "remus100"`` the controller's model is the paper's 5-DOF model derived from the
    six-DOF one at ``model_speed`` (docs/remus100.md §6), changed by [controller.model]; the actuator
    keys are used by ``inputs = "fins"`` (docs/remus100.md §5.3).
    """

    SECTION: ClassVar[str] = "plant"
    model: str = setting(_LAW["plant"][0], checks.choice(_LAW["plant"]), "",
                         "paper: the 5-DOF vehicle of Eq. (3)-(4), [vehicle] | remus100: the REMUS 100 six-DOF plant")
    inputs: str = setting(_LAW["inputs"][0], checks.choice(_LAW["inputs"]), "",
                          "forces: ideal generalised forces | fins: propeller, stern planes and rudder (remus100)")
    model_speed: float = setting(1.0, number(**POSITIVE), "m/s",
                                 "forward speed U0 of the 5-DOF model derived for the controller (remus100)")
    parameters: dict = setting(None, checks.optional(_remus100_parameters), "",
                               "REMUS 100 parameters that differ from derivation/remus100_parameters.py")
    shaft_speed_max: float = _remus_setting(("n_max",), "rpm", "propeller: largest |n|")
    fin_angle_max_deg: tuple = _remus_setting(("delta_s_max", "delta_r_max"), "deg",
                                              "stern planes, rudder: largest |delta|", degrees=True)
    shaft_rate_max: float = _remus_setting(("n_rate_max",), "rpm/s", "propeller: largest |n'|", allow_inf=True)
    fin_rate_max_deg: tuple = _remus_setting(("delta_s_rate_max", "delta_r_rate_max"), "deg/s",
                                             "stern planes, rudder: largest |delta'|", degrees=True, allow_inf=True)
    shaft_time_constant: float = _remus_setting(("T_n",), "s", "propeller: first-order lag")
    fin_time_constant: tuple = _remus_setting(("T_delta_s", "T_delta_r"), "s", "stern planes, rudder: first-order lag")

    def check(self, where):
        if self.model == "paper" and self.inputs != "forces":
            where.at("inputs").fail(f"is {self.inputs!r}, but the paper's vehicle has generalised forces only",
                                    "forces (or model = \"remus100\")")

    def remus100_values(self):
        """The REMUS 100 run-time parameters (name -> float): the documented values with ``parameters``."""
        return {**_REMUS_PARAMS, **(self.parameters or {})}


def _vehicle_overrides(value, where):
    """[controller.model]: some [vehicle] keys, for the controller's internal model only."""
    if not isinstance(value, dict):
        where.fail(f"expected a table of vehicle parameters, got {value!r}")
    given = checks.parse_section(Vehicle, value, where)
    return {k: getattr(given, k) for k in value}


_vehicle_overrides.describe = lambda: "a table of [vehicle] keys"


@dataclass(frozen=True)
class Controller:
    """[controller]: law structure, gains and regulator constants (docs/law.md §8-9)."""

    SECTION: ClassVar[str] = "controller"
    virtual_rates: str = _law_option("virtual_rates", "Eq. 23 (eq23) or Xu et al.'s Eq. 47 (eq47)")
    cross_terms: str = _law_option("cross_terms", "corrected pairing (Eq. 27) or Eq. 29 as printed")
    regulator: str = _law_option("regulator", "shunting model Eq. 28 (bio) or (B/A) e (linear)")
    derivatives: str = _law_option("derivatives", "q_d', r_d' exact (implicit law) or command-filtered")
    rate_error: str = _law_option("rate_error", "e_q = q - q_d (virtual) or q - x_f (filter_output)")
    position_coupling: str = _law_option("position_coupling", "cross terms e_i (raw) or e_i / e (normalized)")
    velocity_feedforward: str = _law_option("velocity_feedforward", "-v, +w of Eq. 17 (sway_heave) or none")
    k: tuple = setting((2.0, 0.5, 1.0, 0.5, 0.5), vector(5, **POSITIVE), "", "k1..k5 (k5 not printed: assumed)",
                       params=("k1", "k2", "k3", "k4", "k5"))
    c: tuple = setting((0.5, 0.1, 0.1), vector(3, **POSITIVE), "", "estimator weights c_u, c_q, c_r",
                       params=_axes("c"))
    sigma: tuple = setting((0.0, 0.0, 0.0), vector(3, **NONNEGATIVE), "1/s", "estimator leakage",
                           params=_axes("sigma"))
    A: tuple = setting((12.0, 14.5, 14.0), vector(3, **POSITIVE), "1/s", "shunting decay rates A_j",
                       params=_axes("A"))
    B: tuple = setting((10.0, 9.0, 9.5), vector(3, **POSITIVE), "", "shunting upper bounds B_j", params=_axes("B"))
    D: tuple = setting((10.0, 9.0, 9.5), vector(3, **POSITIVE), "", "shunting lower bounds D_j (= B_j)",
                       params=_axes("D"))
    filter_omega: float = setting(10.0, number(**POSITIVE), "rad/s", "command-filter bandwidth",
                                  params=("filter_omega",))
    filter_zeta: float = setting(1.0, number(**POSITIVE), "", "command-filter damping", params=("filter_zeta",))
    estimate_bounds: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N, N m, N m",
                                     "projection |what_i| <= bound (inf = off)", params=_axes("what_max"))
    virtual_velocity_max: float = setting(math.inf, number(allow_inf=True, **POSITIVE), "",
                                          "limit of |sin e| in alpha_d, beta_d (inf = off)",
                                          params=("virtual_velocity_max",))
    model: dict = setting(None, checks.optional(_vehicle_overrides), "",
                          "vehicle parameters of the controller's model only (model mismatch)")

    def check(self, where):
        for j, (b, d) in enumerate(zip(self.B, self.D)):
            if b != d:
                where.at(f"D[{j}]").fail(f"is {d:g} but B[{j}] is {b:g}; the stability proof needs B_j = D_j "
                                         "(Eq. 36-38)", "D equal to B")

    def law_options(self):
        """The builder's structural options (``derivation.controller.LawOptions`` fields).

        A finite ``virtual_velocity_max`` needs the structural limit; with inf
        either variant computes the same law (the limit is then the identity).
        """
        derived = ("virtual_velocity_limit", "environment", "plant", "inputs")
        options = {name: getattr(self, name) for name in _LAW if name not in derived}
        options["virtual_velocity_limit"] = "smooth" if math.isfinite(self.virtual_velocity_max) else "none"
        return options


# --- reference sections: one dataclass per type --------------------------------------
@dataclass(frozen=True)
class ReferenceSettings:
    """[reference]: keys common to every type (docs/reference.md)."""

    SECTION: ClassVar[str] = "reference"
    type: str = setting("section5", checks.STRING, doc="section5 | helix | waypoints | expression")
    initial_blend_time: float = setting(0.0, number(**NONNEGATIVE), "s",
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
    points: tuple = setting(None, checks.optional(checks.points), "m", "[x, y, z] points, at least two")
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
    x: str = setting(None, checks.optional(_expression_of_t), "m", "x_d(t)")
    y: str = setting(None, checks.optional(_expression_of_t), "m", "y_d(t)")
    z: str = setting(None, checks.optional(_expression_of_t), "m", "z_d(t)")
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


def _parse_tagged(given, where, base, types, default):
    """A section whose ``type`` key selects its dataclass (``types``: type -> subclass of ``base``)."""
    if not isinstance(given, dict):
        where.fail(f"expected a table [{where.key}], got {given!r}")
    kind = checks.choice(tuple(types))(given.get("type", default), where.at("type"))
    cls = types[kind]
    common = {f.name for f in dataclasses.fields(base)}
    own = {f.name for f in dataclasses.fields(cls)} - common
    extra = sorted(set(given) - common - own)
    if extra:
        where.at(extra[0]).fail(f"not used by type {kind!r}", ", ".join(sorted(own)) or "no other keys")
    return checks.parse_section(cls, dict(given, type=kind), where)


def _parse_reference(given, where):
    return _parse_tagged(given, where, ReferenceSettings, REFERENCE_TYPES, "section5")


# --- the water: current, disturbances, sensors, actuators (docs/environment.md) -----------------
@dataclass(frozen=True)
class CurrentSettings:
    """[current]: a current in the earth frame (docs/environment.md §1); type "none" by default."""

    SECTION: ClassVar[str] = "current"
    type: str = setting("none", checks.STRING, doc="none | constant | gauss_markov | profile | expression")

    def process(self, seed, dt, sc):
        from ..signals import environment  # noqa: PLC0415

        return environment.current_process(self, seed, dt, sc)


@dataclass(frozen=True)
class NoCurrent(CurrentSettings):
    """type = "none": still water."""


def _direction_settings():
    return dict(
        direction_deg=setting(0.0, number(), "deg", "direction the water flows towards, clockwise from north"),
        vertical_deg=setting(0.0, number(lo=-90.0, hi=90.0), "deg", "angle below the horizontal (down positive)"),
    )


@dataclass(frozen=True)
class ConstantCurrent(CurrentSettings):
    """type = "constant": speed, direction and vertical angle constant in the earth frame."""

    type: str = setting("constant", checks.STRING)
    speed: float = setting(0.0, number(**NONNEGATIVE), "m/s", "current speed")
    direction_deg: float = _direction_settings()["direction_deg"]
    vertical_deg: float = _direction_settings()["vertical_deg"]


@dataclass(frozen=True)
class GaussMarkovCurrent(CurrentSettings):
    """type = "gauss_markov": first-order Gauss-Markov speed and direction (Fossen 2021, Sec. 10.3.1)."""

    type: str = setting("gauss_markov", checks.STRING)
    speed: float = setting(0.2, number(**NONNEGATIVE), "m/s", "mean speed")
    speed_std: float = setting(0.05, number(**NONNEGATIVE), "m/s", "stationary standard deviation of the speed")
    speed_time_constant: float = setting(300.0, number(**POSITIVE), "s", "correlation time of the speed (1/mu)")
    speed_min: float = setting(0.0, number(**NONNEGATIVE), "m/s", "lower limit of the speed")
    speed_max: float = setting(1.0, number(**POSITIVE), "m/s", "upper limit of the speed")
    direction_deg: float = _direction_settings()["direction_deg"]
    direction_std_deg: float = setting(10.0, number(**NONNEGATIVE), "deg", "standard deviation of the direction")
    direction_time_constant: float = setting(600.0, number(**POSITIVE), "s", "correlation time of the direction")
    vertical_deg: float = _direction_settings()["vertical_deg"]

    def check(self, where):
        if not self.speed_min <= self.speed <= self.speed_max:
            where.at("speed").fail(f"is {self.speed:g}, outside [speed_min, speed_max] = "
                                   f"[{self.speed_min:g}, {self.speed_max:g}]")


@dataclass(frozen=True)
class ProfileCurrent(CurrentSettings):
    """type = "profile": a sheared current, function of depth, at the reference's depth."""

    type: str = setting("profile", checks.STRING)
    surface_speed: float = setting(0.3, number(**NONNEGATIVE), "m/s", "speed at z = 0")
    shear: str = setting("power", checks.choice(("linear", "power")), "",
                         "linear: V (1 - z / water_depth); power: V ((d - z) / d)^(1/7)")
    water_depth: float = setting(200.0, number(**POSITIVE), "m", "depth of the bottom (speed zero there)")
    direction_deg: float = _direction_settings()["direction_deg"]
    vertical_deg: float = _direction_settings()["vertical_deg"]


@dataclass(frozen=True)
class ExpressionCurrent(CurrentSettings):
    """type = "expression": north, east, down components as expressions of t (parsed, never evaluated)."""

    type: str = setting("expression", checks.STRING)
    n: str = setting("0", _expression_of_t, "m/s", "north component")
    e: str = setting("0", _expression_of_t, "m/s", "east component")
    d: str = setting("0", _expression_of_t, "m/s", "down component")


#: [current] type -> its settings class.
CURRENT_TYPES = {"none": NoCurrent, "constant": ConstantCurrent, "gauss_markov": GaussMarkovCurrent,
                 "profile": ProfileCurrent, "expression": ExpressionCurrent}


def _parse_current(given, where):
    return _parse_tagged(given, where, CurrentSettings, CURRENT_TYPES, "none")


#: Sensor groups: the plant states each measures.  Default values are typical of the sensors
#: named (docs/environment.md §3, which cites the ranges of Paull et al., IEEE J. Oceanic Eng.
#: 39(1), 2014, Table I, and the data sheets it summarises).
SENSOR_GROUPS = {
    "position": ("x", "y"),          # USBL or GNSS fix
    "depth": ("z",),                 # pressure sensor
    "attitude": ("theta", "psi"),    # AHRS
    "velocity": ("u", "v", "w"),     # DVL (bottom track)
    "rates": ("q", "r"),             # AHRS gyros
}


@dataclass(frozen=True)
class Sensors:
    """[sensors]: what the controller measures, when off the true state (docs/environment.md §3)."""

    SECTION: ClassVar[str] = "sensors"
    enabled: bool = setting(False, checks.BOOL, doc="the controller sees sampled, noisy measurements")
    position_rate_hz: float = setting(
        1.0, number(**POSITIVE), "Hz", "USBL/GNSS position: samples per second (about 1 Hz)")
    position_std: tuple = setting((0.5,) * 2, vector(2, **NONNEGATIVE), "m", "USBL/GNSS position: white noise std")
    position_bias_std: tuple = setting((0.5,) * 2, vector(2, **NONNEGATIVE), "m", "USBL/GNSS position: bias std")
    position_bias_time: float = setting(300.0, number(**POSITIVE), "s", "USBL/GNSS position: bias correlation time")
    depth_rate_hz: float = setting(10.0, number(**POSITIVE), "Hz", "pressure depth: samples per second (10 Hz)")
    depth_std: tuple = setting((0.05,) * 1, vector(1, **NONNEGATIVE), "m", "pressure depth: white noise std")
    depth_bias_std: tuple = setting((0.02,) * 1, vector(1, **NONNEGATIVE), "m", "pressure depth: bias std")
    depth_bias_time: float = setting(600.0, number(**POSITIVE), "s", "pressure depth: bias correlation time")
    attitude_rate_hz: float = setting(
        20.0, number(**POSITIVE), "Hz", "AHRS pitch and heading: samples per second (20 Hz)")
    attitude_std: tuple = setting(
        (math.radians(0.1),) * 2, vector(2, **NONNEGATIVE), "rad", "AHRS pitch and heading: white noise std")
    attitude_bias_std: tuple = setting(
        (math.radians(0.2),) * 2, vector(2, **NONNEGATIVE), "rad", "AHRS pitch and heading: bias std")
    attitude_bias_time: float = setting(
        600.0, number(**POSITIVE), "s", "AHRS pitch and heading: bias correlation time")
    velocity_rate_hz: float = setting(5.0, number(**POSITIVE), "Hz", "DVL velocity: samples per second (5 Hz)")
    velocity_std: tuple = setting((0.01,) * 3, vector(3, **NONNEGATIVE), "m/s", "DVL velocity: white noise std")
    velocity_bias_std: tuple = setting((0.003,) * 3, vector(3, **NONNEGATIVE), "m/s", "DVL velocity: bias std")
    velocity_bias_time: float = setting(300.0, number(**POSITIVE), "s", "DVL velocity: bias correlation time")
    rates_rate_hz: float = setting(20.0, number(**POSITIVE), "Hz", "gyro rates: samples per second (20 Hz)")
    rates_std: tuple = setting(
        (math.radians(0.05),) * 2, vector(2, **NONNEGATIVE), "rad/s", "gyro rates: white noise std")
    rates_bias_std: tuple = setting(
        (math.radians(0.01),) * 2, vector(2, **NONNEGATIVE), "rad/s", "gyro rates: bias std")
    rates_bias_time: float = setting(300.0, number(**POSITIVE), "s", "gyro rates: bias correlation time")

    def check(self, where, h=None):
        if h is None or not self.enabled:
            return
        for group in SENSOR_GROUPS:
            rate = getattr(self, f"{group}_rate_hz")
            ratio = 1.0 / (rate * h)
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                where.at(f"{group}_rate_hz").fail(f"{rate:g} Hz is a sample period of {1 / rate:g} s, not a whole "
                                                  f"multiple of h = {h:g} s", "rates of 1 / (k h), k = 1, 2, ...")

    def periods(self, h):
        """Sample period (in steps) of every plant state (0: not measured) in plant-state order."""
        out = {}
        for group, names in SENSOR_GROUPS.items():
            steps = int(round(1.0 / (getattr(self, f"{group}_rate_hz") * h)))
            out.update({n: steps for n in names})
        return out

    def process(self, seed, dt):
        from ..signals import environment  # noqa: PLC0415

        return environment.noise_process(self, seed, dt)


@dataclass(frozen=True)
class Actuators:
    """[actuators]: first-order lag and rate limit per channel, before the magnitude limits."""

    SECTION: ClassVar[str] = "actuators"
    enabled: bool = setting(False, checks.BOOL, doc="the inputs pass first-order actuators", params=("actuator_on",),
                            to_vector=float)
    time_constant: tuple = setting((0.1, 0.1, 0.1), vector(3, **POSITIVE), "s", "lag of tau_u, tau_q, tau_r",
                                   params=_axes("actuator_T"))
    rate_limit: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N/s, N m/s, N m/s",
                                "largest rate of change of each actuator's output (inf = none)",
                                params=_axes("actuator_rate"))


@dataclass(frozen=True)
class Initial:
    """[initial]: the initial closed-loop state."""

    SECTION: ClassVar[str] = "initial"
    position: tuple = setting((10.0, 90.0, 10.0), vector(3), "m", "x, y, z (NED)", states=("x", "y", "z"))
    attitude_deg: tuple = setting((0.0, 0.0), vector(2), "deg", "theta, psi", states=("theta", "psi"),
                                  to_vector=np.deg2rad)
    velocity: tuple = setting((0.0,) * 5, vector(5), "m/s, rad/s", "u, v, w, q, r",
                              states=("u", "v", "w", "q", "r"))
    S: tuple = setting((0.0,) * 3, vector(3), "", "shunting outputs S_u, S_q, S_r", states=_axes("S"))
    estimates: tuple = setting((0.0,) * 3, vector(3), "N, N m, N m", "disturbance estimates",
                               states=_axes("what"))
    filter: tuple = setting((0.0,) * 4, vector(4), "", "command filters xf_q, xf_q_dot, xf_r, xf_r_dot",
                            states=("xf_q", "xf_q_dot", "xf_r", "xf_r_dot"))
    actuator: tuple = setting((0.0,) * 3, vector(3), "N, N m, N m", "actuator outputs (when [actuators] is on)",
                              states=("tau_act_u", "tau_act_q", "tau_act_r"))
    roll: tuple = setting((0.0, 0.0), vector(2), "deg, deg/s", "roll angle phi and rate p (the REMUS 100)",
                          states=("phi", "p"), to_vector=np.deg2rad)
    remus100_actuators: tuple = setting((0.0, 0.0, 0.0), vector(3), "rpm, deg, deg",
                                        "shaft speed, stern planes, rudder (the REMUS 100's actuator states)",
                                        states=("n_act", "delta_s_act", "delta_r_act"),
                                        to_vector=lambda v: np.r_[v[0], np.deg2rad(v[1:])])

    def check(self, where):
        theta0 = self.attitude_deg[0]
        if abs(theta0) >= 90.0:
            where.at("attitude_deg[0]").fail(f"pitch {theta0:g} deg",
                                             "abs(theta) < 90 deg (Assumption 3; psi' = r / cos(theta))")


_FIVE = "N, N, N, N m, N m"


@dataclass(frozen=True)
class Disturbance:
    """[disturbance]: forces and moments on (u, v, w, q, r), the sum of a constant (docs/model.md §5),
    sinusoids, first-order Gauss-Markov processes and first-order wave loads (docs/environment.md §2)."""

    SECTION: ClassVar[str] = "disturbance"
    constant: tuple = setting((0.5, 0.0, 0.0, 0.1, 0.1), vector(5), _FIVE, "on u, v, w, q, r")
    sinusoid_amplitude: tuple = setting((0.0,) * 5, vector(5, **NONNEGATIVE), _FIVE, "amplitude per channel")
    sinusoid_frequency: tuple = setting((0.1,) * 5, vector(5, **NONNEGATIVE), "rad/s", "angular frequency")
    sinusoid_phase: tuple = setting((0.0,) * 5, vector(5), "rad", "phase at t = 0")
    gauss_markov_std: tuple = setting((0.0,) * 5, vector(5, **NONNEGATIVE), _FIVE,
                                      "stationary std of a zero-mean Gauss-Markov force")
    gauss_markov_time_constant: tuple = setting((60.0,) * 5, vector(5, **POSITIVE), "s", "its correlation time")
    waves: str = setting("none", checks.choice(("none", "pierson_moskowitz", "jonswap")), "",
                         "wave spectrum of the first-order wave loads")
    significant_height: float = setting(1.0, number(**NONNEGATIVE), "m", "Hs")
    peak_period: float = setting(8.0, number(**POSITIVE), "s", "Tp")
    jonswap_gamma: float = setting(3.3, number(lo=1.0, hi=10.0), "", "JONSWAP peak enhancement")
    wave_direction_deg: float = setting(0.0, number(), "deg", "direction the waves travel towards, from north")
    wave_components: int = setting(100, number(lo=1, hi=2000, integer=True), "", "spectral components")
    wave_inertia_mass: float = setting(265.0, number(**POSITIVE), "kg",
                                       "displaced plus added mass of the inertia loads (an assumption: m33)")
    wave_body_length: float = setting(1.8, number(**POSITIVE), "m",
                                      "length for the pitch moment of the wave loads (an assumption)")

    def process(self, seed, dt, sc):
        from ..signals import environment  # noqa: PLC0415

        return environment.disturbance_process(self, seed, dt, sc)


@dataclass(frozen=True)
class Limits:
    """[limits]: input limits of Assumption 1."""

    SECTION: ClassVar[str] = "limits"
    tau_max: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N, N m, N m",
                             "|tau_u|, |tau_q|, |tau_r| limits (inf = none)", params=_axes("tau_max"))


@dataclass(frozen=True)
class Integrator:
    """[integrator]: classical RK4 with fixed step h; optional sampled control."""

    SECTION: ClassVar[str] = "integrator"
    h: float = setting(0.01, number(**POSITIVE), "s", "step")
    t_start: float = setting(0.0, number(), "s", "start time")
    t_final: float = setting(1600.0, number(), "s", "end time")
    sample_period: float = setting(None, checks.optional(number(**POSITIVE)), "s",
                                   "zero-order hold of the control (a multiple of h)")

    def check(self, where):
        if self.t_final <= self.t_start:
            where.at("t_final").fail(f"is {self.t_final:g}, not after t_start {self.t_start:g}")
        steps = (self.t_final - self.t_start) / self.h
        if steps < 1.0 - 1e-9:
            where.at("h").fail(f"{self.h:g} s is longer than the horizon t_final - t_start = "
                               f"{self.t_final - self.t_start:g} s", "a step that fits the horizon at least once")
        if steps > MAX_STEPS:
            where.at("h").fail(f"{self.h:g} s makes {steps:.3g} steps of the horizon", f"at most {MAX_STEPS:.3g} steps")
        n = round(steps)
        if abs(steps - n) > 1e-9 * max(1.0, steps):
            below, above = self.t_start + math.floor(steps) * self.h, self.t_start + math.ceil(steps) * self.h
            where.at("t_final").fail(f"the horizon {self.t_final - self.t_start:g} s is {steps:.6g} steps of "
                                     f"h = {self.h:g} s, not a whole number (RK4 takes fixed steps)",
                                     f"t_final = {below:.10g} or {above:.10g}")
        if self.sample_period is not None:
            ratio = self.sample_period / self.h
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                where.at("sample_period").fail(f"{self.sample_period:g} s is not a whole multiple of "
                                               f"h = {self.h:g} s")


@dataclass(frozen=True)
class Events:
    """[events]: what ends a run early (auvsim.core.events)."""

    SECTION: ClassVar[str] = "events"
    theta_limit_deg: float = setting(85.0, number(lo=0.0, hi=90.0, lo_open=True, hi_open=True), "deg",
                                     "pitch limit (Assumption 3)")
    det_threshold: float = setting(1e-3, number(**NONNEGATIVE), "", "|det(I - G)| below this ends the run")
    det_sign_change: bool = setting(True, checks.BOOL, doc="a sign change of det(I - G) ends the run")
    wall_time_limit: float = setting(math.inf, number(allow_inf=True, **POSITIVE), "s", "wall-clock limit")


@dataclass(frozen=True)
class Output:
    """[output]: what a run records and writes."""

    SECTION: ClassVar[str] = "output"
    record_every: int = setting(1, number(lo=1, hi=MAX_STEPS, integer=True), "steps", "record every k-th step")
    figures: bool = setting(True, checks.BOOL, doc="write the figures")
    csv: bool = setting(False, checks.BOOL, doc="also write result.csv")
    max_record_mb: float = setting(1000.0, number(**POSITIVE), "MB",
                                   "a run whose record would need more memory is refused before it starts")


#: Every section class in file order; the [reference] section is parsed by type.
SECTIONS = (ScenarioInfo, Plant, Vehicle, Controller, ReferenceSettings, Initial, Disturbance, CurrentSettings, Sensors,
            Actuators, Limits, Integrator, Events, Output)
SECTION_NAMES = tuple(cls.SECTION for cls in SECTIONS)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: one typed section per TOML section, and the built reference.

    Attributes
    ----------
    scenario, plant, vehicle, controller, reference, initial, disturbance, limits, integrator, events, output
        The sections (``sc.controller.k``, ``sc.reference.type``, ...).
    source : str
        The file (or "<dict>") it came from.
    raw : dict
        The input as given (for :meth:`updated` and for the result's record).
    trajectory : references.Reference
        The reference trajectory built from ``[reference]``.
    """

    scenario: ScenarioInfo
    plant: Plant
    vehicle: Vehicle
    controller: Controller
    reference: ReferenceSettings
    initial: Initial
    disturbance: Disturbance
    current: CurrentSettings
    sensors: Sensors
    actuators: Actuators
    limits: Limits
    integrator: Integrator
    events: Events
    output: Output
    source: str = "<dict>"
    raw: dict = dataclasses.field(default_factory=dict)
    trajectory: references.Reference = None

    @property
    def name(self):
        return self.scenario.name

    @property
    def description(self):
        return self.scenario.description

    # -- derived run-time inputs ------------------------------------------
    @property
    def law_options(self):
        """The structural options of the generated loop (``derivation.controller.LawOptions`` fields):
        the controller's, the plant and its inputs ([plant]), and "ocean" where the paper's vehicle has a
        current, sensors or actuators (the REMUS 100 takes the current always: "still")."""
        ocean = self.current.type != "none" or self.sensors.enabled or self.actuators.enabled
        if self.plant.model == "remus100":
            ocean = self.sensors.enabled or self.actuators.enabled
        return dict(self.controller.law_options(), environment="ocean" if ocean else "still", plant=self.plant.model,
                    inputs=self.plant.inputs)

    @property
    def variant(self):
        """Name of the generated variant this scenario runs."""
        return variant_for(self.law_options)

    @property
    def layouts(self):
        """The vector layouts of the variant's family (:class:`auvsim.manifest.FamilyLayouts`)."""
        return manifest.family_layouts(self.plant.model)

    def departures(self):
        """How this scenario departs from the paper's own law and setting (docs/default_scenario.md §3).

        Structural options that differ from the paper's (the first allowed
        value of each ``_PAPER_OPTIONS`` option), and the run-time remedies
        that are on.
        """
        options = self.law_options
        out = [f"{k}={options[k]}" for k in _PAPER_OPTIONS if options[k] != _LAW[k][0]]
        c = self.controller
        if any(math.isfinite(b) for b in c.estimate_bounds):
            out.append(f"estimate_bounds={list(c.estimate_bounds)}")
        if self.reference.initial_blend_time > 0:
            out.append(f"initial_blend_time={self.reference.initial_blend_time:g} s")
        if any(math.isfinite(b) for b in self.limits.tau_max):
            out.append(f"tau_max={list(self.limits.tau_max)}")
        return out

    def law_description(self):
        """One line naming the generated law a scenario runs and how it departs from the paper's."""
        o = self.law_options
        law = (f"Eq. {23 if o['virtual_rates'] == 'eq23' else 47}, {o['cross_terms']} cross terms, "
               f"{o['regulator']} regulator")
        departures = self.departures()
        if o["plant"] == "remus100":
            law += (f"; on the REMUS 100 six-DOF plant with {'its fins and propeller' if o['inputs'] == 'fins' else 'ideal forces'}"
                    f", the controller's model derived at {self.plant.model_speed:g} m/s (docs/remus100.md)")
        if o["environment"] == "ocean":
            water = [w for w, on in (("current", self.current.type != "none"), ("sensors", self.sensors.enabled),
                                     ("actuators", self.actuators.enabled)) if on]
            law += f"; ocean loop: {', '.join(water)} (docs/environment.md)"
        if not departures:
            return f"law {self.variant} ({law}): the paper's own law, no departures"
        return (f"law {self.variant} ({law}), NOT the paper's own law: departures {', '.join(departures)} "
                "(docs/default_scenario.md)")

    @property
    def model_vehicle(self):
        """The controller's model of the vehicle, with [controller.model] applied: [vehicle] (the paper's
        plant), or the paper's 5-DOF parameters derived from the REMUS 100 at [plant] model_speed
        (``derivation.remus100.paper_model_parameters``, docs/remus100.md §6)."""
        if self.plant.model == "remus100":
            return {**self._remus100_model, **(self.controller.model or {})}
        return {**dataclasses.asdict(self.vehicle), **(self.controller.model or {})}

    @functools.cached_property
    def _remus100_model(self):
        from derivation import remus100  # noqa: PLC0415  (CasADi is imported only for a REMUS 100 scenario)

        return remus100.paper_model_parameters(self.plant.remus100_values(), self.plant.model_speed)

    def param_vector(self):
        """The parameter vector in the order of the manifest's parameter layout of the variant's family
        (a new array; the scenario is immutable, so it is assembled once)."""
        return self._param_vector.copy()

    @functools.cached_property
    def _param_vector(self):
        if self.plant.model == "remus100":
            values = {f"plant_{k}": v for k, v in self.plant.remus100_values().items()}
            values.update(checks.entries(self.plant, "params"))
        else:
            values = {f"plant_{k}": v for k, v in dataclasses.asdict(self.vehicle).items()}
        values.update({f"model_{k}": v for k, v in self.model_vehicle.items()})
        for section in (self.controller, self.limits, self.actuators):
            values.update(checks.entries(section, "params"))
        return _in_layout_order(values, self.layouts.param, "parameter")

    def initial_state(self):
        """The initial state in the order of the manifest's state layout of the variant's family."""
        return _in_layout_order(checks.entries(self.initial, "states"), self.layouts.state, "state")

    def exo(self, t):
        """The exogenous signal at times ``t``: (len(t), len(EXO)).

        The jet, the current, the disturbances and the sensor errors, with the
        random processes (Gauss-Markov currents, forces, sensor noise) at their
        mean; a run draws their realisation (:class:`auvsim.core.exogenous.ExoRows`).
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, len(manifest.EXO)))
        out[:, manifest.EXO.slice("jet")] = self.trajectory.jet(t)  # contiguous, then one strided copy
        return self._environment.fill_deterministic(out, t, out[:, manifest.EXO.slice("jet")])

    @functools.cached_property
    def _environment(self):
        """The water at arbitrary times (random processes at their mean; a run uses auvsim.core.exogenous)."""
        from ..signals.environment import Environment  # noqa: PLC0415

        return Environment(self, self.integrator.h / 2)

    def updated(self, changes):
        """A new scenario with ``changes`` ({section: {key: value}}) merged in, re-validated.

        Tables merge key by key at every depth (``{"controller": {"model":
        {"m11": 230}}}`` keeps the other model keys); other values replace.
        """
        if not isinstance(changes, dict):
            raise ScenarioError(self.source, "", f"changes must be a table of sections, got {changes!r}")
        return from_dict(merged(self.raw, changes, Where(self.source, "")), source=self.source)


def merged(base, changes, where):
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if isinstance(value, dict):
            current = out.get(key, {})
            if not isinstance(current, dict):
                current = {}
            out[key] = merged(current, value, where.at(key))
        else:
            if where.key == "" and key in SECTION_NAMES:
                where.at(key).fail(f"expected a table [{key}], got {type(value).__name__} {value!r}")
            out[key] = copy.deepcopy(value)
    return out


def _in_layout_order(values, vector_layout, what):
    missing = [n for n in vector_layout.names if n not in values]
    if missing:
        raise RuntimeError(f"the scenario sets no {what} {missing}: a section lacks a setting for it")
    return np.array([values[n] for n in vector_layout.names], dtype=float)


def variant_for(options):
    """The generated variant with these options, or None (see :meth:`Controller.law_options`)."""
    variants = manifest.load()["variants"]
    for name, variant in variants.items():
        if variant["options"] == options:
            return name
    if options["virtual_velocity_limit"] == "none":
        relaxed = dict(options, virtual_velocity_limit="smooth")
        for name, variant in variants.items():
            if variant["options"] == relaxed:
                return name
    return None


def _describe(options):
    return ", ".join(f"{k}={v}" for k, v in options.items())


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


def _checked_base(settings, t0, t1, where):
    key = (dataclasses.replace(settings, initial_blend_time=0.0), t0, t1)
    with _base_lock:
        hit = _base_cache.get(key)
    if hit is not None:
        return hit
    reference = settings.build(where)  # a bad setting raises here, naming this scenario: nothing is kept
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


def _build_trajectory(sc, where):
    """The reference of ``sc`` (with its shaped start), checked on its grid: finite with its first three
    derivatives, and v_t > 0 (Eq. 23 divides by it).  The base reference's checks are shared (cached);
    the grid rows that the shaped start changes are checked per scenario."""
    base = _checked_base(sc.reference, sc.integrator.t_start, sc.integrator.t_final, where)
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


def resolve_base(raw, source, folder, seen=()):
    """``raw`` with its ``[scenario] base`` (recursively) merged under it; ``base`` removed."""
    info = raw.get("scenario", {})
    base = info.get("base") if isinstance(info, dict) else None
    if base is None:
        return raw
    where = Where(source, "scenario.base")
    checks.STRING(base, where)
    base_raw, base_source, base_folder = read_table(base, folder, where)
    if base_source in seen or base_source == source:
        where.fail(f"{base!r} is part of a cycle of bases ({' -> '.join((*seen, source, base_source))})")
    resolved = resolve_base(base_raw, base_source, base_folder, (*seen, source))
    own = copy.deepcopy(raw)
    own["scenario"] = {k: v for k, v in own["scenario"].items() if k != "base"}
    return merged(resolved, own, Where(source, ""))


def from_dict(raw, source="<dict>", folder=None):
    """Validate a scenario given as a dict (the parsed TOML).

    ``folder`` is where a relative ``[scenario] base`` path is looked up
    (default: the working directory).
    """
    top = Where(source, "")
    if not isinstance(raw, dict):
        top.fail(f"expected a table of sections, got {type(raw).__name__}")
    raw = resolve_base(raw, source, Path(folder) if folder is not None else Path.cwd())
    unknown = sorted(set(raw) - set(SECTION_NAMES))
    if unknown:
        top.at(unknown[0]).fail("unknown section", ", ".join(SECTION_NAMES))
    sections = {}
    for cls in SECTIONS:
        given = raw.get(cls.SECTION, {})
        where = top.at(cls.SECTION)
        if cls is ReferenceSettings:
            sections[cls.SECTION] = _parse_reference(given, where)
        elif cls is CurrentSettings:
            sections[cls.SECTION] = _parse_current(given, where)
        else:
            sections[cls.SECTION] = checks.parse_section(cls, given, where)
    sections["sensors"].check(top.at("sensors"), h=sections["integrator"].h)
    _check_plant(sections, top)
    sc = Scenario(**sections, source=source, raw=copy.deepcopy(raw))
    if sc.variant is None:
        generated = "; ".join(f"{n} ({_describe(v['options'])})" for n, v in manifest.load()["variants"].items())
        top.at("controller").fail(f"no generated variant has {_describe(sc.law_options)}", generated)
    return dataclasses.replace(sc, trajectory=_build_trajectory(sc, top.at("reference")))


def _check_plant(sections, top):
    """What the REMUS 100 plant does not have: the paper's [vehicle], sensors, the first-order force actuators."""
    if sections["plant"].model != "remus100":
        if sections["plant"].parameters:
            top.at("plant.parameters").fail("are REMUS 100 parameters, but model is \"paper\"", "model = \"remus100\"")
        return
    changed = [f.name for f in dataclasses.fields(Vehicle)
               if getattr(sections["vehicle"], f.name) != getattr(Vehicle(), f.name)]
    if changed:
        top.at(f"vehicle.{changed[0]}").fail(
            "changes the paper's 5-DOF vehicle, which the remus100 plant does not use (it takes [plant.parameters], "
            "and the controller's model from [plant] model_speed and [controller.model])",
            "the defaults of [vehicle] with model = \"remus100\"")
    for name in ("sensors", "actuators"):
        if sections[name].enabled:
            top.at(f"{name}.enabled").fail(
                "is true, but the remus100 family has no sensors or first-order force actuators (its actuators are "
                "[plant] inputs = \"fins\")", "false with model = \"remus100\"")


def defaults():
    """The scenario every file starts from (``paper_exact``'s values)."""
    return from_dict({}, source="<defaults>")


def builtin_names():
    """Names of the built-in scenarios."""
    folder = resources.files("auvsim.scenario").joinpath("builtin")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def _is_builtin_name(name):
    """A bare name (no folder, no suffix) that names a built-in scenario.

    Checked before the file system, so that a folder or file of the same name
    in the working directory never hides a built-in.
    """
    return name in builtin_names() and Path(name).name == name and not name.endswith(".toml")


def read_table(name, folder=None, where=None):
    """The parsed TOML of a built-in name or a file path; returns (raw, source, folder of the file).

    A relative path is taken relative to ``folder`` (default: the working directory).
    """
    name = str(name)
    if _is_builtin_name(name):
        source = f"<built-in {name}>"
        text = resources.files("auvsim.scenario").joinpath("builtin", f"{name}.toml").read_text()
        base_folder = None
    else:
        path = Path(name)
        if folder is not None and not path.is_absolute():
            path = Path(folder) / path
        if not path.is_file():
            problem = "is a folder, not a scenario file" if path.is_dir() else "no such file or built-in scenario"
            allowed = "a TOML file path or one of " + ", ".join(builtin_names())
            if where is not None:
                where.fail(f"{name!r} {problem}", allowed)
            raise ScenarioError(name, "", problem, allowed)
        source = str(path)
        base_folder = path.parent
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(source, "", f"cannot be read: {exc}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"is not valid TOML: {exc}") from None
    return raw, source, base_folder


def load_scenario(name_or_path="paper_remedied"):
    """Load a built-in scenario by name (e.g. ``"paper_remedied"``) or a TOML file by path.

    A file may name a ``[scenario] base`` (a built-in or another file) whose
    values it changes.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    raw, source, folder = read_table(name_or_path)
    return from_dict(raw, source=source, folder=folder)
