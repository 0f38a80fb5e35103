"""Kinematics (Eq. 1, 3), dynamics (Eq. 4, 30), regulator (Eq. 28), estimator.

The SymPy twin of ``derivation/model.py`` (docs/model.md §2-3), plus the
regulator and estimator right-hand sides. Also the total time derivative
along a given right-hand side plus the reference jet, which is how every
derivative of the derivation is taken (docs/law.md §5: exact derivatives,
no finite differences).

Departures from the paper
-------------------------
* Eq. (1) prints ``J`` whose position block is ``R^T``, the inverse of the
  map in Eq. (3); we use Eq. (3), ``p' = R [u v w]^T`` with
  ``R = Rz(psi) Ry(theta)`` (docs/model.md §1-2). :func:`printed_J` returns
  the printed matrix for the errata check.
* Eq. (4) prints ``m33 = m - N_rdot``; the heave added mass is ``Z_wdot``
  (docs/model.md §3-4). Only ``m33`` enters here.
* The controller's model (docs/law.md §5) is Eq. (4) with the estimates
  ``what`` for the (u, q, r) disturbances and zero for (v, w).
* The disturbance estimator is ``what_i' = e_i / c_i - sigma_i what_i``
  (docs/law.md §4), optionally projected onto ``|what_i| <= what_max_i``;
  Eq. (41) is written for the estimation error and needs the unknown
  disturbance (see :mod:`.errata`).
"""
import sympy as sp

from .symbols import symbols, t

__all__ = ["Rz", "Ry", "rotation", "printed_J", "body_rates", "damping",
           "f_terms", "plant_rhs", "controller_model_rhs", "regulator_rhs",
           "estimator_rhs", "projection", "total_derivative",
           "total_derivative_via_functions", "plant_rhs_in_current"]


def Rz(a):
    """Rotation about z by ``a``."""
    return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0],
                      [0, 0, 1]])


def Ry(a):
    """Rotation about y by ``a``."""
    return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0],
                      [-sp.sin(a), 0, sp.cos(a)]])


def rotation(theta=None, psi=None):
    """Body-to-earth rotation ``R = Rz(psi) Ry(theta)`` of Eq. (3) (docs/model.md §2)."""
    s = symbols()
    theta = s.theta if theta is None else theta
    psi = s.psi if psi is None else psi
    return Rz(psi) * Ry(theta)


def printed_J():
    """Position block (3x3) of the matrix ``J`` printed under Eq. (2)."""
    s = symbols()
    c, sn = sp.cos, sp.sin
    th, ps = s.theta, s.psi
    return sp.Matrix([
        [c(ps) * c(th), sn(ps) * c(th), -sn(th)],
        [-sn(ps), c(ps), 0],
        [sn(th) * c(ps), sn(th) * sn(ps), c(th)],
    ])


def body_rates():
    """Body angular velocity ``(p, q, r)`` implied by zero roll (docs/model.md §1-2).

    Returns
    -------
    sympy.Matrix
        ``(-r tan(theta), q, r)``: with ``theta' = q`` and
        ``psi' = r / cos(theta)`` (Eq. 3), ``R^T R' = skew(omega_b)``.
    """
    s = symbols()
    return sp.Matrix([-s.r * sp.tan(s.theta), s.q, s.r])


def damping():
    """Damping coefficients ``(d11, d22, d33, d55, d66)`` of Eq. (4)."""
    s = symbols()
    return (s.X_u + s.X_uu * sp.Abs(s.u), s.Y_v + s.Y_vv * sp.Abs(s.v),
            s.Z_w + s.Z_ww * sp.Abs(s.w), s.M_q + s.M_qq * sp.Abs(s.q),
            s.N_r + s.N_rr * sp.Abs(s.r))


def f_terms():
    """``(f_u, f_q, f_r)`` of Eq. (30): the known accelerations of Eq. (4)."""
    s = symbols()
    d11, _, _, d55, d66 = damping()
    f_u = (s.m22 * s.v * s.r - s.m33 * s.w * s.q - d11 * s.u) / s.m11
    f_q = ((s.m33 - s.m11) * s.u * s.w - d55 * s.q
           - s.W_GM * sp.sin(s.theta)) / s.m55
    f_r = ((s.m11 - s.m22) * s.u * s.v - d66 * s.r) / s.m66
    return f_u, f_q, f_r


def _rhs(tau, dist):
    s = symbols()
    tau_u, tau_q, tau_r = tau
    w_u, w_v, w_w, w_q, w_r = dist
    _, d22, d33, _, _ = damping()
    f_u, f_q, f_r = f_terms()
    pdot = rotation() * sp.Matrix([s.u, s.v, s.w])
    return {
        s.x: pdot[0], s.y: pdot[1], s.z: pdot[2],
        s.theta: s.q, s.psi: s.r / sp.cos(s.theta),
        s.u: f_u + (tau_u + w_u) / s.m11,
        s.v: (-s.m11 * s.u * s.r - d22 * s.v + w_v) / s.m22,
        s.w: (s.m11 * s.u * s.q - d33 * s.w + w_w) / s.m33,
        s.q: f_q + (tau_q + w_q) / s.m55,
        s.r: f_r + (tau_r + w_r) / s.m66,
    }


def plant_rhs(tau=None, own_parameters=False):
    """Plant: Eq. (3) kinematics and Eq. (4) dynamics.

    Parameters
    ----------
    tau : sequence of 3 expressions, optional
        ``(tau_u, tau_q, tau_r)``; defaults to the input symbols.
    own_parameters : bool
        If true, the vehicle parameters are the plant's own symbols
        ``plant_m11 .. plant_W_GM`` (the simulated plant, which may differ
        from the controller's model; docs/law.md §5, *Model mismatch*);
        otherwise the one vehicle ``m11 .. W_GM`` of the derivation.

    Returns
    -------
    dict
        Symbol -> time derivative for ``x, y, z, theta, psi, u, v, w, q, r``,
        with the true disturbances ``omega_u .. omega_r``.
    """
    s = symbols()
    rhs = _rhs(s.tau if tau is None else tau, s.omega)
    if own_parameters:
        plant = dict(zip(s.vehicle, s.plant_vehicle))
        rhs = {k: v.xreplace(plant) for k, v in rhs.items()}
    return rhs


def plant_rhs_in_current(tau=None, own_parameters=False):
    """The plant in a current (docs/environment.md §1), derived here from its definitions.

    With the body-frame current ``nu_c = R^T v_c`` of the earth-frame current
    ``v_c = (current_n, current_e, current_d)`` (irrotational: no angular
    part), the relative velocity ``nu_r = nu - nu_c`` carries the
    hydrodynamic terms: Eq. (4) written on ``nu_r``.  The rigid-body inertia,
    written on ``nu_r`` too, leaves the force ``-m a_c`` of the current's rate
    along the path ``a_c = R^T v_c'`` (``m``: the rigid-body mass); the
    pressure gradient that accelerates the water adds the Froude-Krylov force
    ``rho V a_w``, ``a_w = R^T`` times the water's own acceleration, with
    ``rho V = m`` for the neutrally buoyant vehicle.  The plant
    state keeps the absolute velocity: ``nu' = nu_r' + nu_c'`` with ``nu_c'``
    the total derivative of ``R^T v_c`` (``theta' = q``, ``psi' = r / cos
    theta``, ``v_c' = current_*_dot``).  The kinematics use ``nu``.

    Returns
    -------
    dict
        Symbol -> derivative, as :func:`plant_rhs`.
    """
    s = symbols()
    tau = s.tau if tau is None else tau
    R = rotation()
    v_c = sp.Matrix(s.current)
    nu_c = R.T * v_c
    a_c = R.T * sp.Matrix(s.current_rate)
    a_w = R.T * sp.Matrix(s.current_acceleration)
    displaced = s.m  # rho V of the neutrally buoyant vehicle (weight = buoyancy)
    froude_krylov = displaced * a_w
    force = [s.omega[i] - s.m * a_c[i] + froude_krylov[i] for i in range(3)] + [s.omega[3], s.omega[4]]
    relative = {s.u: s.u - nu_c[0], s.v: s.v - nu_c[1], s.w: s.w - nu_c[2]}
    dyn = _rhs(tau, force)
    # nu_c' by the chain rule through the attitude, plus the current's own rate
    nu_c_dot = nu_c.diff(s.theta) * s.q + nu_c.diff(s.psi) * s.r / sp.cos(s.theta) + a_c
    out = {k: dyn[k] for k in (s.x, s.y, s.z, s.theta, s.psi)}  # absolute velocity
    for i, v in enumerate((s.u, s.v, s.w)):
        out[v] = dyn[v].xreplace(relative) + nu_c_dot[i]
    for v in (s.q, s.r):
        out[v] = dyn[v].xreplace(relative)
    if own_parameters:
        plant = dict(zip(s.vehicle, s.plant_vehicle))
        out = {k: v.xreplace(plant) for k, v in out.items()}
    return out


def controller_model_rhs(tau=None):
    """The controller's model (docs/law.md §5) used for the exact derivatives.

    Eq. (4) with ``what_u, what_q, what_r`` in place of
    ``omega_u, omega_q, omega_r`` and zero disturbance on ``v`` and ``w``.

    Parameters
    ----------
    tau : sequence of 3 expressions, optional
        Defaults to the input symbols.

    Returns
    -------
    dict
        Same keys as :func:`plant_rhs`.
    """
    s = symbols()
    dist = (s.what_u, 0, 0, s.what_q, s.what_r)
    return _rhs(s.tau if tau is None else tau, dist)


def regulator_rhs(e_u, e_q, e_r):
    """Bio-inspired shunting model, Eq. (28) (docs/law.md §2).

    ``S_i' = -A S_i + (B - S_i) max(e_i, 0) - (D + S_i) max(-e_i, 0)``.

    Returns
    -------
    dict
        ``{S_u: ..., S_q: ..., S_r: ...}``.
    """
    s = symbols()
    out = {}
    for S, e, A, B, D in ((s.S_u, e_u, s.A_u, s.B_u, s.D_u),
                          (s.S_q, e_q, s.A_q, s.B_q, s.D_q),
                          (s.S_r, e_r, s.A_r, s.B_r, s.D_r)):
        out[S] = -A * S + (B - S) * sp.Max(e, 0) - (D + S) * sp.Max(-e, 0)
    return out


def projection(estimate, bound, rate):
    """Parameter projection of one estimate onto ``|estimate| <= bound``.

    The switching form of docs/law.md §4 (Ioannou & Sun, *Robust Adaptive
    Control*): the rate is set to zero where the estimate is on or beyond
    the bound and the rate points outward, i.e. ``estimate >= bound`` and
    ``rate > 0``, or ``estimate <= -bound`` and ``rate < 0``; elsewhere the
    rate is unchanged. With ``bound = inf`` it is never active.

    Returns
    -------
    sympy.Piecewise
    """
    outward = sp.Or(sp.And(estimate >= bound, rate > 0),
                    sp.And(estimate <= -bound, rate < 0))
    return sp.Piecewise((sp.Integer(0), outward), (rate, True))


def estimator_rhs(e_u, e_q, e_r, projected=False):
    """Disturbance estimator: ``what_i' = e_i/c_i - sigma_i what_i`` (docs/law.md §4).

    Parameters
    ----------
    e_u, e_q, e_r : sympy.Expr
        The regulated velocity errors of the law.
    projected : bool
        If true, each rate goes through :func:`projection` with the bound
        ``what_max_i`` (the simulated estimator, docs/law.md §4 and
        docs/default_scenario.md D5).

    Returns
    -------
    dict
        ``{what_u: ..., what_q: ..., what_r: ...}``.
    """
    s = symbols()
    out = {}
    for what, e, c, sigma, bound in (
            (s.what_u, e_u, s.c_u, s.sigma_u, s.what_max_u),
            (s.what_q, e_q, s.c_q, s.sigma_q, s.what_max_q),
            (s.what_r, e_r, s.c_r, s.sigma_r, s.what_max_r)):
        rate = e / c - sigma * what
        out[what] = projection(what, bound, rate) if projected else rate
    return out


def _jet_rhs():
    s = symbols()
    out = {}
    for k in range(3):
        for a, b in zip(s.jet[k], s.jet[k + 1]):
            out[a] = b
    return out


def total_derivative(expr, rhs, jet=True, method="chain"):
    """Total time derivative of ``expr`` along ``rhs`` and the reference jet.

    Parameters
    ----------
    expr : sympy.Expr or sympy.Matrix
        Expression in plain symbols.
    rhs : dict
        Symbol -> time derivative for the states that ``expr`` may contain.
        Every state symbol (of :data:`STATE_NAMES`) in ``expr`` must have an
        entry; parameters, gains and disturbances are constant.
    jet : bool
        If true, ``x_dk`` has derivative ``x_d(k+1)`` (k = 0, 1, 2), and
        ``expr`` must not contain the third-derivative symbols.
    method : {"chain", "partial"}
        How the same derivative is formed. ``"partial"``:
        ``sum(d expr/d s * rhs[s])`` with one ``sympy.diff`` per symbol.
        ``"chain"`` (default): the chain rule applied once per distinct
        subexpression, ``d/dt f(a_1, .., a_k) = sum_i df/da_i * a_i'``,
        with SymPy's own derivative of each function (``fdiff``); an
        expression tree with shared subexpressions (a virtual control
        inside its own derivative) is then differentiated in time linear in
        its number of distinct nodes instead of once per symbol. The two
        are equal (tested, together with
        :func:`total_derivative_via_functions`).

    Returns
    -------
    sympy.Expr or sympy.Matrix
        ``sum(d expr/d s * rhs[s]) + sum(d expr/d x_dk * x_d(k+1))``
        (+ ``d expr/d t`` if ``t`` appears). This is the chain rule, the same
        as treating the states as functions of ``t``
        (see :func:`total_derivative_via_functions`).

    Raises
    ------
    ValueError
        If ``expr`` contains ``x_d3``, ``y_d3`` or ``z_d3`` (the jet stops
        there), or a state symbol without an entry in ``rhs``.
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(lambda e: total_derivative(e, rhs, jet, method))
    expr = sp.sympify(expr)
    s = symbols()
    free = expr.free_symbols
    if jet:
        top = set(s.jet[3]) & free
        if top:
            raise ValueError("cannot differentiate the reference jet beyond "
                             f"third order: {sorted(map(str, top))}")
    missing = (set(s.state) & free) - set(rhs)
    if missing:
        raise ValueError(f"no right-hand side for {sorted(map(str, missing))}")
    rates = dict(rhs)
    if jet:
        rates.update(_jet_rhs())
    rates[t] = sp.Integer(1)
    if method == "chain":
        return _ChainRule(rates)(expr)
    if method != "partial":
        raise ValueError(f"unknown method {method!r}")
    out = sp.Integer(0)
    for sym, val in rates.items():
        if sym in free:
            out += sp.diff(expr, sym) * val
    return out


class _ChainRule:
    """``d/dt`` by the chain rule over the distinct subexpressions (memoised)."""

    def __init__(self, rates):
        self.rates = rates
        self.memo = {}

    def __call__(self, x):
        try:
            return self.memo[x]
        except KeyError:
            pass
        zero = sp.Integer(0)
        if x.is_Symbol:
            out = self.rates.get(x, zero)
        elif not x.args:  # numbers and constants
            out = zero
        elif x.is_Add:
            out = sp.Add(*[self(a) for a in x.args])
        elif x.is_Mul:
            terms = []
            for i, a in enumerate(x.args):
                da = self(a)
                if da != 0:
                    terms.append(sp.Mul(*x.args[:i], da, *x.args[i + 1:]))
            out = sp.Add(*terms)
        elif x.is_Pow:
            base, power = x.args
            d_base, d_power = self(base), self(power)
            out = power * base ** (power - 1) * d_base
            if d_power != 0:
                out += x * sp.log(base) * d_power
        elif isinstance(x, sp.Function) and not isinstance(x, sp.Piecewise):
            terms = []
            for i, a in enumerate(x.args):
                da = self(a)
                if da != 0:
                    terms.append(x.fdiff(i + 1) * da)
            out = sp.Add(*terms)
        else:  # anything else (Max, Piecewise, ...): one diff per symbol
            out = sp.Add(*[sp.diff(x, sym) * self.rates[sym]
                           for sym in x.free_symbols if sym in self.rates])
        self.memo[x] = out
        return out


def total_derivative_via_functions(expr, rhs, jet=True):
    """Same as :func:`total_derivative`, by making the states functions of t.

    Used as an independent cross-check: every state and jet symbol is
    replaced by an undefined function of ``t``, ``sympy.diff`` is taken, and
    the derivatives are replaced by ``rhs`` (and the next jet level).
    """
    subs_map = dict(rhs)
    if jet:
        subs_map.update(_jet_rhs())
    funcs = {sym: sp.Function(sym.name)(t) for sym in subs_map}
    back = {f: sym for sym, f in funcs.items()}
    e_t = sp.sympify(expr).subs(funcs)
    d = sp.diff(e_t, t)
    d = d.subs({sp.Derivative(funcs[sym], t): val.subs(funcs)
                for sym, val in subs_map.items()})
    return d.subs(back)
