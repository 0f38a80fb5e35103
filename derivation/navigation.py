"""The navigation filter: an extended Kalman filter between the sensors and the controller (docs/navigation.md).

A *direct* (total-state) discrete EKF, built in CasADi with exact Jacobians:

- :func:`build_ekf` makes the filter of any discrete process map ``x_next = step(x, u, w, dt)`` (``w``
  the process noise, zero in the mean) and any measurement maps ``h_k(x)``: ``predict`` propagates
  the mean through the step and the covariance through its Jacobians,
  ``P' = A P A^T + L (Q_c / dt) L^T`` with ``A = d step/d x``, ``L = d step/d w`` at ``w = 0``
  (white noise of power spectral density ``Q_c``, held over the step); ``update_<k>`` fuses one
  sensor group: innovation ``y = z - h(x)`` (angles wrapped), ``S = H P H^T + R``, the normalised
  innovation squared ``NIS = y^T S^-1 y``, gated (``NIS > gate``: the measurement is rejected and
  the estimate left as it is), gain ``K = P H^T S^-1`` and Joseph's form
  ``P+ = (I - K H) P (I - K H)^T + K R K^T``, symmetrised.
- :func:`kinematic_model` is the AUV's dead-reckoning model on the paper's 5-DOF kinematics (Eq. 3):
  state :data:`NAV_STATES`, inputs the gyro rates, measurements the sensor groups of
  docs/environment.md §3 (position fix, depth, AHRS attitude, DVL bottom-track velocity) and a DVL
  water-track velocity, which is what makes the current observable (docs/navigation.md §2).

Matrices are SX of their shape; a covariance enters and leaves as its nx x nx matrix (column-major
when flattened, as CasADi stores it).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import model
from .baseline import ssa

#: The filter's state: position (earth, m), pitch and heading (rad), body velocity over the ground (m/s),
#: the gyros' biases (rad/s) and the horizontal water current (earth, m/s).
NAV_STATES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "b_q", "b_r", "c_n", "c_e")
#: The process inputs: the gyros' measured pitch and yaw rates (rad/s).
NAV_INPUTS = ("q_m", "r_m")
#: The process noise (white, power spectral densities in ``Q_c``): gyro noise (rad/s), the velocity's
#: random walk (acceleration, m/s^2), the biases' random walk (rad/s^2), the current's (m/s^2).
NAV_NOISE = ("w_q", "w_r", "w_u", "w_v", "w_w", "w_bq", "w_br", "w_cn", "w_ce")
#: Each measurement's components and which of them are angles (their innovation is wrapped to (-pi, pi]).
NAV_MEASUREMENTS = {
    "position": (("x", "y"), ()),
    "depth": (("z",), ()),
    "attitude": (("theta", "psi"), (1,)),
    "velocity": (("u", "v", "w"), ()),                 # DVL bottom track: the velocity over the ground
    "water_velocity": (("u_r", "v_r", "w_r"), ()),     # DVL water track: the velocity through the water
}


@dataclass(frozen=True)
class FilterModel:
    """What :func:`build_ekf` needs: the sizes, the process step and the measurement maps.

    ``step(x, u, w, dt)`` is the discrete process map; ``measurements`` maps a name to
    ``(h, angle_indices)`` with ``h(x)`` the predicted measurement.
    """

    nx: int
    nu: int
    nw: int
    step: object
    measurements: dict


def build_ekf(fm, prefix="nav"):
    """The EKF of ``fm`` as CasADi functions (see the module docstring).

    Returns
    -------
    dict of ca.Function
        ``predict(x, P, u, dt, Qc) -> (x_next, P_next)`` and, per measurement ``k``,
        ``update_k(x, P, z, R, gate) -> (x_new, P_new, innovation, nis, accepted)``, where ``R`` is the
        diagonal of the measurement noise covariance and ``accepted`` is 1 or 0.
    """
    x = ca.SX.sym("x", fm.nx)
    P = ca.SX.sym("P", fm.nx, fm.nx)
    u = ca.SX.sym("u", fm.nu)
    w = ca.SX.sym("w", fm.nw)
    dt = ca.SX.sym("dt")
    Qc = ca.SX.sym("Qc", fm.nw)
    stepped = fm.step(x, u, w, dt)
    mean = ca.substitute(stepped, w, ca.DM.zeros(fm.nw))
    A = ca.substitute(ca.jacobian(stepped, x), w, ca.DM.zeros(fm.nw))
    L = ca.substitute(ca.jacobian(stepped, w), w, ca.DM.zeros(fm.nw))
    P_next = ca.mtimes([A, P, A.T]) + ca.mtimes([L, ca.diag(Qc / dt), L.T])
    out = {"predict": ca.Function(f"{prefix}_predict", [x, P, u, dt, Qc], [mean, 0.5 * (P_next + P_next.T)],
                                  ["x", "P", "u", "dt", "Qc"], ["x_next", "P_next"])}
    for name, (h_of, angles) in fm.measurements.items():
        h = h_of(x)
        m = h.numel()
        z = ca.SX.sym("z", m)
        R = ca.SX.sym("R", m)
        gate = ca.SX.sym("gate")
        H = ca.jacobian(h, x)
        y = z - h
        y = ca.vertcat(*(ssa(y[i]) if i in angles else y[i] for i in range(m)))
        S = ca.mtimes([H, P, H.T]) + ca.diag(R)
        S_inv = ca.inv(S) if m <= 3 else ca.solve(S, ca.DM.eye(m))  # at most 3x3 here: closed form
        nis = ca.mtimes([y.T, S_inv, y])
        K = ca.mtimes([P, H.T, S_inv])
        I_KH = ca.DM.eye(fm.nx) - ca.mtimes(K, H)
        P_joseph = ca.mtimes([I_KH, P, I_KH.T]) + ca.mtimes([K, ca.diag(R), K.T])
        accepted = nis <= gate
        out[f"update_{name}"] = ca.Function(
            f"{prefix}_update_{name}", [x, P, z, R, gate],
            [ca.if_else(accepted, x + ca.mtimes(K, y), x), ca.if_else(accepted, 0.5 * (P_joseph + P_joseph.T), P),
             y, nis, ca.if_else(accepted, 1, 0)],
            ["x", "P", "z", "R", "gate"], ["x_new", "P_new", "innovation", "nis", "accepted"])
    return out


def kinematic_rates(x, u, w):
    """Dead reckoning (docs/navigation.md §1): Eq. (3) with the gyros' rates less their biases, the velocity,
    the biases and the current as random walks."""
    theta, psi = x[3], x[4]
    q = u[0] - x[8] + w[0]
    r = u[1] - x[9] + w[1]
    pose = model.kinematics(theta, psi, ca.vertcat(x[5], x[6], x[7], q, r))
    return ca.vertcat(pose, w[2], w[3], w[4], w[5], w[6], w[7], w[8])


def rk4(rates, x, u, w, dt):
    """One classical RK4 step of ``rates(x, u, w)`` with ``u`` and ``w`` held over the step."""
    k1 = rates(x, u, w)
    k2 = rates(x + dt / 2 * k1, u, w)
    k3 = rates(x + dt / 2 * k2, u, w)
    k4 = rates(x + dt * k3, u, w)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _water_velocity(x):
    """The DVL water track: the body velocity through the water, nu - R^T (c_n, c_e, 0)."""
    current_body = ca.mtimes(model.rotation(x[3], x[4]).T, ca.vertcat(x[10], x[11], 0))
    return ca.vertcat(x[5], x[6], x[7]) - current_body


def kinematic_model():
    """The AUV's dead-reckoning filter model (:class:`FilterModel` over :data:`NAV_STATES`)."""
    index = {n: i for i, n in enumerate(NAV_STATES)}

    def pick(names):
        return lambda x: ca.vertcat(*(x[index[n]] for n in names))

    measurements = {name: (_water_velocity if name == "water_velocity" else pick(components), angles)
                    for name, (components, angles) in NAV_MEASUREMENTS.items()}
    return FilterModel(nx=len(NAV_STATES), nu=len(NAV_INPUTS), nw=len(NAV_NOISE),
                       step=lambda x, u, w, dt: rk4(kinematic_rates, x, u, w, dt), measurements=measurements)
