"""[navigation]: the navigation filter between the sensors and the controller (docs/navigation.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import reduce
from typing import ClassVar

from .. import checks
from ..checks import POSITIVE, number, setting, vector
from ..navigation.noise import UPDATES, noise_model


@dataclass(frozen=True)
class Navigation:
    """[navigation]: an extended Kalman filter that fuses the ``[sensors]`` samples; the controller reads its
    estimate (docs/navigation.md). Off by default: the controller reads the raw samples."""

    SECTION: ClassVar[str] = "navigation"
    enabled: bool = setting(False, checks.BOOL, doc="the controller reads the navigation filter's estimate")
    filter: str = setting("kinematic", checks.choice(("kinematic", "model_aided")), "",
                          "the process model: kinematic dead reckoning on the gyros, or the velocity from the "
                          "controller's model driven by the applied surge force (docs/navigation.md §1)")
    velocity_walk: float = setting(0.5, number(**POSITIVE), "m/s/sqrt(s)",
                                   "kinematic: the body velocity's random walk")
    model_error: tuple = setting((0.005, 0.0015, 0.0005), vector(3, **POSITIVE), "m/s^2/sqrt(Hz)",
                                 "model_aided: the white acceleration error of the model on u, v, w")
    current_walk: float = setting(1e-3, number(**POSITIVE), "m/s/sqrt(s)", "the water current's random walk")
    initial_current_std: float = setting(0.5, number(**POSITIVE), "m/s", "the current's initial standard deviation")
    fuse: tuple = setting(
        tuple(UPDATES), checks.subset(tuple(UPDATES)), "",
        "the sensor groups the filter fuses (the gyros are always its input): without position, dead reckoning")
    gate_probability: float = setting(
        0.9973, number(lo=0.0, hi=1.0, lo_open=True), "",
        "innovation gate: a measurement whose NIS exceeds this chi-square quantile is rejected (1: none is)")

    def check_sections(self, where, sections):
        """What the filter needs of the other sections: the sensors on, and measurements whose covariance is
        positive (every plant has the filter in its loop)."""
        if not self.enabled:
            return
        sensors = sections["sensors"]
        if not sensors.enabled:
            where.at("enabled").fail("the filter fuses the sensors' samples, but sensors.enabled is false",
                                     "sensors.enabled = true with navigation.enabled = true")
        for group in self.fuse:
            for j, std in enumerate(getattr(sensors, f"{group}_std")):
                if std <= 0.0:
                    where.at("fuse").fail(
                        f"fuses {group}, but sensors.{group}_std[{j}] is 0: the filter's measurement covariance "
                        "(the white noise's variance) would be singular",
                        f"a positive sensors.{group}_std[{j}], or {group} left out of navigation.fuse")

    def noise(self, sensors):
        """The filter's noise model (:func:`auvsim.navigation.noise.noise_model`)."""
        walk = self.velocity_walk if self.filter == "kinematic" else self.model_error
        return noise_model(sensors, velocity_walk=walk, current_walk=self.current_walk,
                           initial_current_std=self.initial_current_std, gate_probability=self.gate_probability,
                           fused=self.fuse)

    @staticmethod
    def every(periods):
        """The filter's period in steps: the greatest common divisor of the sensors' sample periods
        (``Sensors.periods``), so that every sample falls on a filter instant."""
        return reduce(math.gcd, (p for p in periods.values() if p > 0))
