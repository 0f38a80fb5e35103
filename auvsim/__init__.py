"""auvsim: verified mathematics and fast compiled simulation of the 3-D
trajectory-tracking controller with bio-inspired velocity regulation for an
underactuated AUV (see README.md and docs/).

Main entry points: :func:`load_scenario`, :func:`simulate`, :func:`evaluate`,
and :data:`STATE_NAMES`, the order of the closed-loop state vector.  The
modules are listed in ``auvsim/README.md``.
"""

from .core.simulation import evaluate, simulate
from .exceptions import ArgumentError, AuvsimError, ScenarioError
from .manifest import OUTPUT_NAMES, PARAM_NAMES, STATE_NAMES
from .scenario import Scenario, load_scenario

__all__ = [
    "ArgumentError",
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
