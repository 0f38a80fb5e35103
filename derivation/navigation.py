"""The navigation filter: an extended Kalman filter between the sensors and the controller (docs/navigation.md).

A *direct* (total-state) discrete EKF, built in CasADi with exact Jacobians:

- :func:`build_ekf` makes the filter of any discrete process map ``x_next = step(x, u, w, dt, k)`` (``w``
  the process noise, zero in the mean; ``k`` the model's parameters) and any measurement maps ``h_k(x)``: ``predict`` propagates
  the mean through the step and the covariance through its Jacobians,
  ``P' = A P A^T + L (Q_c / dt) L^T`` with ``A = d step/d x``, ``L = d step/d w`` at ``w = 0``
  (white noise of power spectral density ``Q_c``, held over the step); ``update_<k>`` fuses one
  sensor group: innovation ``y = z - h(x)`` (angles wrapped), ``S = H P H^T + R``, the normalised
  innovation squared ``NIS = y^T S^-1 y``, gated (``NIS > gate``: the measurement is rejected and
  the estimate left as it is), gain ``K = P H^T S^-1`` and Joseph's form
  ``P+ = (I - K H) P (I - K H)^T + K R K^T``, multiplied out (``P - K H P - (K H P)^T + K S K^T``, the same
  for any K, in O(n^2 m)); every covariance is made symmetric by mirroring its lower triangle.
- :func:`kinematic_model` is the AUV's dead-reckoning model on the paper's 5-DOF kinematics (Eq. 3):
  state :data:`NAV_STATES` (with the sensors' Gauss-Markov biases), inputs the gyro rates, measurements
  the sensor groups of docs/environment.md §3 (position fix, depth, AHRS attitude, DVL bottom-track
  velocity), each its state plus its bias, and a DVL water-track velocity, which is what makes the
  current observable (docs/navigation.md §2).

Matrices are SX of their shape; a covariance enters and leaves as its nx x nx matrix (column-major
when flattened, as CasADi stores it).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import layout, model
from .baseline import ssa
from .layout import NAV_BIASED, NAV_DECAY, NAV_FORCE, NAV_INPUTS, NAV_MODEL, NAV_NOISE, NAV_STATES, VEHICLE_PARAMS

#: Each measurement's components and which of them are angles (their innovation is wrapped to (-pi, pi]):
#: the sensor groups of the loop (``layout.NAV_UPDATES``: the position fix, depth, AHRS and DVL bottom track,
#: the velocity over the ground), whose heading is the one angle, and the DVL water track, the velocity through
#: the water.
NAV_MEASUREMENTS = {
    **{group: (names, tuple(i for i, n in enumerate(names) if n == "psi")) for group, names in layout.NAV_UPDATES},
    "water_velocity": (("u_r", "v_r", "w_r"), ()),
}


@dataclass(frozen=True)
class FilterModel:
    """What :func:`build_ekf` needs: the sizes, the process step and the measurement maps.

    ``step(x, u, w, dt, k)`` is the discrete process map (``k``: ``nk`` parameters); ``measurements`` maps a
    name to ``(h, angle_indices)`` with ``h(x)`` the predicted measurement.
    """

    nx: int
    nu: int
    nw: int
    step: object
    measurements: dict
    nk: int = 0


def symmetric(M):
    """``M``'s lower triangle mirrored: an exactly symmetric covariance, at half the cost of computing both
    triangles (the upper one is never evaluated)."""
    return ca.tril(M) + ca.tril(M, False).T


def build_ekf(fm, prefix="nav"):
    """The EKF of ``fm`` as CasADi functions (see the module docstring).

    Returns
    -------
    dict of ca.Function
        ``predict(x, P, u, dt, Qc, k) -> (x_next, P_next)`` and, per measurement ``k``,
        ``update_k(x, P, z, R, gate) -> (x_new, P_new, innovation, nis, accepted)``, where ``R`` is the
        diagonal of the measurement noise covariance and ``accepted`` is 1 or 0.
    """
    x = ca.SX.sym("x", fm.nx)
    P = ca.SX.sym("P", fm.nx, fm.nx)
    u = ca.SX.sym("u", fm.nu)
    w = ca.SX.sym("w", fm.nw)
    dt = ca.SX.sym("dt")
    Qc = ca.SX.sym("Qc", fm.nw)
    k = ca.SX.sym("k", fm.nk)
    stepped = fm.step(x, u, w, dt, k)
    mean = ca.substitute(stepped, w, ca.DM.zeros(fm.nw))
    A = ca.substitute(ca.jacobian(stepped, x), w, ca.DM.zeros(fm.nw))
    L = ca.substitute(ca.jacobian(stepped, w), w, ca.DM.zeros(fm.nw))
    P_next = ca.mtimes([A, P, A.T]) + ca.mtimes([L, ca.diag(Qc / dt), L.T])
    out = {"predict": ca.Function(f"{prefix}_predict", [x, P, u, dt, Qc, k], [mean, symmetric(P_next)],
                                  ["x", "P", "u", "dt", "Qc", "k"], ["x_next", "P_next"])}
    for name, (h_of, angles) in fm.measurements.items():
        h = h_of(x)
        m = h.numel()
        z = ca.SX.sym("z", m)
        R = ca.SX.sym("R", m)
        gate = ca.SX.sym("gate")
        H = ca.jacobian(h, x)
        y = z - h
        y = ca.vertcat(*(ssa(y[i]) if i in angles else y[i] for i in range(m)))
        HP = ca.mtimes(H, P)  # H is sparse (a selection and a bias): m x n at the cost of its nonzeros
        S = ca.mtimes(HP, H.T) + ca.diag(R)
        S_inv = ca.inv(S) if m <= 3 else ca.solve(S, ca.DM.eye(m))  # at most 3x3 here: closed form
        nis = ca.mtimes([y.T, S_inv, y])
        K = ca.mtimes(HP.T, S_inv)  # P H^T S^-1, P symmetric
        accepted = nis <= gate
        # a rejected measurement has gain 0 (and innovation 0, so that a NaN sample changes nothing): then
        # x + K y is x and the covariance below is P, exactly
        K = ca.if_else(accepted, K, ca.DM.zeros(K.shape))
        y_used = ca.if_else(accepted, y, ca.DM.zeros(m))
        # Joseph's form (I - K H) P (I - K H)^T + K R K^T, multiplied out: P - K HP - (K HP)^T + K S K^T,
        # O(n^2 m) instead of O(n^3); the same for any gain K
        KHP = ca.mtimes(K, HP)
        P_joseph = P - KHP - KHP.T + ca.mtimes([K, S, K.T])
        out[f"update_{name}"] = ca.Function(
            f"{prefix}_update_{name}", [x, P, z, R, gate],
            [x + ca.mtimes(K, y_used), symmetric(P_joseph), y, nis, ca.if_else(accepted, 1, 0)],
            ["x", "P", "z", "R", "gate"], ["x_new", "P_new", "innovation", "nis", "accepted"])
    return out


def _named(x):
    return dict(zip(NAV_STATES, ca.vertsplit(x)))


def _rates(x, u, w, k, acceleration):
    """Eq. (3) with the gyros' rates less their biases; the velocity's rate ``acceleration(s, q, r)`` plus its
    noise; the current a random walk; every bias a first-order Gauss-Markov process, b' = -k_b b + w_b."""
    s = _named(x)
    noise = dict(zip(NAV_NOISE, ca.vertsplit(w)))
    q = u[0] - s["b_q"] + noise["w_q"]
    r = u[1] - s["b_r"] + noise["w_r"]
    pose = model.kinematics(s["theta"], s["psi"], ca.vertcat(s["u"], s["v"], s["w"], q, r))
    nu_dot = acceleration(s, q, r)
    biases = [-k[j] * s[f"b_{n}"] + noise[f"w_b{n}"] for j, n in enumerate(NAV_BIASED)]
    return ca.vertcat(pose, nu_dot[0] + noise["w_u"], nu_dot[1] + noise["w_v"], nu_dot[2] + noise["w_w"],
                      noise["w_cn"], noise["w_ce"], *biases)


def kinematic_rates(x, u, w, k):
    """Dead reckoning (docs/navigation.md §1): the velocity a random walk."""
    return _rates(x, u, w, k, lambda s, q, r: (0, 0, 0))


def model_aided_rates(x, u, w, k):
    """The model-aided process (docs/navigation.md §1): the velocity's rate from the controller's model of the
    vehicle, Eq. (4) in the estimated current (``model.dynamics_in_current``: the hydrodynamics on the velocity
    through the water, a constant current), driven by the applied surge force ``u[2]``, with the gyros' rates;
    its noise the model's error. ``k``: the decay rates, then the model (``layout.NAV_MODEL``)."""
    dynamics = _model_acceleration()

    def acceleration(s, q, r):
        nu_dot = dynamics(ca.vertcat(s["theta"], s["psi"]), ca.vertcat(s["u"], s["v"], s["w"], q, r),
                          ca.vertcat(s["c_n"], s["c_e"]), u[2], k[len(NAV_DECAY):])
        return nu_dot[0], nu_dot[1], nu_dot[2]

    return _rates(x, u, w, k, acceleration)


def _model_acceleration():
    """(u, v, w)' of Eq. (4) in a constant current, as a Function of (theta, psi), nu, (c_n, c_e), tau_u and the
    vehicle (``model.dynamics_in_current`` differentiates its rotation with respect to symbols)."""
    angles, nu, current, tau_u = ca.SX.sym("angles", 2), ca.SX.sym("nu", 5), ca.SX.sym("current", 2), ca.SX.sym("tau_u")
    params = ca.SX.sym("vehicle", len(VEHICLE_PARAMS))
    vehicle = dict(zip(VEHICLE_PARAMS, ca.vertsplit(params)))
    nu_dot, _, _ = model.dynamics_in_current(vehicle, angles[0], angles[1], nu, ca.vertcat(tau_u, 0, 0),
                                             ca.DM.zeros(5), ca.vertcat(current, 0), ca.DM.zeros(3), ca.DM.zeros(3))
    return ca.Function("model_acceleration", [angles, nu, current, tau_u, params], [nu_dot[0:3]])


def rk4(rates, x, u, w, dt, k):
    """One classical RK4 step of ``rates(x, u, w, k)``; ``u`` stacks the inputs at the step's start and at its
    end, interpolated linearly between them (the stages' inputs: the start, the midpoint twice, the end);
    ``w`` and ``k`` are held over the step."""
    n = u.numel() // 2
    u0, u1 = u[:n], u[n:]
    u_half = (u0 + u1) / 2
    k1 = rates(x, u0, w, k)
    k2 = rates(x + dt / 2 * k1, u_half, w, k)
    k3 = rates(x + dt / 2 * k2, u_half, w, k)
    k4 = rates(x + dt * k3, u1, w, k)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _biased(names):
    """The measurement of the states ``names`` by a biased sensor: each state plus its bias."""
    return lambda x: ca.vertcat(*(_named(x)[n] + _named(x)[f"b_{n}"] for n in names))


def _water_velocity(x):
    """The DVL water track: the body velocity through the water, nu - R^T (c_n, c_e, 0), plus the DVL's bias."""
    s = _named(x)
    current_body = ca.mtimes(model.rotation(s["theta"], s["psi"]).T, ca.vertcat(s["c_n"], s["c_e"], 0))
    return ca.vertcat(*(s[n] + s[f"b_{n}"] for n in ("u", "v", "w"))) - current_body


def _measurements():
    return {name: (_water_velocity if name == "water_velocity" else _biased(components), angles)
            for name, (components, angles) in NAV_MEASUREMENTS.items()}


def kinematic_model():
    """The AUV's dead-reckoning filter model (:class:`FilterModel` over :data:`NAV_STATES`, parameters
    :data:`NAV_DECAY`; its input the gyros' samples at the step's start and end, :data:`NAV_INPUTS` twice:
    sampled rates are integrated as straight lines between the samples, whose error is third order in the
    step where holding the first sample's is second order: docs/navigation.md §1)."""
    return FilterModel(nx=len(NAV_STATES), nu=2 * len(NAV_INPUTS), nw=len(NAV_NOISE), nk=len(NAV_DECAY),
                       step=lambda x, u, w, dt, k: rk4(kinematic_rates, x, u, w, dt, k), measurements=_measurements())


def model_aided_model():
    """The model-aided filter model: as :func:`kinematic_model`, the velocity's rate from the controller's model
    (:func:`model_aided_rates`); its input the gyros' samples and the applied surge force at the step's start and
    end (:data:`NAV_INPUTS` + :data:`NAV_FORCE`, twice), its parameters the decay rates and :data:`NAV_MODEL`."""
    return FilterModel(nx=len(NAV_STATES), nu=2 * (len(NAV_INPUTS) + len(NAV_FORCE)), nw=len(NAV_NOISE),
                       nk=len(NAV_DECAY) + len(NAV_MODEL),
                       step=lambda x, u, w, dt, k: rk4(model_aided_rates, x, u, w, dt, k), measurements=_measurements())


def initial_covariance(P0):
    """The filter's covariance at its start, from the initial variances ``P0`` (NAV_STATES order): the mean
    starts at a biased sensor's first sample, so the error of a measured state is the sample's noise plus its
    bias and that of the bias estimate (0) is minus the bias: the two are correlated, Cov = -Var(b)."""
    P = ca.diag(P0)
    for n in NAV_BIASED:
        if n in layout.NAV_MEASURED:
            i, j = NAV_STATES.index(n), NAV_STATES.index(f"b_{n}")
            P[i, j] = P[j, i] = -P0[j]
    return P


def _predict_either(name, kinematic, model_aided):
    """``predict(process, x, P, inputs, dt, Qc, k, prior, P0) -> (x, P)``: at ``process`` 0 (the first
    instant) the prior, at 1 the kinematic prediction, at 2 the model-aided one, each a branch in the C.
    ``inputs`` are the model-aided process's (the gyros and the force at both ends), ``k`` its parameters; the
    kinematic prediction takes its part of them."""
    mx = {n: ca.MX.sym(n, *shape) for n, shape in (
        ("x", (kinematic.size1_in(0), 1)), ("P", kinematic.size_in(1)), ("inputs", (model_aided.numel_in(2), 1)),
        ("dt", (1, 1)), ("Qc", (kinematic.numel_in(4), 1)), ("k", (model_aided.numel_in(5), 1)),
        ("prior", (kinematic.size1_in(0), 1)), ("P0", kinematic.size_in(1)))}
    names = list(mx)
    args = [mx[n] for n in names]
    half = model_aided.numel_in(2) // 2  # (q, r, tau_u) at the start, then at the end
    kinematic_inputs = ca.vertcat(mx["inputs"][0:2], mx["inputs"][half:half + 2])
    branches = [
        ca.Function(f"{name}_start", args, [mx["prior"], mx["P0"]], names, ["x_next", "P_next"]),
        ca.Function(f"{name}_predict_kinematic", args,
                    kinematic(mx["x"], mx["P"], kinematic_inputs, mx["dt"], mx["Qc"], mx["k"][:kinematic.numel_in(5)]),
                    names, ["x_next", "P_next"]),
    ]
    default = ca.Function(f"{name}_predict_model_aided", args,
                          model_aided(mx["x"], mx["P"], mx["inputs"], mx["dt"], mx["Qc"], mx["k"]), names,
                          ["x_next", "P_next"])
    return ca.Function.conditional(f"{name}_predict", branches, default)


def build_loop_filter(family, prefix=layout.PROJECT_PREFIX):
    """The filter in the compiled loop of ``family`` (docs/navigation.md §5) as one CasADi Function,
    ``<prefix>_navigation_<family>(nav, fresh, truth, np) -> (nav_next, measured)``, called by the loop at
    every filter instant after it sampled the sensors into ``nav``'s raw group: it predicts from the last
    instant to this one, fuses what is fresh and writes the estimate.

    - ``nav``: the vector ``layout.NAVIGATION_LAYOUTS[family]["filter"]``; ``fresh``: one 0/1 flag per plant
      state, 1 where the loop sampled it at this step; ``truth``: the plant's true state, which only the
      record's NEES reads (the estimate does not depend on it: tests/test_navigation_loop.py holds the
      structure); ``np``: the filter's settings (``"param"``).
    - At the first instant (``nav_started`` 0) the mean starts at the raw samples of the measured states
      (biases and current at 0) with :func:`initial_covariance`, and nothing is fused: the samples are the
      prior. After it, the last instant's estimate is predicted over ``nav_dt`` with the gyros' samples of the
      two instants (:func:`rk4`), then each update group that ``np`` fuses and whose first state is fresh is
      fused (:func:`build_ekf`'s gated update, in the order of ``layout.NAV_UPDATES``).
    - ``measured`` (the plant states, as the hold's measured group): the estimate after the updates, the
      rates as the gyros' samples less the estimated biases; plant states the filter does not hold (the
      REMUS 100's roll and its rate) pass their raw sample.
    - ``nav_next``: started, this instant's estimate and covariance, the raw samples as they were, the gyros'
      samples (the next prediction's start) and this instant's record (``"record"``), with the normalised
      estimation error squared over the measured states, NEES = e^T P^-1 e, e = estimate - truth (heading
      wrapped).
    """
    vectors = layout.NAVIGATION_LAYOUTS[family]
    F, REC, NP = vectors["filter"], vectors["record"], vectors["param"]
    plant_states = [name[len("raw_"):] for name in F.group_names("raw")]
    nav = ca.SX.sym("nav", len(F))
    fresh = ca.SX.sym("fresh", len(plant_states))
    p = ca.SX.sym("np", len(NP))
    name = f"{prefix}_navigation_{family}"
    ekf = build_ekf(kinematic_model(), prefix=name)
    predict = _predict_either(name, ekf["predict"], build_ekf(model_aided_model(), prefix=f"{name}_model")["predict"])
    nx = len(NAV_STATES)
    raw = nav[F.slice("raw")]
    sample = {n: raw[i] for i, n in enumerate(plant_states)}
    started = nav[F.index("nav_started")] > 0.5
    gyro = ca.vertcat(*(sample[n] for n in layout.NAV_GYROS))
    steps = nav[F.index("force_steps")]
    force = nav[F.index("force_sum")] / ca.fmax(steps, 1)  # the mean applied surge force since the last instant
    prior = ca.vertcat(*(sample[n] if n in layout.NAV_MEASURED else 0 for n in NAV_STATES))
    flags = [ca.if_else(ca.logic_and(ca.logic_and(started, p[NP.index(f"fuse_{group}")] > 0.5),
                                     fresh[plant_states.index(names[0])] > 0.5), 1, 0)
             for group, names in layout.NAV_UPDATES]
    begin = ca.Function(f"{name}_begin", [nav, fresh, p],
                        [ca.vertcat(nav[F.slice("gyro")], force, gyro, force), prior,
                         initial_covariance(p[NP.slice("initial_variance")]), ca.vertcat(*flags),
                         ca.if_else(started, 1 + p[NP.index("model_aided")], 0)],
                        ["nav", "fresh", "np"], ["inputs", "prior", "P0", "fuse", "process"], {"cse": True})

    # the prediction (none at the first instant; kinematic or model-aided) and the updates, each evaluated only
    # where it applies at this instant (a branch in the C)
    X, PP = ca.MX.sym("x", nx), ca.MX.sym("P", nx, nx)
    NAV, FRESH, TRUTH, NPAR = (ca.MX.sym(n, len(v)) for n, v in (("nav", F.names), ("fresh", plant_states),
                                                                 ("truth", plant_states), ("np", NP.names)))
    inputs, prior, P0, fuse, process = begin(NAV, FRESH, NPAR)
    x, P = predict(process, NAV[F.slice("mean")], ca.reshape(NAV[F.slice("covariance")], nx, nx), inputs,
                   NPAR[NP.index("nav_dt")], NPAR[NP.slice("process_noise")],
                   ca.vertcat(NPAR[NP.slice("decay")], NPAR[NP.slice("model")]), prior, P0)
    RAW = NAV[F.slice("raw")]
    innovations, nis, accepted = [], [], []
    for j, (group, names) in enumerate(layout.NAV_UPDATES):
        update = ekf[f"update_{group}"]
        z, R, gate = (ca.MX.sym(n, update.numel_in(i)) for i, n in enumerate(("z", "R", "gate"), start=2))
        nan = ca.DM(float("nan"))
        skip = ca.Function(f"{name}_skip_{group}", [X, PP, z, R, gate],
                           [X, PP, ca.repmat(nan, len(names), 1), nan, nan])
        fused = ca.Function.conditional(f"{name}_fuse_{group}", [skip], update)
        x, P, y, v, a = fused(fuse[j], x, P, ca.vertcat(*(RAW[plant_states.index(n)] for n in names)),
                              ca.vertcat(*(NPAR[NP.index(f"R_{n}")] for n in names)), NPAR[NP.index(f"gate_{group}")])
        innovations.append(y)
        nis.append(v)
        accepted.append(a)

    # the estimate the controller reads, the NEES and the record
    xs, Ps, raw_s, truth_s = ca.SX.sym("x", nx), ca.SX.sym("P", nx, nx), ca.SX.sym("raw", len(plant_states)), \
        ca.SX.sym("truth", len(plant_states))
    sample = {n: raw_s[i] for i, n in enumerate(plant_states)}
    state = dict(zip(NAV_STATES, ca.vertsplit(xs)))
    gyro = ca.vertcat(*(sample[n] for n in layout.NAV_GYROS))
    rates = {"q": gyro[0] - state["b_q"], "r": gyro[1] - state["b_r"]}
    measured = ca.vertcat(*(state[n] if n in layout.NAV_MEASURED else rates.get(n, sample[n]) for n in plant_states))
    kin = [NAV_STATES.index(n) for n in layout.NAV_MEASURED]
    error = ca.vertcat(*(xs[k] - truth_s[plant_states.index(NAV_STATES[k])] for k in kin))
    heading = layout.NAV_MEASURED.index("psi")
    error[heading] = ssa(error[heading])
    nees = ca.dot(error, ca.solve(Ps[kin, kin], error))
    horizontal = Ps[NAV_STATES.index("x"), NAV_STATES.index("y")]
    finish = ca.Function(f"{name}_finish", [xs, Ps, raw_s, truth_s],
                         [measured, ca.vertcat(xs, ca.diag(Ps), horizontal), nees, ca.vec(Ps), gyro],
                         ["x", "P", "raw", "truth"], ["measured", "estimate", "nees", "P_flat", "gyro"], {"cse": True})
    measured, estimate, nees, P_flat, gyro = finish(x, P, RAW, TRUTH)
    record = ca.vertcat(RAW, estimate, *innovations, *nis, *accepted, nees)
    nav_next = ca.vertcat(1, x, P_flat, RAW, gyro, 0, 0, record)
    if nav_next.numel() != len(F) or record.numel() != len(REC):
        raise ValueError(f"navigation {family}: the filter's vectors disagree with layout.NAVIGATION_LAYOUTS")
    return ca.Function(name, [NAV, FRESH, TRUTH, NPAR], [nav_next, measured], ["nav", "fresh", "truth", "np"],
                       ["nav_next", "measured"])
