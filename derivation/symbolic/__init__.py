"""Independent SymPy derivation of the seed paper's mathematics.

The paper is ``paper/seed-paper.txt`` ("Three-dimensional trajectory
tracking for underactuated AUVs with bio-inspired velocity regulation");
the conventions are those of docs/model.md, docs/reference.md and
docs/law.md. This package re-derives the model, the error variables, the
control law, the closed loop and the Lyapunov argument with SymPy only,
independently of the CasADi implementation in ``derivation/``, and records
every place where the paper's printed equations differ from the
derivation, each backed by a check that computes its verdict. It also
derives every option of the CasADi builder (docs/law.md §9) and the closed
loop as simulated, so that ``derivation.crosscheck`` can hold every
generated variant against a SymPy twin.

Modules (named after their CasADi twins where they derive the same thing)
------------------------------------------------------------------------
symbols          project symbols and the numbers of docs/model.md §4-5, docs/law.md §8
reference        Eq. (5), (8) reference quantities, Section 5 trajectory
model            Eq. (1), (3), (4), (28), (30); estimator and projection;
                 total derivative (twin of ``derivation/model.py``)
tracking_errors  Eq. (6)-(8), (14)-(18), (23)-(25), (47) and the options
                 of Steps 1-2 (errors and virtual controls)
controller       Eq. (29), (52): designs, implicit law, G, F, det(I - G),
                 command filters (twin of the law in ``derivation/controller.py``)
closed_loop      closed loop, Eq. (35); the closed loop as simulated
                 (twin of ``derivation/closed_loop.py``)
baseline         docs/baselines.md §1-4: LOS / integral LOS / adaptive LOS guidance,
                 PID and sliding-mode autopilots, PythonVehicleSimulator's REMUS 100
                 autopilots on the fins (twin of ``derivation/baseline.py``)
lyapunov         Eq. (14)-(46)
checks_model, checks_proof, errata
                 the errata as data with computed checks
numeric          lambdify / random-point helpers

Everything heavy is built lazily on first call and cached.
"""
from .baseline import BaselineDesign
from .closed_loop import closed_loop_rhs, error_dynamics, printed_eq35, recorded_quantities, simulation_rhs
from .controller import LAW_FAMILIES, REGULATORS, Design, command_filter_rhs, control_law, decoupling_closed_form
from .errata import ERRATA, Erratum, report_markdown, run_checks
from .lyapunov import lyapunov
from .model import controller_model_rhs, estimator_rhs, f_terms, plant_rhs, regulator_rhs, rotation, total_derivative
from .reference import jet_at, reference_quantities, trajectory_pieces
from .symbols import paper_values, symbols
from .tracking_errors import error_variables, xu_virtual_controls

__all__ = [
    "symbols", "paper_values", "reference_quantities", "trajectory_pieces",
    "jet_at", "plant_rhs", "controller_model_rhs", "regulator_rhs",
    "estimator_rhs", "total_derivative", "rotation", "f_terms",
    "error_variables", "xu_virtual_controls", "control_law",
    "decoupling_closed_form", "LAW_FAMILIES", "REGULATORS", "Design", "BaselineDesign",
    "command_filter_rhs", "closed_loop_rhs", "error_dynamics",
    "printed_eq35", "simulation_rhs", "recorded_quantities", "lyapunov",
    "ERRATA", "Erratum", "run_checks", "report_markdown",
]
