"""[sensors]: what the controller measures, when it does not see the true state (docs/environment.md §3)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import checks
from ..checks import NONNEGATIVE, POSITIVE, number, setting, vector
from ..signals import environment
from ..signals.environment import OUTAGE_GROUPS, SENSOR_GROUPS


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
    position_outages: tuple = setting(
        (), checks.intervals, "s", "USBL/GNSS position: the fix lost, no samples from each start to its stop")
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
    velocity_outages: tuple = setting(
        (), checks.intervals, "s", "DVL velocity: bottom lock lost, no samples from each start to its stop")
    rates_rate_hz: float = setting(20.0, number(**POSITIVE), "Hz", "gyro rates: samples per second (20 Hz)")
    rates_std: tuple = setting(
        (math.radians(0.05),) * 2, vector(2, **NONNEGATIVE), "rad/s", "gyro rates: white noise std")
    rates_bias_std: tuple = setting(
        (math.radians(0.01),) * 2, vector(2, **NONNEGATIVE), "rad/s", "gyro rates: bias std")
    rates_bias_time: float = setting(300.0, number(**POSITIVE), "s", "gyro rates: bias correlation time")

    def check(self, where, h=None, t_start=None):
        if h is None or not self.enabled:
            return
        for group in OUTAGE_GROUPS:
            outages = getattr(self, f"{group}_outages")
            if t_start is not None and outages and outages[0][0] <= t_start:
                # the loop and the filter start from the first samples: there must be some
                where.at(f"{group}_outages").at("[0]").fail(
                    f"starts at {outages[0][0]:g} s, at or before the run's start ({t_start:g} s): the controller "
                    "and the filter start from the sensors' first samples", f"a start after {t_start:g} s")
        for group in SENSOR_GROUPS:
            rate = getattr(self, f"{group}_rate_hz")
            ratio = 1.0 / (rate * h)
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                where.at(f"{group}_rate_hz").fail(f"{rate:g} Hz is a sample period of {1 / rate:g} s, not a whole "
                                                  f"multiple of h = {h:g} s", "rates of 1 / (k h), k = 1, 2, ...")

    def periods(self, h):
        """Sample period (in steps) of every measured plant state, the REMUS 100's roll and roll rate included
        (``environment.SAMPLED_LIKE``); a plant takes those of its states."""
        out = {}
        for group, names in SENSOR_GROUPS.items():
            steps = int(round(1.0 / (getattr(self, f"{group}_rate_hz") * h)))
            out.update({n: steps for n in names})
        out.update({n: out[like] for n, like in environment.SAMPLED_LIKE.items()})
        return out

    def lost(self, group, t):
        """True where the sensor ``group`` gives no sample at times ``t`` (its ``<group>_outages``, each
        ``start <= t < stop``; never for a group that cannot be lost); an array of the shape of ``t``."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape, dtype=bool)
        for start, stop in getattr(self, f"{group}_outages") if group in OUTAGE_GROUPS else ():
            out |= (t >= start) & (t < stop)
        return out

    def process(self, seed, dt, names):
        """The sensors' errors of the plant states whose noise columns are ``names`` (``noise_<state>``)."""
        return environment.noise_process(self, seed, dt, names)
