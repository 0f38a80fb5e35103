"""auvsim: verified mathematics and fast compiled simulation of the 3-D
trajectory-tracking controller with bio-inspired velocity regulation for an
underactuated AUV (see README.md and SPEC.md).

Main entry points: :func:`load_scenario`, :func:`simulate`, :func:`evaluate`,
and :data:`STATE_NAMES`, the order of the closed-loop state vector.
"""

from .errors import AuvsimError, ScenarioError
from .manifest import OUTPUT_NAMES, PARAM_NAMES, STATE_NAMES
from .scenario import Scenario, load_scenario
from .simulate import evaluate, simulate

__all__ = [
    "AuvsimError",
    "OUTPUT_NAMES",
    "PARAM_NAMES",
    "STATE_NAMES",
    "Scenario",
    "ScenarioError",
    "evaluate",
    "load_scenario",
    "simulate",
]
