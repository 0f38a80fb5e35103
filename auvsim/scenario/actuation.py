"""[actuators] and [limits]: first-order actuators and the input limits of Assumption 1."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .. import checks
from ..checks import POSITIVE, axes, setting, vector


@dataclass(frozen=True)
class Actuators:
    """[actuators]: first-order lag and rate limit per channel, before the magnitude limits."""

    SECTION: ClassVar[str] = "actuators"
    enabled: bool = setting(False, checks.BOOL, doc="the inputs pass first-order actuators", params=("actuator_on",),
                            to_vector=float)
    time_constant: tuple = setting((0.1, 0.1, 0.1), vector(3, **POSITIVE), "s", "lag of tau_u, tau_q, tau_r",
                                   params=axes("actuator_T"))
    rate_limit: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N/s, N m/s, N m/s",
                                "largest rate of change of each actuator's output (inf = none)",
                                params=axes("actuator_rate"))


@dataclass(frozen=True)
class Limits:
    """[limits]: input limits of Assumption 1."""

    SECTION: ClassVar[str] = "limits"
    tau_max: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N, N m, N m",
                             "|tau_u|, |tau_q|, |tau_r| limits (inf = none)", params=axes("tau_max"))
