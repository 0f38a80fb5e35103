"""[scenario], [integrator], [events], [output]: what the run is called and how it is run and recorded."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .. import checks
from ..checks import NONNEGATIVE, POSITIVE, number, setting

#: Largest step count of a run: a billion RK4 steps, about 20 minutes of the compiled loop (paper_remedied's
#: 1.6e5 steps take 0.17 s on a 2-core Xeon at 2.0 GHz).  Beyond it a run is refused before it starts (an h of
#: 1e-12 s made 1.6e15 steps, years of work); split a longer study into runs.
MAX_STEPS = 10**9


@dataclass(frozen=True)
class ScenarioInfo:
    """[scenario]: name and description."""

    SECTION: ClassVar[str] = "scenario"
    # bounded: a 10 MB name made a 55 MB report page (it is in every figure title and page)
    name: str = setting("unnamed", checks.text(200), doc="name shown in outputs")
    description: str = setting("", checks.text(10_000), doc="one line on what the scenario is")
    base: str = setting(None, checks.optional(checks.STRING), "",
                        "a built-in name or a TOML path (relative to this file) whose values this file changes")
    seed: int = setting(0, number(lo=0, hi=2**63 - 1, integer=True), "",
                        "seed of the scenario's random processes (numpy.random.SeedSequence)")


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
            where.at("h").fail(f"{self.h:g} s makes {steps:.3g} steps of the horizon {self.t_final - self.t_start:g} s",
                               f"at most {MAX_STEPS:.3g} steps (a larger h or a shorter horizon)")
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

    @property
    def steps(self):
        """The number of RK4 steps of the horizon (a whole number: :meth:`check`)."""
        return max(0, int(round((self.t_final - self.t_start) / self.h)))

    @property
    def hold_every(self):
        """Steps between the samples of the zero-order hold (0: the control is not sampled)."""
        return 0 if self.sample_period is None else int(round(self.sample_period / self.h))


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
