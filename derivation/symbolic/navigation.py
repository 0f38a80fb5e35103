"""The SymPy twin of the navigation filter's model (``derivation/navigation.py``), from docs/navigation.md §1-§2.

The dead-reckoning rates f(x, u, w, k) and the measurement maps h_k(x), and their Jacobians derived
symbolically: ``df/dx``, ``df/dw`` and ``dh_k/dx``, which the EKF's predict and update take from
CasADi's automatic differentiation (tests/test_navigation.py holds the two against each other at
random points). The rotation is the paper's R = Rz(psi) Ry(theta) (:func:`.model.rotation`). The names
are written out here, not taken from derivation/layout.py, so that a reordered layout shows as a difference.
"""

from __future__ import annotations

import sympy as sp

from .model import plant_rhs_in_current, rotation
from .symbols import symbols

#: The states whose sensors are biased, in the filter's order.
BIASED = ("q", "r", "x", "y", "z", "theta", "psi", "u", "v", "w")
STATE = sp.symbols("x y z theta psi u v w c_n c_e " + " ".join(f"b_{n}" for n in BIASED), real=True)
INPUT = sp.symbols("q_m r_m", real=True)
NOISE = sp.symbols("w_q w_r w_u w_v w_w w_cn w_ce " + " ".join(f"w_b{n}" for n in BIASED), real=True)
DECAY = sp.symbols(" ".join(f"k_b_{n}" for n in BIASED), real=True)
#: The model-aided process's applied surge force and the controller's model of the vehicle (Eq. 4's parameters).
FORCE = sp.Symbol("tau_u_applied", real=True)
MODEL = sp.symbols("m11 m22 m33 m55 m66 X_u X_uu Y_v Y_vv Z_w Z_ww M_q M_qq N_r N_rr W_GM m", real=True)


def _state():
    return dict(zip((str(s) for s in STATE), STATE))


def _rates(acceleration):
    s = _state()
    noise = dict(zip((str(n) for n in NOISE), NOISE))
    q = INPUT[0] - s["b_q"] + noise["w_q"]
    r = INPUT[1] - s["b_r"] + noise["w_r"]
    p_dot = rotation(s["theta"], s["psi"]) * sp.Matrix([s["u"], s["v"], s["w"]])
    nu_dot = acceleration(s, q, r)
    biases = [-k * s[f"b_{n}"] + noise[f"w_b{n}"] for k, n in zip(DECAY, BIASED)]
    return sp.Matrix([*p_dot, q, r / sp.cos(s["theta"]), nu_dot[0] + noise["w_u"], nu_dot[1] + noise["w_v"],
                      nu_dot[2] + noise["w_w"], noise["w_cn"], noise["w_ce"], *biases])


def rates():
    """f(x, u, w, k) (docs/navigation.md §1): p' = R nu, theta' = q, psi' = r / cos(theta) with q = q_m - b_q + w_q,
    r = r_m - b_r + w_r (Eq. 3); nu' = (w_u, w_v, w_w), the current's rates its noises; b' = -k_b b + w_b."""
    return _rates(lambda s, q, r: (0, 0, 0))


def model_aided_rates():
    """f of the model-aided process (docs/navigation.md §1): as :func:`rates`, with (u, v, w)' from the plant in a
    current of the derivation (:func:`.model.plant_rhs_in_current`, Eq. 4 on the velocity through the water): the
    current constant, (c_n, c_e, 0); no disturbance; the rates those of the gyros less their biases; the surge
    force ``FORCE``; the vehicle ``MODEL``."""
    d = symbols()
    rhs = plant_rhs_in_current()

    def acceleration(s, q, r):
        subs = {d.q: q, d.r: r, d.current[0]: s["c_n"], d.current[1]: s["c_e"], d.current[2]: 0,
                d.tau[0]: FORCE, d.tau[1]: 0, d.tau[2]: 0}
        subs.update({c: 0 for c in (*d.current_rate, *d.current_acceleration, *d.omega)})
        subs.update({d.all[str(m)]: m for m in MODEL})
        return [rhs[d.all[n]].xreplace(subs) for n in ("u", "v", "w")]

    return _rates(acceleration)


def measurements():
    """h_k(x) of every measurement (docs/navigation.md §2): each state plus its sensor's bias, and the DVL's
    water track nu - R^T (c_n, c_e, 0) plus its bias."""
    s = _state()

    def biased(*names):
        return sp.Matrix([s[n] + s[f"b_{n}"] for n in names])

    water = biased("u", "v", "w") - rotation(s["theta"], s["psi"]).T * sp.Matrix([s["c_n"], s["c_e"], 0])
    return {"position": biased("x", "y"), "depth": biased("z"), "attitude": biased("theta", "psi"),
            "velocity": biased("u", "v", "w"), "water_velocity": water}


def jacobians():
    """``{"f": f, "f_x": df/dx, "f_w": df/dw, "fm", "fm_x", "fm_w" (the model-aided process's), "h_<k>": dh_k/dx}``
    as SymPy matrices (the rates themselves too: the force enters them, not their Jacobians in x)."""
    f, fm = rates(), model_aided_rates()
    out = {"f": f, "f_x": f.jacobian(sp.Matrix(STATE)), "f_w": f.jacobian(sp.Matrix(NOISE)),
           "fm": fm, "fm_x": fm.jacobian(sp.Matrix(STATE)), "fm_w": fm.jacobian(sp.Matrix(NOISE))}
    out.update({f"h_{name}": h.jacobian(sp.Matrix(STATE)) for name, h in measurements().items()})
    return out
