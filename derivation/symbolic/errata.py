"""The paper's errata as data, each record backed by a computed check.

:data:`ERRATA` lists :class:`Erratum` records (equation, printed form,
derived form, consequence, check). :func:`run_checks` runs the checks and
returns one result per record, with the verdict computed from the
mathematics by the check function (never read from the record);
``expected`` is what the derivation established when this module was
written, so a changed verdict shows up as ``verdict != expected``.
:func:`report_markdown` renders the results (for ``auvsim verify``).
"""
import time
from dataclasses import dataclass, field
from typing import Callable

from . import checks_model as cm
from . import checks_proof as cp

__all__ = ["Erratum", "ERRATA", "run_checks", "report_markdown"]


@dataclass(frozen=True)
class Erratum:
    """One erratum / fact record.

    Attributes
    ----------
    key : str
        Short identifier.
    equation : str
        Where in the paper (equation number or section).
    printed : str
        What the paper prints.
    derived : str
        What the derivation gives (the form the project implements).
    consequence : str
        What follows for the design, the proof or the simulation.
    check : callable
        ``check() -> {"verdict": str, "details": dict}``.
    expected : str
        Verdict established by the derivation (for regression only).
    conventions : str
        The docs/ sections that fix the convention or state the
        consequence, if any.
    """
    key: str
    equation: str
    printed: str
    derived: str
    consequence: str
    check: Callable = field(repr=False)
    expected: str = cm.MISPRINT
    conventions: str = ""


M, C, S = cm.MISPRINT, cm.CORRECT, cm.SUBSTANTIVE

ERRATA = [
    Erratum("J", "Eq. (1)", "eta' = J(eta) nu with J's position block "
            "[[c psi c th, s psi c th, -s th], [-s psi, c psi, 0], "
            "[s th c psi, s th s psi, c th]]",
            "J's block is R^T (R = Rz(psi) Ry(theta)); Eq. (3) is p' = R "
            "[u v w]^T. Eq. (6) uses J correctly as R^T.",
            "Eq. (1) as printed is the inverse map; implement Eq. (3).",
            cm.check_eq1, M, "docs/model.md §1-2"),
    Erratum("m33", "Eq. (4)", "m33 = m - N_rdot",
            "m33 = m - Z_wdot (heave added mass, kg)",
            "Dimensionally inconsistent (kg - kg m^2); docs/model.md §4 "
            "takes m33 = 265 kg.", cm.check_m33, M, "docs/model.md §3-4"),
    Erratum("atan2", "Eq. (5)", "psi_d = arctan(yd'/xd')",
            "psi_d = atan2(yd', xd')",
            "arctan is off by pi on the legs with xd' < 0 (1000-1050, "
            "1200-1250, 1400-1450 s); the vehicle would be sent backwards.",
            cm.check_eq5, M, "docs/reference.md §3"),
    Erratum("eq8", "Eq. (8)", "v_p = sqrt(x_d^2+y_d^2+z_d^2), "
            "v_r = sqrt(x_d^2+y_d^2) (no dots)",
            "e' from e = R^T (p - p_d) and Eq. (3) equals Eq. (8) with "
            "v_p = |p_d'|, v_r = v_t = sqrt(xd'^2 + yd'^2); the r tan(theta) "
            "terms come from the body roll rate -r tan(theta)",
            "Rows of Eq. (8) are right once the dots are restored and v_r "
            "is read as v_t.", cm.check_eq8, M,
            "docs/model.md §2, docs/reference.md §3"),
    Erratum("eq15", "Eq. (15)", "e_z (w - v_p sin(theta) - v_t sin(theta) "
            "(cos e_psi - 1))",
            "e_z (w - v_p sin(e_theta) - v_t sin(theta) (cos e_psi - 1))",
            "Only Eq. (15) is affected: Eq. (17) and (19) are consistent "
            "with the corrected form.", cm.check_eq15, M, "docs/law.md §1"),
    Erratum("eq19", "Eq. (17), (19)", "u_d, alpha_d, beta_d; V1' = "
            "-(k1 e_x^2 + k2 e_y^2 + k3 e_z^2)/e + e_u e_x + e_alpha e_y "
            "- e_beta e_z", "same", "Right as printed.", cm.check_eq19, C,
            "docs/law.md §1"),
    Erratum("eq25", "Eq. (22)-(25)", "e_alpha', e_beta'; V2' with delta_1, "
            "delta_2", "same (exact for omega_v = omega_w = 0)",
            "Right as printed (with v_p, v_t the reference speeds).",
            cm.check_eq25, C, "docs/law.md §1"),
    Erratum("eq27", "Eq. (27)", "e_r pairs with e_alpha v_t cos e_psi / "
            "cos theta, e_q with e_beta v_p cos e_theta", "same",
            "Right as printed; it fixes which cross term each input must "
            "cancel.", cp.check_eq27, C, "docs/law.md §1, §3"),
    Erratum("eq29", "Eq. (29)", "tau_q has e_alpha v_t cos e_psi/cos theta, "
            "tau_r has e_beta v_p cos e_theta",
            "tau_q = m55 (q_d' - f_q - e_beta v_p cos e_theta - S_q) - "
            "what_q, tau_r = m66 (r_d' - f_r - e_alpha v_t cos e_psi / "
            "cos theta - S_r) - what_r",
            "With the printed law Eq. (31) does not follow (cross terms "
            "remain); the swap is repeated in Eq. (35) and (52).",
            cp.check_eq29, S, "docs/law.md §3"),
    Erratum("eq31", "Eq. (31)", "... + e_u wt_u + e_q wt_q + e_r wt_r",
            "... + e_u wt_u/m11 + e_q wt_q/m55 + e_r wt_r/m66",
            "The estimator weights must be c_i/(2 m_ii) in V5 "
            "(docs/law.md §4, §7).", cp.check_eq31, M, "docs/law.md §3-4"),
    Erratum("eq34", "Eq. (33), (34), (38)", "V4' with A_i, B_i",
            "same, with 1/m_ii on the estimation-error terms; B_i = 0 iff "
            "B_j = D_j", "Right as printed apart from 1/m_ii (Eq. 31).",
            cp.check_eq34, C, "docs/law.md §2"),
    Erratum("eq35", "Eq. (35)", "e_beta' = -k5 e_beta - e_z + ...; "
            "e_u' = -S_u - x_e + wt_u; e_q', e_r' with swapped cross terms; "
            "no 1/m_ii",
            "e_beta' = -k5 e_beta + e_z + v_p (e_q cos e_theta + delta_2); "
            "e_u' = -S_u - e_x + wt_u/m11; e_q' = -S_q - e_beta v_p cos "
            "e_theta + wt_q/m55; e_r' = -S_r - e_alpha v_t cos e_psi / "
            "cos theta + wt_r/m66 (+ model-mismatch terms)",
            "Rows 1-4 right (left sides read e_x', e_y', e_z').",
            cp.check_eq35, M, "docs/law.md §3"),
    Erratum("eq37", "Eq. (36)-(37)", "for e_i < 0: f = 0, g(e_i) = e_i",
            "g(e_i) = max(-e_i, 0) = -e_i, so f - g - e_i = 0 holds",
            "Conclusion B_i = 0 (for B_j = D_j) survives.", cp.check_eq37, M,
            "docs/law.md §2"),
    Erratum("eq41", "Eq. (41)", "wt_i' = -wt_i - e_i / c_i",
            "implies what_i' = omega_i - what_i + e_i/c_i: needs the unknown "
            "disturbance. Implementable: what_i' = e_i/c_i (docs/law.md §4)",
            "Not implementable; with the implementable law the -c_i wt_i^2 "
            "terms of Eq. (42) disappear.", cp.check_eq41, S, "docs/law.md §4"),
    Erratum("eq42", "Eq. (42)", "V5' = ... - c_i wt_i^2 + delta",
            "with what_i' = e_i/c_i and weights c_i/(2 m_ii): V5' = "
            "-(k1 e_x^2+k2 e_y^2+k3 e_z^2)/e - k4 e_alpha^2 - k5 e_beta^2 "
            "- sum A_i S_i^2 + delta (no wt terms)",
            "Eq. (42) follows from Eq. (41) algebraically, but Eq. (41) is "
            "not implementable; V5' is only negative semidefinite.",
            cp.check_eq42, S, "docs/law.md §4, §7"),
    Erratum("eq43", "Eq. (43)", "2 V5' = ||z||^2",
            "V5' <= -min(...) ||z||^2 + delta (an inequality, opposite "
            "sign); 2 V5 = ||z||^2 is not an identity either",
            "Eq. (43) is false as written.", cp.check_eq43, S, "docs/law.md §7"),
    Erratum("eq44", "Eq. (44)", "V5' <= -2 gamma V5 + delta, gamma = min{k1, "
            "k2, k3, k4, A_u, A_q, A_r, c1, c2, c3}",
            "gamma omits k5; and V5' has no -e_u^2, -e_q^2, -e_r^2 terms "
            "(nor -wt^2 with the implementable estimator), so the "
            "inequality fails at states with only e_u, e_q, e_r nonzero",
            "Uniform ultimate boundedness does not follow from the proof.",
            cp.check_eq44, S, "docs/law.md §7"),
    Erratum("eq45", "Eq. (45)", "V5(t) <= V5(0) e^{-2 gamma t} + "
            "delta/(2 gamma)",
            "true with delta read as a constant bound delta_bar >= sup delta; "
            "false with the signal delta(t)",
            "Also 'V5 remains in (0, delta/(2 gamma))' holds only "
            "ultimately, not from t = 0.", cp.check_eq45, M,
            "docs/law.md §7"),
    Erratum("eq46", "Eq. (46)", "||z(t)|| <= ||z(0)|| e^{-gamma t} + "
            "sqrt(delta/gamma)",
            "does not follow: V5 contains e_u, e_q, e_r (not in z) and "
            "the S_i, wt_i weights differ from 1",
            "The bound must be stated with V5(0) and weight constants.",
            cp.check_eq46, S, "docs/law.md §7"),
    Erratum("eq47", "Appendix Eq. (47)", "r_d', q_d' with cos e_psi, "
            "cos e_theta in the denominators",
            "singular at cos e_psi = 0 and cos e_theta = 0 (pole, nonzero "
            "numerator); Eq. (23) is finite there",
            "Confirms the paper's motivation for Eq. (23).", cm.check_eq47, C,
            "docs/law.md §6"),
    Erratum("eq51", "Appendix Eq. (51)", "e'_u (x_e + e'_u') + e'_u (e_alpha "
            "v_t cos e_psi / cos theta + e'_u') + ...",
            "e'_u (e_x + e'_u') + e'_r (e_alpha v_t cos e_psi / cos theta + "
            "e'_r') + ...", "Typographical.", cp.check_eq51, M,
            "docs/law.md §6"),
    Erratum("eq52", "Appendix Eq. (52)", "cross terms as in Eq. (29)",
            "cross terms as in docs/law.md §3", "Same error as Eq. (29); "
            "the comparison law is run corrected (docs/law.md §6).",
            cp.check_eq52, S, "docs/law.md §6"),
    Erratum("units", "Section 5 parameter list", "X_u|u| = 100 kg/s, "
            "Y_v = 100 kg/m, Z_w|w| = 200 kg/s, N_r = -30 kg (added "
            "inertia); added masses named X_u, Y_v, N_r",
            "X_u|u| kg/m, Y_v kg/s, Z_w|w| kg/m, N_rdot kg m^2",
            "Numbers usable as in docs/model.md §4.", cm.check_units, M,
            "docs/model.md §4"),
    Erratum("reference", "Section 5 reference", "1050-1200 piece constant "
            "(-104.4, 66); -154.1; -204",
            "y_d = -84 + (t - 1050); -154.4; -204.4 (docs/reference.md §1)",
            "Printed: a 150 m jump at 1050 s and zero speed (v_t = 0 makes "
            "Eq. 23 singular), 0.3 m and 0.1 m jumps at 1250 and 1450 s.",
            cm.check_reference, M, "docs/reference.md §1"),
    Erratum("mismatch", "Eq. (29)-(42), docs/law.md §5",
            "q_d', r_d' treated as known exactly",
            "the exact q_d', r_d' depend on the unknown disturbances; along "
            "the controller's model the closed loop carries mismatch terms "
            "sum_i dX_d/dnu_i (plant - model)_i, absent from Eq. (31)-(42)",
            "Zero only if what = omega and omega_v = omega_w = 0; the "
            "estimator cancels the e_i wt_i/m_ii terms but not these.",
            cp.check_mismatch, S, "docs/law.md §5"),
    Erratum("decoupling", "Eq. (29), docs/law.md §5",
            "law stated as explicit; 'singularity avoided'",
            "tau = F + G tau, det(I - G) = (1 - G_qq)(1 - G_rr) since "
            "G_u* = 0 and G_rq = 0; on a straight level track det = "
            "(1 - m11 u/(m33 v_t))(1 - m11 u/(m22 v_t)): 0.0356 at "
            "u = v_t = 1 m/s (on any track with zero errors, u = v_p: "
            "(1 - m11/m33)(1 - m11/m22)), zero at u = (m22/m11) v_t (a "
            "double root, no sign change, since m22 = m33); negative "
            "(-0.153) just after a 90 deg corner, through the "
            "v_t cos(theta)(1 - cos e_psi) term of G_qq",
            "The exact law passes through a singularity in every corner "
            "recovery.", cp.check_decoupling, S, "docs/law.md §5"),
]


def run_checks(keys=None):
    """Run the checks of :data:`ERRATA`.

    Parameters
    ----------
    keys : iterable of str, optional
        Restrict to these record keys.

    Returns
    -------
    list of dict
        One per record: ``key, equation, printed, derived, consequence,
        conventions, verdict`` (computed), ``expected``, ``details``,
        ``seconds``.
    """
    out = []
    for rec in ERRATA:
        if keys is not None and rec.key not in keys:
            continue
        t0 = time.perf_counter()
        res = rec.check()
        out.append({"key": rec.key, "equation": rec.equation,
                    "printed": rec.printed, "derived": rec.derived,
                    "consequence": rec.consequence,
                    "conventions": rec.conventions,
                    "verdict": res["verdict"], "expected": rec.expected,
                    "details": res["details"],
                    "seconds": time.perf_counter() - t0})
    return out


def report_markdown(results):
    """Render :func:`run_checks` results as a Markdown report."""
    lines = ["# Errata of the seed paper (computed checks)", "",
             "| key | equation | verdict | as expected |",
             "|---|---|---|---|"]
    for r in results:
        ok = "yes" if r["verdict"] == r["expected"] else "**NO**"
        lines.append(f"| {r['key']} | {r['equation']} | {r['verdict']} "
                     f"| {ok} |")
    for r in results:
        lines += ["", f"## {r['equation']} ({r['key']}): {r['verdict']}", "",
                  f"- printed: {r['printed']}", f"- derived: {r['derived']}",
                  f"- consequence: {r['consequence']}"]
        if r["conventions"]:
            lines.append(f"- conventions: {r['conventions']}")
        lines.append("- details:")
        for k, v in r["details"].items():
            lines.append(f"  - {k}: {v}")
    return "\n".join(lines) + "\n"
