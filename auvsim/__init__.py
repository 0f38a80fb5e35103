"""auvsim: verified mathematics and fast compiled simulation of the 3-D
trajectory-tracking controller with bio-inspired velocity regulation for an
underactuated AUV (see README.md and docs/).

Main entry points: :func:`load_scenario`, :func:`simulate`, :func:`evaluate`,
and :data:`STATE_NAMES`, the order of the closed-loop state vector.  The
modules are listed in ``auvsim/README.md``.

The entry points are imported when first used (PEP 562): ``auvsim --help``
and a Ctrl-C at the start of a command do not wait for xarray and pandas.
"""

from .exceptions import ArgumentError, AuvsimError, ScenarioError
from .lazy import exports

#: name -> the module that defines it (imported on first access)
_LAZY = {
    "evaluate": ".core.simulation",
    "simulate": ".core.simulation",
    "OUTPUT_NAMES": ".manifest",
    "PARAM_NAMES": ".manifest",
    "STATE_NAMES": ".manifest",
    "Scenario": ".scenario",
    "load_scenario": ".scenario",
    # the subpackages and modules, as attributes (``auvsim.core.simulation`` without importing it first)
    **{name: f".{name}" for name in ("campaign", "checks", "commands", "core", "files", "formatting", "interrupts",
                                     "libm", "manifest", "metric_spec", "outputs", "plants", "scenario", "signals",
                                     "tune")},
}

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


__getattr__, __dir__ = exports(__name__, _LAZY)
