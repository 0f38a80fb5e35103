"""Tuning with exact gradients: sensitivities of a whole run, objectives by name, L-BFGS-B.

``sensitivity`` (forward sensitivities and the adjoint sweep, the compiled extension
``_sensitivity``), ``objectives`` (weighted objectives of the running costs, parsed, never
evaluated), ``optimize`` (the optimiser over named parameters, robust over a campaign's
conditions).  ``auvsim.tune.tune(...)`` is :func:`auvsim.tune.optimize.tune`.
"""

from ..lazy import exports

_LAZY = {"tune": ".optimize", **{name: f".{name}" for name in ("objectives", "optimize", "sensitivity")}}

__all__ = ["tune"]

__getattr__, __dir__ = exports(__name__, _LAZY)
