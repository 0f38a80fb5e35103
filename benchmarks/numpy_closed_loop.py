"""The exact_bio closed loop hand-written in NumPy, independent of CasADi.

Contender 4 of the benchmarks: the plant (Eq. 3-4), the exact law (Eq. 17,
23, 28-30, corrected as in docs/law.md §3), the shunting regulator and the
estimator, written out again from the formulas (not generated from ``derivation``), for
``scipy.integrate.solve_ivp``.

The law needs total time derivatives along the controller's model (docs/law.md §5):
first derivatives of alpha_d, beta_d, v_t, v_p, psi_d, theta_d, u_d and, for
q_d' and r_d', second derivatives of those.  Writing them out by hand is pages
of algebra, so they are computed here by a small hand-written truncated
Taylor arithmetic in time (degree 2): every quantity is carried as
c0 + c1 t + c2 t^2 along the model's flow x' = f_model(x, tau) with the jet
shifted (p_d^(k)' = p_d^(k+1)), tau, S and the estimates held constant -- the
same Lie derivatives that ``derivation.controller.TimeDerivative`` builds with
CasADi's AD, but computed numerically by different code.  Only p_d and p_d'
are carried as series; to degree 2 they need p_d'' and p_d''' (the jet), and
nothing needs p_d''''.

The law is affine in tau; the second-order coefficients are carried for a
batch of four tau values (0, e_u, e_q, e_r), which gives F and G of
tau = F + G tau, solved exactly as in docs/law.md §5.  Only the ``exact_bio``
variant (the exact law: LawOptions defaults) with no hold is implemented,
including the command-filter states it integrates (unused by its law), the
estimate projection and the smooth virtual-velocity limit (both off at inf).
States are taken and returned by name, in the order given.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: tau batch: 0, then the unit vectors (law(e_j) - law(0) = G[:, j])
_TAU = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


class Taylor:
    """c0 + c1 t + c2 t^2 (c2 may be a NumPy array over the tau batch; degree 1 if c2 is None)."""

    __slots__ = ("c0", "c1", "c2")

    def __init__(self, c0, c1=0.0, c2=0.0):
        self.c0, self.c1, self.c2 = c0, c1, c2

    # -- arithmetic ----------------------------------------------------------------
    def __add__(self, o):
        if isinstance(o, Taylor):
            c2 = None if self.c2 is None or o.c2 is None else self.c2 + o.c2
            return Taylor(self.c0 + o.c0, self.c1 + o.c1, c2)
        return Taylor(self.c0 + o, self.c1, self.c2)

    __radd__ = __add__

    def __neg__(self):
        return Taylor(-self.c0, -self.c1, None if self.c2 is None else -self.c2)

    def __sub__(self, o):
        return self + (-o)

    def __rsub__(self, o):
        return (-self) + o

    def __mul__(self, o):
        if isinstance(o, Taylor):
            a0, a1, a2, b0, b1, b2 = self.c0, self.c1, self.c2, o.c0, o.c1, o.c2
            c2 = None if a2 is None or b2 is None else a0 * b2 + a1 * b1 + a2 * b0
            return Taylor(a0 * b0, a0 * b1 + a1 * b0, c2)
        return Taylor(self.c0 * o, self.c1 * o, None if self.c2 is None else self.c2 * o)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if isinstance(o, Taylor):
            b0, b1, b2 = o.c0, o.c1, o.c2
            c0 = self.c0 / b0
            c1 = (self.c1 - c0 * b1) / b0
            c2 = None if self.c2 is None or b2 is None else (self.c2 - c0 * b2 - c1 * b1) / b0
            return Taylor(c0, c1, c2)
        return self * (1.0 / o)

    def __rtruediv__(self, o):
        return Taylor(o, 0.0, 0.0) / self

    def deriv(self):
        """d/dt: the total time derivative, one degree lower."""
        if self.c2 is None:
            raise ValueError("derivative of a degree-1 series")
        return Taylor(self.c1, 2.0 * self.c2, None)


def _compose(a, f0, f1, f2):
    """f(a) given f(a0), f'(a0), f''(a0)."""
    c2 = None if a.c2 is None else f1 * a.c2 + 0.5 * f2 * a.c1 * a.c1
    return Taylor(f0, f1 * a.c1, c2)


def sin(a):
    s, c = math.sin(a.c0), math.cos(a.c0)
    return _compose(a, s, c, -s)


def cos(a):
    s, c = math.sin(a.c0), math.cos(a.c0)
    return _compose(a, c, -s, -c)


def sqrt(a):
    r = math.sqrt(a.c0)
    return _compose(a, r, 0.5 / r, -0.25 / (r * a.c0))


def atan(a):
    d = 1.0 / (1.0 + a.c0 * a.c0)
    return _compose(a, math.atan(a.c0), d, -2.0 * a.c0 * d * d)


def atan2(y, x):
    """atan2 through its derivative (x y' - y x') / (x^2 + y^2)."""
    dy, dx = y.deriv(), x.deriv()
    y1, x1 = Taylor(y.c0, y.c1, None), Taylor(x.c0, x.c1, None)
    d = (x1 * dy - y1 * dx) / (x1 * x1 + y1 * y1)
    return Taylor(math.atan2(y.c0, x.c0), d.c0, 0.5 * d.c1)


def fabs(a):
    s = math.copysign(1.0, a.c0) if a.c0 != 0.0 else 0.0  # CasADi: d|x| = sign(x) dx
    return a * s


# --- model (Eq. 3-4), generic over float and Taylor -----------------------------
def rotation(ct, st, cp, sp):
    return ((cp * ct, -sp, cp * st), (sp * ct, cp, sp * st), (-st, 0.0, ct))


def coriolis_restoring(v, th_sin, u, vv, w, q, r, fabs_=abs):
    m11, m22, m33, m55, m66 = v["m11"], v["m22"], v["m33"], v["m55"], v["m66"]
    d11 = v["X_u"] + v["X_uu"] * fabs_(u)
    d22 = v["Y_v"] + v["Y_vv"] * fabs_(vv)
    d33 = v["Z_w"] + v["Z_ww"] * fabs_(w)
    d55 = v["M_q"] + v["M_qq"] * fabs_(q)
    d66 = v["N_r"] + v["N_rr"] * fabs_(r)
    return (
        (m22 * vv * r - m33 * w * q - d11 * u) / m11,
        (-m11 * u * r - d22 * vv) / m22,
        (m11 * u * q - d33 * w) / m33,
        ((m33 - m11) * u * w - d55 * q - v["W_GM"] * th_sin) / m55,
        ((m11 - m22) * u * vv - d66 * r) / m66,
    )


class NumpyClosedLoop:
    """x' = f(t, x) of the exact_bio closed loop, for a helix reference.

    Parameters
    ----------
    plant, model : dict
        Vehicle parameters (``auvsim.scenario.Vehicle`` fields) of the
        plant and of the controller's internal model.
    gains : dict
        k1..k5, c_u.., A_u.., B_u.., D_u.., sigma_u..
    tau_max : (3,) limits (inf = none)
    omega : (5,) constant disturbance on u, v, w, q, r
    helix : dict(center, radius, omega, climb, z0, phase)
    """

    #: states this implementation knows (any order)
    KNOWN_STATES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r", "S_u", "S_q", "S_r",
                    "what_u", "what_q", "what_r", "xf_q", "xf_q_dot", "xf_r", "xf_r_dot",
                    "tau_act_u", "tau_act_q", "tau_act_r")

    def __init__(self, plant, model, gains, tau_max, omega, helix, state_names):
        self.plant, self.model, self.g = dict(plant), dict(model), dict(gains)
        self.g.setdefault("virtual_velocity_max", math.inf)
        self.tau_max = np.asarray(tau_max, dtype=float)
        self.what_max = np.array([self.g.get(f"what_max_{a}", math.inf) for a in "uqr"])
        self.omega = tuple(float(o) for o in omega)
        self.helix = dict(helix)
        unknown = [n for n in state_names if n not in self.KNOWN_STATES]
        if unknown:
            raise ValueError(f"the NumPy closed loop does not implement the states {unknown}")
        self.names = tuple(state_names)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.nfev = 0

    # reference jet of the helix (hand-written; auvsim.signals.references.Helix is not used)
    def jet(self, t):
        hx = self.helix
        R, w = hx["radius"], hx["omega"]
        a = w * t + hx["phase"]
        s, c = math.sin(a), math.cos(a)
        return (
            (hx["center"][0] + R * s, hx["center"][1] + R * c, hx["z0"] + hx["climb"] * t),
            (R * w * c, -R * w * s, hx["climb"]),
            (-R * w * w * s, -R * w * w * c, 0.0),
            (-R * w**3 * c, R * w**3 * s, 0.0),
        )

    def control(self, t, x):
        """(tau_cmd (3,), det(I - G), dict of intermediate values)."""
        g, m, ix = self.g, self.model, self.index
        jet = self.jet(t)
        X, Y, Z, th, ps, u, v, w, q, r = (float(x[ix[n]]) for n in self.KNOWN_STATES[:10])
        S = [float(x[ix[f"S_{a}"]]) for a in "uqr"]
        wh = [float(x[ix[f"what_{a}"]]) for a in "uqr"]

        # Taylor series of the plant state along the model's flow, degree 2.
        def model_rhs(th_, ps_, u_, v_, w_, q_, r_, fab, tau):
            ct_, st_ = (math.cos(th_), math.sin(th_)) if fab is abs else (cos(th_), sin(th_))
            cp_, sp_ = (math.cos(ps_), math.sin(ps_)) if fab is abs else (cos(ps_), sin(ps_))
            Rm = rotation(ct_, st_, cp_, sp_)
            p_dot = tuple(Rm[i][0] * u_ + Rm[i][1] * v_ + Rm[i][2] * w_ for i in range(3))
            f = coriolis_restoring(m, st_, u_, v_, w_, q_, r_, fab)
            nu_dot = (
                f[0] + (tau[0] + wh[0]) / m["m11"],
                f[1],
                f[2],
                f[3] + (tau[1] + wh[1]) / m["m55"],
                f[4] + (tau[2] + wh[2]) / m["m66"],
            )
            return p_dot + (q_, r_ / ct_) + nu_dot

        # first coefficients: x1 = f(x0, tau) (tau enters nu' only; c1 of u, q, r
        # carries it as a batch)
        k1 = model_rhs(th, ps, u, v, w, q, r, abs, _TAU)
        # second coefficients: x2 = 1/2 d/dt f(x(t)) with x(t) = x0 + x1 t
        lin = [Taylor(x0, x1, None) for x0, x1 in zip((X, Y, Z, th, ps, u, v, w, q, r), k1)]
        k2 = model_rhs(*lin[3:10], fabs, _TAU)
        P = [Taylor(x0, x1, 0.5 * d.c1) for x0, x1, d in zip((X, Y, Z, th, ps, u, v, w, q, r), k1, k2)]
        Xs, Ys, Zs, TH, PS, U, V, W, Q, Rr = P
        # jet series: p_d^(k)(t), with p_d'''' unknown (NaN)
        J = [[Taylor(jet[k][i], jet[k + 1][i], 0.5 * jet[k + 2][i]) for i in range(3)] for k in range(2)]
        xd1, yd1, zd1 = J[1]

        v_t = sqrt(xd1 * xd1 + yd1 * yd1)
        v_p = sqrt(xd1 * xd1 + yd1 * yd1 + zd1 * zd1)
        psi_d = atan2(yd1, xd1)
        theta_d = -atan(zd1 / v_t)
        ct, st, cp, sp = cos(TH), sin(TH), cos(PS), sin(PS)
        Rm = rotation(ct, st, cp, sp)
        d = (Xs - J[0][0], Ys - J[0][1], Zs - J[0][2])
        e_x, e_y, e_z = (Rm[0][i] * d[0] + Rm[1][i] * d[1] + Rm[2][i] * d[2] for i in range(3))  # R^T d
        e_theta = TH - theta_d
        e_psi = PS - psi_d
        e = sqrt(1.0 + e_x * e_x + e_y * e_y + e_z * e_z)
        s_ep, c_ep, s_et, c_et = sin(e_psi), cos(e_psi), sin(e_theta), cos(e_theta)
        alpha = v_t * s_ep
        beta = v_p * s_et
        u_d = -g["k1"] * e_x / e + v_p * sin(theta_d) * st + v_t * ct * c_ep
        alpha_d = -g["k2"] * e_y / e - V
        beta_d = g["k3"] * e_z / e - v_t * st * (c_ep - 1.0) + W
        inv_max = 1.0 / g["virtual_velocity_max"]  # smooth limit of |sin e|; off (identity) at inf
        if inv_max != 0.0:
            alpha_d = alpha_d / sqrt(1.0 + (alpha_d * inv_max / v_t) * (alpha_d * inv_max / v_t))
            beta_d = beta_d / sqrt(1.0 + (beta_d * inv_max / v_p) * (beta_d * inv_max / v_p))
        e_alpha = alpha - alpha_d
        e_beta = beta - beta_d

        def lower(a):  # the degree-1 part
            return Taylor(a.c0, a.c1, None)

        yaw_num = (-g["k4"] * lower(e_alpha) - lower(e_y) + alpha_d.deriv() - v_t.deriv() * lower(s_ep)) * lower(ct)
        pitch_num = -g["k5"] * lower(e_beta) + lower(e_z) + beta_d.deriv() - v_p.deriv() * lower(s_et)
        r_d = yaw_num / lower(v_t) + psi_d.deriv() * lower(ct)
        q_d = pitch_num / lower(v_p) + theta_d.deriv()

        e_u = u - u_d.c0
        e_q = q - q_d.c0
        e_r = r - r_d.c0
        u_d_dot = u_d.c1            # does not depend on tau
        q_d_dot = q_d.c1            # batch over tau
        r_d_dot = r_d.c1

        f = coriolis_restoring(m, st.c0, u, v, w, q, r)
        cross_pitch = e_beta.c0 * v_p.c0 * c_et.c0
        cross_yaw = e_alpha.c0 * v_t.c0 * c_ep.c0 / ct.c0
        law_u = m["m11"] * (u_d_dot - f[0] - e_x.c0 - S[0]) - wh[0]
        law_q = m["m55"] * (q_d_dot - f[3] - cross_pitch - S[1]) - wh[1]
        law_r = m["m66"] * (r_d_dot - f[4] - cross_yaw - S[2]) - wh[2]
        if np.ndim(law_u) and np.ptp(law_u) != 0.0:
            raise RuntimeError("tau_u row of G is not zero")
        law_u = float(np.ravel(law_u)[0])
        Fq, Fr = law_q[0], law_r[0]
        Gq, Gr = law_q[1:] - Fq, law_r[1:] - Fr
        tau_u = law_u
        a11, a12, a21, a22 = 1.0 - Gq[1], -Gq[2], -Gr[1], 1.0 - Gr[2]
        b1 = Fq + Gq[0] * tau_u
        b2 = Fr + Gr[0] * tau_u
        det = a11 * a22 - a12 * a21
        tau = np.array([tau_u, (b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det])
        info = dict(e_u=e_u, e_q=e_q, e_r=e_r, u_d=u_d.c0, q_d=float(q_d.c0), r_d=float(r_d.c0),
                    u_d_dot=u_d_dot, alpha_d_dot=alpha_d.deriv().c0, beta_d_dot=beta_d.deriv().c0,
                    G=np.array([[0, 0, 0], Gq, Gr]))
        return tau, det, info

    def __call__(self, t, x):
        """The closed-loop right-hand side (16,), for solve_ivp."""
        self.nfev += 1
        g, pl = self.g, self.plant
        tau, _, info = self.control(t, x)
        tau = np.minimum(np.maximum(tau, -self.tau_max), self.tau_max)
        ix = self.index
        X, Y, Z, th, ps, u, v, w, q, r = (float(x[ix[n]]) for n in self.KNOWN_STATES[:10])
        ct, st, cp, sp = math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
        Rm = rotation(ct, st, cp, sp)
        f = coriolis_restoring(pl, st, u, v, w, q, r)
        om = self.omega
        d = {}
        d["x"], d["y"], d["z"] = (Rm[i][0] * u + Rm[i][1] * v + Rm[i][2] * w for i in range(3))
        d["theta"], d["psi"] = q, r / ct
        d["u"] = f[0] + (tau[0] + om[0]) / pl["m11"]
        d["v"] = f[1] + om[1] / pl["m22"]
        d["w"] = f[2] + om[2] / pl["m33"]
        d["q"] = f[3] + (tau[1] + om[3]) / pl["m55"]
        d["r"] = f[4] + (tau[2] + om[4]) / pl["m66"]
        for j, a in enumerate("uqr"):
            e_i = info[f"e_{a}"]
            S_i = float(x[ix[f"S_{a}"]])
            d[f"S_{a}"] = -g[f"A_{a}"] * S_i + (g[f"B_{a}"] - S_i) * max(e_i, 0.0) - (g[f"D_{a}"] + S_i) * max(-e_i, 0.0)
            wh = float(x[ix[f"what_{a}"]])
            rate = e_i / g[f"c_{a}"] - g[f"sigma_{a}"] * wh
            bound = self.what_max[j]
            outward = (wh >= bound and rate > 0) or (wh <= -bound and rate < 0)  # projection
            d[f"what_{a}"] = 0.0 if outward else rate
        if "xf_q" in ix:  # command filters x'' = w^2 (q_d - x) - 2 zeta w x' (integrated, unused by this law)
            wf, zf = g["filter_omega"], g["filter_zeta"]
            for a in "qr":
                xf, xf_dot = float(x[ix[f"xf_{a}"]]), float(x[ix[f"xf_{a}_dot"]])
                d[f"xf_{a}"] = xf_dot
                d[f"xf_{a}_dot"] = wf * wf * (info[f"{a}_d"] - xf) - 2.0 * zf * wf * xf_dot
        for a in "uqr":  # ideal actuators (the still variants): their states stay where they start
            d[f"tau_act_{a}"] = 0.0
        return np.array([d[n] for n in self.names])


#: LawOptions of the law implemented here (the exact law; LawOptions' defaults)
EXACT_LAW = dict(virtual_rates="eq23", cross_terms="corrected", regulator="bio", derivatives="exact",
                 rate_error="virtual", position_coupling="raw", velocity_feedforward="sway_heave")
#: The generated variant of that law
VARIANT = "exact_bio"


def from_scenario(sc, state_names):
    """Build the NumPy closed loop from an auvsim scenario (helix reference, exact law, bio, no hold)."""
    options = sc.law_options
    if {k: options.get(k, v) for k, v in EXACT_LAW.items()} != EXACT_LAW:
        raise ValueError(f"the NumPy closed loop implements the exact law {EXACT_LAW} only, not {options}")
    if sc.variant != VARIANT:
        raise ValueError(f"the NumPy closed loop implements the {VARIANT} variant only")
    if sc.integrator.sample_period is not None:
        raise ValueError("no zero-order hold in the NumPy closed loop")
    ref = sc.reference  # the [reference] settings (the built trajectory is sc.trajectory)
    if ref.type != "helix" or ref.initial_blend_time != 0.0:
        raise ValueError("the NumPy closed loop implements a helix reference without a blend only")
    helix = dict(center=ref.center, radius=ref.radius, omega=ref.omega, climb=ref.climb, z0=ref.z0,
                 phase=ref.phase)
    c = sc.controller
    gains = {f"k{i + 1}": k for i, k in enumerate(c.k)}
    for group, vec in (("c", c.c), ("A", c.A), ("B", c.B), ("D", c.D), ("sigma", c.sigma)):
        gains.update({f"{group}_{ax}": v for ax, v in zip("uqr", vec)})
    gains.update(filter_omega=c.filter_omega, filter_zeta=c.filter_zeta, virtual_velocity_max=c.virtual_velocity_max)
    gains.update({f"what_max_{ax}": v for ax, v in zip("uqr", c.estimate_bounds)})
    return NumpyClosedLoop(dataclasses.asdict(sc.vehicle), sc.model_vehicle, gains, sc.limits.tau_max,
                           sc.disturbance.constant, helix, state_names)
