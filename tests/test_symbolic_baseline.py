"""The SymPy twin of the baselines (``derivation/symbolic/baseline.py``) against docs/baselines.md §1-§4.

Independently of CasADi (``tests/test_crosscheck.py`` then holds CasADi against the twin).
"""
import numpy as np
import pytest
import sympy as sp

from derivation.symbolic import baseline as B
from derivation.symbolic import symbols
from derivation.symbolic.closed_loop import path_frame_errors
from derivation.symbolic.model import controller_model_rhs, total_derivative
from derivation.symbolic.numeric import evaluate, max_rel_error, random_points
from derivation.symbolic.reference import reference_quantities

TOL = 1e-10


def _points(n=100, seed=11, **fixed):
    return random_points(n, seed=seed, pitch_max=np.radians(80), **fixed)


def ssa_diff(a, b):
    """``a - b`` wrapped to (-pi, pi]."""
    return B.ssa(a - b)


def test_the_track_errors_are_the_path_frame_errors():
    """R(theta_p, psi_p)^T (p - p_d) (§1.1) and the tangent / normal / binormal form of the recorded ones."""
    p = _points()
    assert max_rel_error(evaluate(B.track_errors(), p), evaluate(path_frame_errors(), p)) < TOL


@pytest.mark.parametrize("family", B.BASELINE_FAMILIES)
def test_on_the_path_the_commands_are_the_path_and_the_reference(family):
    """On p_d with the guidance states at zero: theta_cmd = theta_p, psi_cmd = psi_p, u_cmd = u_ff (§1)."""
    s = symbols()
    p = _points(ilos_y=0.0, ilos_z=0.0, crab_h=0.0, crab_v=0.0)
    p.update(x=p["x_d"], y=p["y_d"], z=p["z_d"])
    ref = reference_quantities()
    theta_cmd, psi_cmd, rates = B.guidance(family)
    assert max_rel_error(evaluate(theta_cmd - ref["theta_d"], p), 0) < TOL
    assert max_rel_error(evaluate(ssa_diff(psi_cmd, ref["psi_d"]), p), 0) < TOL
    u_ff = s.x_d1 * sp.cos(s.theta) * sp.cos(s.psi) + s.y_d1 * sp.cos(s.theta) * sp.sin(s.psi) - s.z_d1 * sp.sin(s.theta)
    assert max_rel_error(evaluate(B.speed_command() - u_ff, p), 0) < TOL
    for rate in rates.values():  # the guidance states rest on the path
        assert max_rel_error(evaluate(rate, p), 0) < TOL


@pytest.mark.parametrize("family", B.BASELINE_FAMILIES)
def test_the_law_is_explicit_and_lacks_the_papers_virtual_velocities(family):
    """No rate depends on tau (§2): G = 0, det(I - G) = 1; the outputs of §4 a baseline lacks are NaN."""
    s = symbols()
    q = B.recorded_quantities(B.BaselineDesign(family=family))
    assert not q["tau"].free_symbols & set(s.tau)
    assert all(not sp.sympify(r).free_symbols & set(s.tau) for r in B.command_rates(family))
    assert q["G"] == sp.zeros(3, 3) and q["det"] == 1
    assert all(q[name] is sp.nan for name in B.NAN_OUTPUTS)


@pytest.mark.parametrize("family", B.BASELINE_FAMILIES)
def test_the_integrals_enter_their_inputs_with_a_minus_sign(family):
    """The premise of the anti-windup (§2.4): d tau_i / d int_i < 0, so tau_i e_i < 0 means that integrating
    pushes tau_i further from zero."""
    s = symbols()
    law = B.autopilots(family)
    p = _points()
    for tau, integral in zip(law["tau"], (s.int_u, s.int_theta, s.int_psi)):
        assert np.all(evaluate(sp.diff(tau, integral), p) < 0), (family, integral)


@pytest.mark.parametrize("family", ("ilos_pid", "alos_smc"))
def test_the_command_rates_by_the_chain_rule_equal_the_partial_derivatives(family):
    s = symbols()
    theta_cmd, psi_cmd, rates = B.guidance(family)
    model = {k: v.subs({w: 0 for w in s.what}) for k, v in controller_model_rhs().items()}
    partial = total_derivative(sp.Matrix([B.speed_command(), theta_cmd, psi_cmd]), {**model, **rates},
                               method="partial")
    p = _points()
    assert max_rel_error(evaluate(sp.Matrix(B.command_rates(family)), p), evaluate(partial, p)) < TOL


def test_the_anti_windup_stops_only_beyond_the_limit_and_outward():
    s = symbols()
    rate = B.anti_windup(s.int_u, s.tau_u, s.tau_max_u)  # any expression as the error
    values = {(tau, e): float(rate.subs({s.int_u: e, s.tau_u: tau, s.tau_max_u: 10}))
              for tau in (-20, -5, 5, 20) for e in (-1, 1)}
    assert values == {(-20, -1): -1, (-20, 1): 0, (-5, -1): -1, (-5, 1): 1,
                      (5, -1): -1, (5, 1): 1, (20, -1): 0, (20, 1): 1}
    assert float(rate.subs({s.int_u: 1, s.tau_u: -1e9, s.tau_max_u: sp.oo})) == 1  # no limit: never stops
