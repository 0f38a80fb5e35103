"""The SymPy twin of the navigation filter's model (``derivation/navigation.py``), from docs/navigation.md §1-§2.

The dead-reckoning rates f(x, u, w) and the measurement maps h_k(x), and their Jacobians derived
symbolically: ``df/dx``, ``df/dw`` and ``dh_k/dx``, which the EKF's predict and update take from
CasADi's automatic differentiation (tests/test_navigation.py holds the two against each other at
random points). The rotation is the paper's R = Rz(psi) Ry(theta) (:func:`.model.rotation`).
"""

from __future__ import annotations

import sympy as sp

from .model import rotation

STATE = sp.symbols("x y z theta psi u v w b_q b_r c_n c_e", real=True)
INPUT = sp.symbols("q_m r_m", real=True)
NOISE = sp.symbols("w_q w_r w_u w_v w_w w_bq w_br w_cn w_ce", real=True)


def rates():
    """f(x, u, w) (docs/navigation.md §1): p' = R nu, theta' = q, psi' = r / cos(theta) with q = q_m - b_q + w_q,
    r = r_m - b_r + w_r (Eq. 3); nu' = (w_u, w_v, w_w); the biases' and the current's rates their noises."""
    x, y, z, theta, psi, u, v, w, b_q, b_r, c_n, c_e = STATE
    q = INPUT[0] - b_q + NOISE[0]
    r = INPUT[1] - b_r + NOISE[1]
    p_dot = rotation(theta, psi) * sp.Matrix([u, v, w])
    return sp.Matrix([*p_dot, q, r / sp.cos(theta), *NOISE[2:]])


def measurements():
    """h_k(x) of every measurement (docs/navigation.md §2): the fixes of the states they measure, and the DVL's
    water track nu - R^T (c_n, c_e, 0)."""
    x, y, z, theta, psi, u, v, w, b_q, b_r, c_n, c_e = STATE
    water = sp.Matrix([u, v, w]) - rotation(theta, psi).T * sp.Matrix([c_n, c_e, 0])
    return {"position": sp.Matrix([x, y]), "depth": sp.Matrix([z]), "attitude": sp.Matrix([theta, psi]),
            "velocity": sp.Matrix([u, v, w]), "water_velocity": water}


def jacobians():
    """``{"f_x": df/dx, "f_w": df/dw, "h_<k>": dh_k/dx}`` as SymPy matrices (at w = 0 for f_x: f_x does not
    depend on w)."""
    f = rates()
    out = {"f_x": f.jacobian(sp.Matrix(STATE)), "f_w": f.jacobian(sp.Matrix(NOISE))}
    out.update({f"h_{name}": h.jacobian(sp.Matrix(STATE)) for name, h in measurements().items()})
    return out
