"""Control laws (Eq. 29-30, 52), the implicit solve and its decoupling matrix.

The SymPy twin of the law part of ``derivation/controller.py``
(docs/law.md §3, §5, §6, §9). The law is implicit (docs/law.md §5):
``q_d'`` and ``r_d'`` are total derivatives along the controller's model and
contain ``v', w', q', r'`` (and ``u'``), hence ``tau``. Writing the law as
``tau = Phi(tau)``, ``Phi`` is affine: ``Phi(tau) = F + G tau`` with
``F = Phi(0)`` and ``G = dPhi/dtau``, and the law is
``tau = (I - G)^{-1} F``.

Law families (:data:`LAW_FAMILIES`)
-----------------------------------
``"corrected"``
    docs/law.md §3: ``tau_q`` carries ``e_beta v_p cos(e_theta)`` and
    ``tau_r`` carries ``e_alpha v_t cos(e_psi)/cos(theta)`` (the pairing
    required by Eq. 27).
``"printed"``
    Eq. (29) as printed: the two cross terms swapped.
``"xu"``
    Appendix Eq. (47)-(52), ``l_i = k_i``, cross terms corrected as in
    docs/law.md §3 (Eq. 52 prints them swapped too), docs/law.md §6.
``"xu_printed"``
    Eq. (52) as printed: Eq. (47) with the swapped cross terms (for the
    errata check only).

Regulators: ``"bio"`` uses the outputs ``S_i`` of Eq. (28); ``"linear"``
replaces ``S_i`` by ``K_i e_i`` with ``K_i = B_j / A_j`` (docs/law.md §6).

Designs
-------
A :class:`Design` is a family and a regulator plus the departures of
docs/law.md §9 and docs/default_scenario.md §3: command-filtered
derivatives (the law uses the filter states ``xf_q_dot``, ``xf_r_dot`` in
place of ``q_d'``, ``r_d'``, so it no longer contains ``tau``: ``G = 0``,
``det(I - G) = 1``), rate errors from the filter outputs, the position
Lyapunov function ``sqrt(1 + |p_e|^2) - 1`` (normalised cross terms), no
sway/heave feed-forward and the smooth virtual-velocity limit (see
:mod:`.tracking_errors`). Every function here takes a family name (the
paper's design with that family) or a :class:`Design`.
"""
from dataclasses import dataclass, replace
from functools import lru_cache

import sympy as sp

from .model import controller_model_rhs, f_terms, total_derivative
from .reference import reference_quantities
from .symbols import symbols
from .tracking_errors import POSITION_LYAPUNOV, error_variables, xu_virtual_controls

__all__ = ["LAW_FAMILIES", "REGULATORS", "DERIVATIVES", "RATE_ERRORS",
           "Design", "as_design", "is_xu", "virtual_controls", "cross_terms",
           "regulator_terms", "command_filter_rhs", "control_law",
           "decoupling_closed_form"]

#: The law families: (virtual rates, cross terms) of Eq. (23)/(47) and
#: docs/law.md §3 / Eq. (29).
LAW_FAMILIES = ("corrected", "printed", "xu", "xu_printed")
REGULATORS = ("bio", "linear")
#: What the law uses for q_d', r_d': the exact total derivatives
#: (docs/law.md §5) or the command-filter derivatives (docs/law.md §9, D1).
DERIVATIVES = ("exact", "filtered")
#: e_q, e_r against the virtual rates (Eq. 24) or the filter outputs.
RATE_ERRORS = ("virtual", "filter_output")


@dataclass(frozen=True)
class Design:
    """One controller design of the SymPy derivation.

    Parameters
    ----------
    family : {"corrected", "printed", "xu", "xu_printed"}
        :data:`LAW_FAMILIES`.
    regulator : {"bio", "linear"}
        ``S_i`` of Eq. (28) or ``(B_j / A_j) e_i`` (docs/law.md §6).
    derivatives : {"exact", "filtered"}
        ``q_d'``, ``r_d'`` in ``tau_q``, ``tau_r``: total derivatives along
        the controller's model, or the states ``xf_q_dot``, ``xf_r_dot`` of
        the command filters :func:`command_filter_rhs` (D1).
    rate_error : {"virtual", "filter_output"}
        ``e_q = q - q_d``, ``e_r = r - r_d`` (Eq. 24), or
        ``e_q = q - xf_q``, ``e_r = r - xf_r``.
    position_lyapunov : {"quadratic", "sqrt"}
        ``V1 = |p_e|^2 / 2`` (Eq. 14) or ``sqrt(1 + |p_e|^2) - 1`` (D2).
    feedforward : bool
        The ``-v``, ``+w`` of Eq. (17) in ``alpha_d``, ``beta_d`` (D3).
    velocity_limit : bool
        Smooth limit of ``alpha_d``, ``beta_d`` (D4).
    environment : {"still", "ocean"}
        The closed loop: still water and the true state, or the plant in a
        current, the controller on the measured state and first-order
        actuators (docs/environment.md).

    The defaults are the paper's design with the corrected law.
    """

    family: str = "corrected"
    regulator: str = "bio"
    derivatives: str = "exact"
    rate_error: str = "virtual"
    position_lyapunov: str = "quadratic"
    feedforward: bool = True
    velocity_limit: bool = False
    environment: str = "still"

    def __post_init__(self):
        for name, allowed in (("family", LAW_FAMILIES),
                              ("regulator", REGULATORS),
                              ("derivatives", DERIVATIVES),
                              ("rate_error", RATE_ERRORS),
                              ("position_lyapunov", POSITION_LYAPUNOV),
                              ("feedforward", (True, False)),
                              ("velocity_limit", (True, False)),
                              ("environment", ("still", "ocean"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"Design.{name}={getattr(self, name)!r}; "
                                 f"allowed: {allowed}")

    @property
    def error_options(self):
        """Keyword arguments of :func:`.tracking_errors.error_variables`."""
        return dict(position_lyapunov=self.position_lyapunov,
                    feedforward=self.feedforward,
                    velocity_limit=self.velocity_limit)


def as_design(variant="corrected", regulator=None):
    """A :class:`Design` from a family name (the paper's design) or a Design.

    ``regulator``, if given, replaces the design's regulator.
    """
    if isinstance(variant, Design):
        design = variant
    elif variant in LAW_FAMILIES:
        design = Design(family=variant)
    else:
        raise ValueError(f"unknown variant {variant!r}; law families: "
                         f"{LAW_FAMILIES}")
    if regulator is not None and regulator != design.regulator:
        if regulator not in REGULATORS:
            raise ValueError(f"unknown regulator {regulator!r}")
        design = replace(design, regulator=regulator)
    return design


def is_xu(variant):
    """True for the appendix (Eq. 47) families."""
    return as_design(variant).family.startswith("xu")


def virtual_controls(variant="corrected"):
    """``(u_d, q_d, r_d, e_u, e_q, e_r)`` of the given family or design.

    ``e_q``, ``e_r`` are against ``q_d``, ``r_d`` (Eq. 24) or, with
    ``rate_error = "filter_output"``, against the filter outputs
    ``xf_q``, ``xf_r``.
    """
    design = as_design(variant)
    ev = error_variables(**design.error_options)
    vc = xu_virtual_controls(**design.error_options) if is_xu(design) else ev
    if design.rate_error == "filter_output":
        s = symbols()
        e_q, e_r = s.q - s.xf_q, s.r - s.xf_r
    else:
        e_q, e_r = vc["e_q"], vc["e_r"]
    return ev["u_d"], vc["q_d"], vc["r_d"], ev["e_u"], e_q, e_r


def cross_terms(variant="corrected"):
    """Cross terms ``(X_q, X_r)`` subtracted in ``tau_q``, ``tau_r``.

    Returns
    -------
    tuple
        Corrected (docs/law.md §3): ``(e_beta v_p cos e_theta,
        e_alpha v_t cos e_psi / cos theta)``; printed Eq. (29): swapped.
    """
    s = symbols()
    design = as_design(variant)
    ev = error_variables(**design.error_options)
    ref = reference_quantities()
    xq = ev["e_beta"] * ref["v_p"] * sp.cos(ev["e_theta"])
    xr = ev["e_alpha"] * ref["v_t"] * sp.cos(ev["e_psi"]) / sp.cos(s.theta)
    if design.family in ("printed", "xu_printed"):
        return xr, xq
    return xq, xr


def regulator_terms(variant="corrected", regulator=None):
    """What replaces the velocity errors in the law: ``S_i`` or ``K_i e_i``."""
    s = symbols()
    design = as_design(variant, regulator)
    if design.regulator == "bio":
        return s.S_u, s.S_q, s.S_r
    _, _, _, e_u, e_q, e_r = virtual_controls(design)
    return (s.B_u / s.A_u * e_u, s.B_q / s.A_q * e_q, s.B_r / s.A_r * e_r)


def command_filter_rhs(q_d, r_d):
    """Second-order command filters on ``q_d`` and ``r_d`` (docs/law.md §9, D1).

    ``xf'' = omega_f^2 (x_d - xf) - 2 zeta_f omega_f xf'``, i.e. the
    transfer function ``omega_f^2 / (s^2 + 2 zeta_f omega_f s + omega_f^2)``
    from ``x_d`` to ``xf``, written as two first-order states each.

    Returns
    -------
    dict
        ``{xf_q: xf_q_dot, xf_q_dot: ..., xf_r: xf_r_dot, xf_r_dot: ...}``.
    """
    s = symbols()
    w, zeta = s.filter_omega, s.filter_zeta
    out = {}
    for x, x_dot, target in ((s.xf_q, s.xf_q_dot, q_d),
                             (s.xf_r, s.xf_r_dot, r_d)):
        out[x] = x_dot
        out[x_dot] = w**2 * (target - x) - 2 * zeta * w * x_dot
    return out


def _solve3(M, F):
    """Cramer's rule for a 3x3 system (no simplification; returns x, det)."""
    a = M
    det = (a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
           - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
           + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]))
    xs = []
    for j in range(3):
        Mj = a.copy()
        Mj[:, j] = F
        dj = (Mj[0, 0] * (Mj[1, 1] * Mj[2, 2] - Mj[1, 2] * Mj[2, 1])
              - Mj[0, 1] * (Mj[1, 0] * Mj[2, 2] - Mj[1, 2] * Mj[2, 0])
              + Mj[0, 2] * (Mj[1, 0] * Mj[2, 1] - Mj[1, 1] * Mj[2, 0]))
        xs.append(dj / det)
    return sp.Matrix(xs), det


@lru_cache(maxsize=None)
def _derivatives(xu, position_lyapunov, feedforward, velocity_limit):
    # depends on the design only through u_d, q_d, r_d
    design = Design(family="xu" if xu else "corrected",
                    position_lyapunov=position_lyapunov,
                    feedforward=feedforward, velocity_limit=velocity_limit)
    u_d, q_d, r_d, _, _, _ = virtual_controls(design)
    model = controller_model_rhs()
    return (total_derivative(u_d, model), total_derivative(q_d, model),
            total_derivative(r_d, model))


@lru_cache(maxsize=None)
def _law(design):
    s = symbols()
    ev = error_variables(**design.error_options)
    u_d, q_d, r_d, e_u, e_q, e_r = virtual_controls(design)
    u_d_dot, q_d_dot, r_d_dot = _derivatives(is_xu(design),
                                             **design.error_options)
    if design.derivatives == "filtered":
        q_used, r_used = s.xf_q_dot, s.xf_r_dot
    else:
        q_used, r_used = q_d_dot, r_d_dot
    f_u, f_q, f_r = f_terms()
    xq, xr = cross_terms(design)
    Su, Sq, Sr = regulator_terms(design)
    Phi = sp.Matrix([
        s.m11 * (u_d_dot - f_u - ev["coupling"][0] - Su) - s.what_u,
        s.m55 * (q_used - f_q - xq - Sq) - s.what_q,
        s.m66 * (r_used - f_r - xr - Sr) - s.what_r,
    ])
    tau = sp.Matrix(s.tau)
    G = Phi.jacobian(tau)
    F = Phi.xreplace({tk: sp.Integer(0) for tk in s.tau})
    I_G = sp.eye(3) - G
    tau_sol, det = _solve3(I_G, F)
    return {"Phi": Phi, "G": G, "F": F, "tau": tau_sol, "det": det,
            "u_d_dot": u_d_dot, "q_d_dot": q_d_dot, "r_d_dot": r_d_dot,
            "q_d_dot_used": q_used, "r_d_dot_used": r_used,
            "u_d": u_d, "q_d": q_d, "r_d": r_d,
            "e_u": e_u, "e_q": e_q, "e_r": e_r,
            "cross": (xq, xr), "regulator": (Su, Sq, Sr)}


def control_law(variant="corrected", regulator=None):
    """The implicit control law and its exact solution.

    Parameters
    ----------
    variant : str or Design
        A family of :data:`LAW_FAMILIES` (docs/law.md §3, Eq. 29 as
        printed, Eq. 47/52; the paper's design) or a :class:`Design`.
    regulator : {"bio", "linear"}, optional
        ``S_i`` (Eq. 28) or ``K_i e_i`` with ``K_i = B_j/A_j``
        (docs/law.md §6); default the design's (``"bio"`` for a family).

    Returns
    -------
    dict
        ``Phi``: right side of ``tau = Phi(tau)`` (3x1, in the symbols
        ``tau_u, tau_q, tau_r``); ``G = dPhi/dtau`` (3x3); ``F = Phi(0)``;
        ``tau``: ``(I - G)^{-1} F`` (Cramer's rule); ``det``:
        ``det(I - G)``; and the ingredients ``u_d_dot, q_d_dot, r_d_dot``
        (total derivatives along the controller's model, with ``tau``),
        ``q_d_dot_used, r_d_dot_used`` (what the law uses: the same, or
        ``xf_q_dot, xf_r_dot`` with filtered derivatives),
        ``u_d, q_d, r_d, e_u, e_q, e_r``, ``cross`` (the cross terms of
        ``tau_q, tau_r``), ``regulator``.
    """
    return dict(_law(as_design(variant, regulator)))


def decoupling_closed_form(variant="corrected"):
    """Closed-form entries of ``G`` (derived by hand, checked in the tests).

    With ``c_psi = cos(e_psi)``, ``E = e``:

    * ``G_u* = 0`` (``u_d'`` has no ``tau``),
    * ``G_qu = m55/(m11 v_p) (m11 q/m33 - k3 e_x e_z / E^3)``,
    * ``G_qq = 1/v_p (m11 u/m33 + k3 e_x/E + v_t cos(theta) (1 - c_psi))``,
    * ``G_qr = m55/(m66 v_p) tan(theta) (k3 e_y/E + v_t sin(e_psi))``,
    * ``G_ru = m66 cos(theta)/(m11 v_t) (m11 r/m22 + k2 e_x e_y / E^3)``,
    * ``G_rq = 0`` (``r_d`` does not contain ``q``),
    * ``G_rr = cos(theta)/v_t (m11 u/m22 + k2 (e_x + e_z tan(theta))/E)``.

    For ``"xu"`` the q-row is divided by ``cos(e_theta)`` and the r-row by
    ``cos(e_psi)`` (Eq. 47). Hence ``det(I - G) = (1 - G_qq)(1 - G_rr)``.
    (The paper's design; with filtered derivatives ``G = 0``.)

    Returns
    -------
    sympy.Matrix
        3x3.
    """
    s = symbols()
    ev = error_variables()
    ref = reference_quantities()
    v_t, v_p = ref["v_t"], ref["v_p"]
    e_x, e_y, e_z, E = ev["e_x"], ev["e_y"], ev["e_z"], ev["e"]
    th = s.theta
    G_qu = s.m55 / (s.m11 * v_p) * (s.m11 * s.q / s.m33
                                    - s.k3 * e_x * e_z / E**3)
    G_qq = (s.m11 * s.u / s.m33 + s.k3 * e_x / E
            + v_t * sp.cos(th) * (1 - sp.cos(ev["e_psi"]))) / v_p
    G_qr = s.m55 / (s.m66 * v_p) * sp.tan(th) * (
        s.k3 * e_y / E + v_t * sp.sin(ev["e_psi"]))
    G_ru = s.m66 * sp.cos(th) / (s.m11 * v_t) * (
        s.m11 * s.r / s.m22 + s.k2 * e_x * e_y / E**3)
    G_rr = sp.cos(th) / v_t * (s.m11 * s.u / s.m22
                               + s.k2 * (e_x + e_z * sp.tan(th)) / E)
    G = sp.Matrix([[0, 0, 0], [G_qu, G_qq, G_qr], [G_ru, 0, G_rr]])
    if is_xu(variant):
        G[1, :] = G[1, :] / sp.cos(ev["e_theta"])
        G[2, :] = G[2, :] / sp.cos(ev["e_psi"])
    return G
