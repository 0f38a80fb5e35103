"""Events that end a run early, with a message naming the event, time and state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import backend

#: Event names by the code the rollout returns.
CODE_NAMES = {
    backend.EV_NONFINITE: "non_finite_state",
    backend.EV_THETA: "theta_limit",
    backend.EV_DET: "decoupling_singularity",
}
#: Events raised by the Python loop itself.
WALL_TIME = "wall_time_limit"
INTERRUPTED = "interrupted"

DESCRIPTIONS = {
    "non_finite_state": "the step produced a non-finite state or det(I - G)",
    "theta_limit": "abs(theta) reached the pitch limit (Assumption 3)",
    "decoupling_singularity": "det(I - G) fell below the threshold or changed sign (SPEC 7)",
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
