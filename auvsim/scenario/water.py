"""[current] and [disturbance]: the water around the vehicle (docs/environment.md §1-2).

The settings only; the signals they describe are :mod:`auvsim.signals.environment`'s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .. import checks
from ..checks import NONNEGATIVE, POSITIVE, number, setting, vector
from ..signals import environment
from .reference import _expression_of_t


@dataclass(frozen=True)
class CurrentSettings:
    """[current]: a current in the earth frame (docs/environment.md §1); type "none" by default."""

    SECTION: ClassVar[str] = "current"
    type: str = setting("none", checks.STRING, doc="none | constant | gauss_markov | profile | expression")

    def process(self, seed, dt, sc):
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

    def check_horizon(self, t0, t1, where):
        """Each component continuous over the run [t0, t1] (SymPy's proof; a pole between two steps would be
        stepped across without a trace)."""
        from ..signals import expressions  # noqa: PLC0415

        for key in "ned":
            text = getattr(self, key)
            found = expressions.discontinuity(expressions.parse(text), t0, t1)
            if found:
                where.at(key).fail(f"{text!r} {found}", f"a current continuous over [{t0:g}, {t1:g}] s")


#: [current] type -> its settings class.
CURRENT_TYPES = {"none": NoCurrent, "constant": ConstantCurrent, "gauss_markov": GaussMarkovCurrent,
                 "profile": ProfileCurrent, "expression": ExpressionCurrent}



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
    # Hs of the largest waves recorded is about 19 m (WMO, North Atlantic buoy, 2013); 1e300 m overflowed
    significant_height: float = setting(1.0, number(lo=0.0, hi=30.0), "m", "Hs")
    peak_period: float = setting(8.0, number(lo=0.0, hi=60.0, lo_open=True), "s", "Tp (ocean swell: below 30 s)")
    jonswap_gamma: float = setting(3.3, number(lo=1.0, hi=10.0), "", "JONSWAP peak enhancement")
    wave_direction_deg: float = setting(0.0, number(), "deg", "direction the waves travel towards, from north")
    wave_components: int = setting(100, number(lo=1, hi=2000, integer=True), "", "spectral components")
    wave_inertia_mass: float = setting(265.0, number(**POSITIVE), "kg",
                                       "displaced plus added mass of the inertia loads (an assumption: m33)")
    wave_body_length: float = setting(1.8, number(**POSITIVE), "m",
                                      "length for the pitch moment of the wave loads (an assumption)")

    def process(self, seed, dt, sc):
        return environment.disturbance_process(self, seed, dt, sc)
