"""Independent SymPy derivation of the seed paper's mathematics.

The paper is ``paper/seed-paper.txt`` ("Three-dimensional trajectory
tracking for underactuated AUVs with bio-inspired velocity regulation");
the conventions are SPEC.md. This package re-derives the model, the error
variables, the control law, the closed loop and the Lyapunov argument with
SymPy only, independently of the CasADi implementation in ``derivation/``,
and records every place where the paper's printed equations differ from the
derivation, each backed by a check that computes its verdict.

Modules
-------
symbols       project symbols and the numbers of SPEC 2-5
reference     Eq. (5), (8) reference quantities, Section 5 trajectory
dynamics      Eq. (1), (3), (4), (28), (30); estimator; total derivative
errors        Eq. (6)-(8), (16)-(18), (23)-(25), (47)
control       Eq. (29), (52): implicit law, G, F, det(I - G)
closed_loop   closed loop, Eq. (35)
lyapunov      Eq. (14)-(46)
checks_model, checks_proof, errata
              the errata as data with computed checks
numeric       lambdify / random-point helpers

Everything heavy is built lazily on first call and cached.
"""
from .symbols import symbols, paper_values
from .reference import reference_quantities, trajectory_pieces, jet_at
from .dynamics import (plant_rhs, controller_model_rhs, regulator_rhs,
                       estimator_rhs, total_derivative, rotation, f_terms)
from .errors import error_variables, xu_virtual_controls
from .control import control_law, decoupling_closed_form, VARIANTS, \
    REGULATORS
from .closed_loop import closed_loop_rhs, error_dynamics, printed_eq35
from .lyapunov import lyapunov
from .errata import ERRATA, Erratum, run_checks, report_markdown

__all__ = [
    "symbols", "paper_values", "reference_quantities", "trajectory_pieces",
    "jet_at", "plant_rhs", "controller_model_rhs", "regulator_rhs",
    "estimator_rhs", "total_derivative", "rotation", "f_terms",
    "error_variables", "xu_virtual_controls", "control_law",
    "decoupling_closed_form", "VARIANTS", "REGULATORS", "closed_loop_rhs",
    "error_dynamics", "printed_eq35", "lyapunov", "ERRATA", "Erratum",
    "run_checks", "report_markdown",
]
