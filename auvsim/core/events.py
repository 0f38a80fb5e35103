"""Events that end a run early: their codes, names, descriptions and messages.

The compiled rollout (``auvsim/core/_core.c``) and the CasADi fallback return the
numeric codes below; everything a user reads about an event is worded here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Codes returned by the rollout (the same numbers as the enum in ``_core.c``).
EV_NONE, EV_NONFINITE, EV_THETA, EV_DET, EV_DIVERGED = 0, 1, 2, 3, 4

NON_FINITE = "non_finite_state"
THETA_LIMIT = "theta_limit"
DECOUPLING = "decoupling_singularity"
DIVERGED = "diverged"
#: Events raised by the Python loop itself.
WALL_TIME = "wall_time_limit"
INTERRUPTED = "interrupted"

#: Event names by the code the rollout returns.
CODE_NAMES = {EV_NONFINITE: NON_FINITE, EV_THETA: THETA_LIMIT, EV_DET: DECOUPLING, EV_DIVERGED: DIVERGED}

DESCRIPTIONS = {
    NON_FINITE: "the step produced a non-finite state or det(I - G)",
    THETA_LIMIT: "abs(theta) reached the pitch limit (Assumption 3)",
    DECOUPLING: "det(I - G) fell below the threshold or changed sign (docs/law.md §5)",
    DIVERGED: "the step diverged: it would leave the model's domain (|theta| >= 90 deg, where psi' = r / cos(theta) "
              "is singular); the run stops at the last state before it",
    WALL_TIME: "the wall-clock time limit was reached",
    INTERRUPTED: "the run was interrupted (Ctrl-C)",
}


@dataclass(frozen=True)
class Event:
    """What ended a run early.

    Attributes
    ----------
    name : str
        One of ``DESCRIPTIONS``.
    time : float
        Simulated time of the last accepted state, s.
    state : dict
        That state, by name.
    detail : str
        Quantities that triggered the event.
    """

    name: str
    time: float
    state: dict
    detail: str = ""

    @property
    def message(self):
        s = self.state
        state = (
            f"p = ({s['x']:.3f}, {s['y']:.3f}, {s['z']:.3f}) m, theta = {np.rad2deg(s['theta']):.2f} deg, "
            f"psi = {np.rad2deg(s['psi']):.2f} deg, nu = ({s['u']:.3g}, {s['v']:.3g}, {s['w']:.3g}, "
            f"{s['q']:.3g}, {s['r']:.3g})"
        )
        detail = f" ({self.detail})" if self.detail else ""
        return f"{self.name} at t = {self.time:.2f} s: {DESCRIPTIONS[self.name]}{detail}; state: {state}"

    def as_dict(self):
        return {"name": self.name, "time": self.time, "message": self.message, "detail": self.detail,
                "state": {k: float(v) for k, v in self.state.items()}}


def detail(name, *, det, det_threshold, theta, theta_limit_deg, t_step, last_det):
    """The quantities behind an event, worded for its message.

    Parameters
    ----------
    name : str
        The event.
    det : float
        det(I - G) of the step that triggered the event (decoupling).
    theta : float
        Pitch of the last accepted state, rad (pitch limit).
    t_step : float
        Time at the start of the step that failed (non-finite state).
    last_det : float
        The last recorded det(I - G).
    """
    if name == DECOUPLING:
        return f"det(I - G) = {det:.3g}, threshold {det_threshold:g}"
    if name == THETA_LIMIT:
        return f"theta = {math.degrees(theta):.2f} deg, limit {theta_limit_deg:g} deg"
    if name in (NON_FINITE, DIVERGED):
        return f"during the step from t = {t_step:.2f} s; last det(I - G) = {last_det:.3g}"
    return ""
