"""Tracking errors and virtual controls: Eq. (6)-(8), (14)-(18), (23)-(25), (47).

The SymPy twin of the errors and virtual controls of
``derivation/controller.py`` (docs/law.md §1, §6, §9). Conventions:

* ``(e_x, e_y, e_z) = R^T (p - p_d)`` with ``R = Rz(psi) Ry(theta)``
  (Eq. 6 with ``J`` read as ``R^T``; docs/model.md §2);
  ``e_theta = theta - theta_d``, ``e_psi = psi - psi_d`` (``psi_d`` by
  atan2, docs/reference.md §3).
* ``e = sqrt(1 + e_x^2 + e_y^2 + e_z^2)``; written here in the equivalent
  rotation-invariant form ``sqrt(1 + |p - p_d|^2)`` (shorter derivatives).
* ``alpha = v_t sin(e_psi)``, ``beta = v_p sin(e_theta)`` (Eq. 16);
  ``u_d, alpha_d, beta_d`` as Eq. (17) (right as printed).
* ``r_d, q_d`` as Eq. (23) with ``alpha_d'``, ``beta_d'`` the total time
  derivatives along the controller's model (docs/law.md §5). They do not
  depend on ``tau`` (the model's ``v'`` and ``w'`` are unactuated).
* The appendix law of Xu et al. (Eq. 47) has ``cos(e_psi)``,
  ``cos(e_theta)`` in the denominators and ``l_i = k_i`` (docs/law.md §6).

Design options (docs/law.md §9, docs/default_scenario.md §3)
-----------------------------------------------------------
The same backstepping with three structural choices, each derived here
from its definition rather than written out:

``position_lyapunov``
    ``"quadratic"``: ``V1 = |p_e|^2 / 2`` (Eq. 14); ``"sqrt"``:
    ``V1 = sqrt(1 + |p_e|^2) - 1`` (D2). Along Eq. (8) the rotation terms
    drop out of ``p_e . p_e'``, so ``V1' = sum_i dV1/de_i (...)_i`` and the
    cross terms that Steps 2-3 must cancel are the gradient
    ``c_i = dV1/de_i = 2 (dV1/dP) e_i`` (``P = |p_e|^2``): ``e_i`` or
    ``e_i / e`` (:func:`position_coupling`). They enter ``tau_u`` (with
    ``e_u``), ``r_d`` (with ``e_alpha``) and ``q_d`` (with ``e_beta``).
``feedforward``
    Whether ``alpha_d``, ``beta_d`` carry the ``-v`` and ``+w`` of Eq. (17)
    (D3: without them sway and heave are perturbations of Step 1).
``velocity_limit``
    The smooth limit ``x / sqrt(1 + (x / b)^2)`` of ``alpha_d`` with
    ``b = vmax v_t`` and of ``beta_d`` with ``b = vmax v_p`` (D4;
    ``vmax`` = ``virtual_velocity_max``, the identity at ``vmax = inf``);
    ``alpha_d'``, ``beta_d'`` are then taken through the limit.
"""
from functools import lru_cache

import sympy as sp

from .model import controller_model_rhs, plant_rhs, rotation, total_derivative
from .reference import printed_eq8_speeds, reference_quantities
from .symbols import symbols

__all__ = ["POSITION_LYAPUNOV", "v1_function", "position_coupling",
           "smooth_limit", "error_variables", "xu_virtual_controls",
           "eq8_derived", "eq8_expected"]

#: The position Lyapunov functions of Step 1 (docs/law.md §1, §9).
POSITION_LYAPUNOV = ("quadratic", "sqrt")


def v1_function(kind, P):
    """``V1`` as a function of ``P = e_x^2 + e_y^2 + e_z^2``.

    Parameters
    ----------
    kind : {"quadratic", "sqrt"}
        ``P / 2`` (Eq. 14) or ``sqrt(1 + P) - 1`` (docs/default_scenario.md
        D2).
    P : sympy.Expr
    """
    if kind == "quadratic":
        return P / 2
    if kind == "sqrt":
        return sp.sqrt(1 + P) - 1
    raise ValueError(f"unknown position Lyapunov function {kind!r}; "
                     f"allowed: {POSITION_LYAPUNOV}")


def position_coupling(kind, e_body, P):
    """The position cross terms ``c_i = dV1/de_i`` of Step 1.

    ``V1`` depends on the body-frame errors only through ``P = |p_e|^2``,
    so ``dV1/de_i = 2 (dV1/dP) e_i``; ``dV1/dP`` is taken symbolically and
    then evaluated at the given ``P``.

    Parameters
    ----------
    kind : {"quadratic", "sqrt"}
    e_body : sequence of 3 sympy.Expr
        ``(e_x, e_y, e_z)``.
    P : sympy.Expr
        ``|p_e|^2`` (any equivalent form, e.g. ``|p - p_d|^2``).

    Returns
    -------
    tuple
        ``(c_x, c_y, c_z)``: ``(e_x, e_y, e_z)`` for ``"quadratic"``,
        ``(e_x, e_y, e_z) / sqrt(1 + P)`` for ``"sqrt"``.
    """
    dummy = sp.Dummy("P", nonnegative=True)
    factor = (2 * sp.diff(v1_function(kind, dummy), dummy)).subs(dummy, P)
    return tuple(factor * e_i for e_i in e_body)


def smooth_limit(x, bound):
    """``x / sqrt(1 + (x / bound)^2)``: odd, increasing, ``|.| < bound``.

    Slope 1 at 0, the identity for ``bound = inf`` (docs/law.md §9).
    """
    return x / sp.sqrt(1 + (x / bound) ** 2)


@lru_cache(maxsize=None)
def _errors(position_lyapunov="quadratic", feedforward=True,
            velocity_limit=False):
    s = symbols()
    ref = reference_quantities()
    v_t, v_p = ref["v_t"], ref["v_p"]
    dp = sp.Matrix([s.x - s.x_d, s.y - s.y_d, s.z - s.z_d])
    exyz = rotation().T * dp
    e_x, e_y, e_z = exyz
    e_theta = s.theta - ref["theta_d"]
    e_psi = s.psi - ref["psi_d"]
    P = dp.dot(dp)  # = e_x^2 + e_y^2 + e_z^2 (R is orthogonal)
    e = sp.sqrt(1 + P)
    c_x, c_y, c_z = position_coupling(position_lyapunov, (e_x, e_y, e_z), P)
    alpha = v_t * sp.sin(e_psi)
    beta = v_p * sp.sin(e_theta)
    u_d = (-s.k1 * e_x / e + v_p * sp.sin(ref["theta_d"]) * sp.sin(s.theta)
           + v_t * sp.cos(s.theta) * sp.cos(e_psi))
    ff = 1 if feedforward else 0
    alpha_d_raw = -s.k2 * e_y / e - ff * s.v
    beta_d_raw = (s.k3 * e_z / e - v_t * sp.sin(s.theta) * (sp.cos(e_psi) - 1)
                  + ff * s.w)
    if velocity_limit:
        alpha_d = smooth_limit(alpha_d_raw, s.virtual_velocity_max * v_t)
        beta_d = smooth_limit(beta_d_raw, s.virtual_velocity_max * v_p)
    else:
        alpha_d, beta_d = alpha_d_raw, beta_d_raw
    e_u = s.u - u_d
    e_alpha = alpha - alpha_d
    e_beta = beta - beta_d
    model = controller_model_rhs()
    alpha_d_dot = total_derivative(alpha_d, model)
    beta_d_dot = total_derivative(beta_d, model)
    # Eq. (23), with the cross terms of V1 (c_y = e_y, c_z = e_z for Eq. 14)
    num_r = (-s.k4 * e_alpha - c_y + alpha_d_dot
             - ref["v_t_dot"] * sp.sin(e_psi))
    num_q = (-s.k5 * e_beta + c_z + beta_d_dot
             - ref["v_p_dot"] * sp.sin(e_theta))
    r_d = num_r * sp.cos(s.theta) / v_t + ref["psi_d_dot"] * sp.cos(s.theta)
    q_d = num_q / v_p + ref["theta_d_dot"]
    delta1 = (r_d - ref["psi_d_dot"] * sp.cos(s.theta)) * (sp.cos(e_psi) - 1)
    delta2 = (q_d - ref["theta_d_dot"]) * (sp.cos(e_theta) - 1)
    return {
        "dp": dp, "e_x": e_x, "e_y": e_y, "e_z": e_z,
        "e_theta": e_theta, "e_psi": e_psi, "e": e,
        "V1": v1_function(position_lyapunov, P),
        "coupling": (c_x, c_y, c_z),
        "alpha": alpha, "beta": beta,
        "u_d": u_d, "alpha_d": alpha_d, "beta_d": beta_d,
        "alpha_d_raw": alpha_d_raw, "beta_d_raw": beta_d_raw,
        "e_u": e_u, "e_alpha": e_alpha, "e_beta": e_beta,
        "alpha_d_dot": alpha_d_dot, "beta_d_dot": beta_d_dot,
        "num_r": num_r, "num_q": num_q,
        "r_d": r_d, "q_d": q_d, "e_r": s.r - r_d, "e_q": s.q - q_d,
        "delta1": delta1, "delta2": delta2,
        "delta": (e_alpha * v_t * delta1 / sp.cos(s.theta)
                  + e_beta * v_p * delta2),
    }



def error_variables(position_lyapunov="quadratic", feedforward=True,
                    velocity_limit=False):
    """Errors and virtual controls of Sections 2-3 (Eq. 6-7, 16-18, 23-25).

    Parameters
    ----------
    position_lyapunov : {"quadratic", "sqrt"}
        ``V1`` of Step 1 (module docstring); ``"quadratic"`` is the paper's.
    feedforward : bool
        ``-v``, ``+w`` in ``alpha_d``, ``beta_d`` (Eq. 17) or not.
    velocity_limit : bool
        Smooth limit of ``alpha_d``, ``beta_d`` (docs/law.md §9).

    Returns
    -------
    dict
        ``e_x, e_y, e_z`` (Eq. 6, ``R^T (p - p_d)``), ``e_theta, e_psi``,
        ``e`` (``sqrt(1 + e_x^2 + e_y^2 + e_z^2)``), ``V1`` and its
        ``coupling`` terms ``(c_x, c_y, c_z)``, ``alpha, beta`` (Eq. 16),
        ``u_d, alpha_d, beta_d`` (Eq. 17, limited if asked; the unlimited
        ``alpha_d_raw, beta_d_raw``), ``e_u, e_alpha, e_beta`` (Eq. 18),
        ``alpha_d_dot, beta_d_dot`` (total derivatives along the
        controller's model, docs/law.md §5), ``r_d, q_d`` (Eq. 23),
        ``e_r, e_q`` (Eq. 24), ``delta1, delta2`` (Eq. 25), ``delta``
        (Eq. 27), the numerators ``num_r, num_q`` of Eq. (23) and ``dp``
        (``p - p_d``). All in plain symbols. The defaults are the paper's.
    """
    return dict(_errors(position_lyapunov, feedforward, velocity_limit))


@lru_cache(maxsize=None)
def _xu(position_lyapunov="quadratic", feedforward=True,
        velocity_limit=False):
    s = symbols()
    ev = _errors(position_lyapunov, feedforward, velocity_limit)
    ref = reference_quantities()
    r_d = (ev["num_r"] * sp.cos(s.theta) / (ref["v_t"] * sp.cos(ev["e_psi"]))
           + ref["psi_d_dot"] * sp.cos(s.theta))
    q_d = (ev["num_q"] / (ref["v_p"] * sp.cos(ev["e_theta"]))
           + ref["theta_d_dot"])
    return {"r_d": r_d, "q_d": q_d, "e_r": s.r - r_d, "e_q": s.q - q_d}


def xu_virtual_controls(position_lyapunov="quadratic", feedforward=True,
                        velocity_limit=False):
    """Virtual controls of the appendix law, Eq. (47)-(48), ``l_i = k_i``.

    Parameters
    ----------
    position_lyapunov, feedforward, velocity_limit
        As :func:`error_variables`.

    Returns
    -------
    dict
        ``r_d, q_d`` (Eq. 47: Eq. 23 divided by ``cos(e_psi)``,
        ``cos(e_theta)``) and ``e_r, e_q`` (Eq. 48). ``u_d``, ``alpha_d``,
        ``beta_d`` are those of :func:`error_variables` (docs/law.md §6).
    """
    return dict(_xu(position_lyapunov, feedforward, velocity_limit))


def eq8_derived():
    """Eq. (8) derived: time derivative of the errors along Eq. (3).

    Returns
    -------
    sympy.Matrix
        ``d/dt (e_x, e_y, e_z, e_theta, e_psi)`` along the plant kinematics
        and the reference jet (no dynamics needed).
    """
    ev = _errors()
    rhs = plant_rhs()
    vec = sp.Matrix([ev["e_x"], ev["e_y"], ev["e_z"], ev["e_theta"],
                     ev["e_psi"]])
    return total_derivative(vec, rhs)


def eq8_expected(speeds="reference"):
    """Right side of Eq. (8) as printed, with a choice for ``v_p, v_r``.

    Parameters
    ----------
    speeds : {"reference", "printed"}
        ``"reference"``: ``v_p, v_r`` are the reference speeds
        ``|p_d'|`` and ``v_t`` (docs/reference.md §3). ``"printed"``: the literal
        ``sqrt(x_d^2 + y_d^2 + z_d^2)`` and ``sqrt(x_d^2 + y_d^2)``.

    Returns
    -------
    sympy.Matrix
        The five rows of Eq. (8) in plain symbols.
    """
    s = symbols()
    ev = _errors()
    ref = reference_quantities()
    if speeds == "reference":
        v_p, v_r = ref["v_p"], ref["v_t"]
    elif speeds == "printed":
        v_p, v_r = printed_eq8_speeds()
    else:
        raise ValueError(speeds)
    e_x, e_y, e_z, e_psi = ev["e_x"], ev["e_y"], ev["e_z"], ev["e_psi"]
    th, thd = s.theta, ref["theta_d"]
    tan, sin, cos = sp.tan, sp.sin, sp.cos
    return sp.Matrix([
        s.u + s.r * e_y - s.q * e_z - v_p * sin(thd) * sin(th)
        - v_r * cos(th) * cos(e_psi),
        s.v - s.r * e_x - e_z * s.r * tan(th) + v_r * sin(e_psi),
        s.w + s.q * e_x + e_y * s.r * tan(th) + v_p * sin(thd) * cos(th)
        - v_r * sin(th) * cos(e_psi),
        s.q - ref["theta_d_dot"],
        s.r / cos(th) - ref["psi_d_dot"],
    ])
