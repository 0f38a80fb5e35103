"""[initial]: the initial closed-loop state; a plant's own states bring their keys (:attr:`PlantType.initial_keys`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .. import plants
from ..checks import axes, setting, vector


@dataclass(frozen=True)
class InitialCommon:
    """The initial state every family has: the paper's plant states, the regulator, the estimates, the
    command filters and the first-order actuators."""

    position: tuple = setting((10.0, 90.0, 10.0), vector(3), "m", "x, y, z (NED)", states=("x", "y", "z"))
    # psi within ten turns: the loop's heading is continuous, never wrapped, and 1e300 deg is a typo
    attitude_deg: tuple = setting((0.0, 0.0), vector(2, lo=-3600.0, hi=3600.0), "deg", "theta, psi (|psi| <= 3600)",
                                  states=("theta", "psi"),
                                  to_vector=np.deg2rad)
    velocity: tuple = setting((0.0,) * 5, vector(5), "m/s, rad/s", "u, v, w, q, r",
                              states=("u", "v", "w", "q", "r"))
    S: tuple = setting((0.0,) * 3, vector(3), "", "shunting outputs S_u, S_q, S_r", states=axes("S"))
    estimates: tuple = setting((0.0,) * 3, vector(3), "N, N m, N m", "disturbance estimates",
                               states=axes("what"))
    filter: tuple = setting((0.0,) * 4, vector(4), "", "command filters xf_q, xf_q_dot, xf_r, xf_r_dot",
                            states=("xf_q", "xf_q_dot", "xf_r", "xf_r_dot"))
    actuator: tuple = setting((0.0,) * 3, vector(3), "N, N m, N m", "actuator outputs (when [actuators] is on)",
                              states=("tau_act_u", "tau_act_q", "tau_act_r"))
    baseline: tuple = setting((0.0,) * 7, vector(7), "mixed",
                              "a baseline's integrators int_u, int_theta, int_psi, ILOS states ilos_y, ilos_z (m) and "
                              "ALOS crab angles crab_h, crab_v (rad); its reference models start at rest at the initial "
                              "attitude (docs/baselines.md §3)",
                              states=("int_u", "int_theta", "int_psi", "ilos_y", "ilos_z", "crab_h", "crab_v"))


_KEYS = tuple(p.initial_keys for p in plants.all_types() if p.initial_keys is not None)


@dataclass(frozen=True)
class Initial(*reversed(_KEYS), InitialCommon):
    """[initial]: the initial closed-loop state."""

    SECTION: ClassVar[str] = "initial"

    def check(self, where):
        theta0 = self.attitude_deg[0]
        if abs(theta0) >= 90.0:
            where.at("attitude_deg[0]").fail(f"pitch {theta0:g} deg",
                                             "abs(theta) < 90 deg (Assumption 3; psi' = r / cos(theta))")
