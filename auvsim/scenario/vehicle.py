"""[vehicle]: the paper's 5-DOF vehicle of Eq. (4), d_ii = linear + quadratic ``|.|`` (docs/model.md §3-4).

The parameters of the paper's plant, and the form of the controller's model of any plant (the
controller's model is the paper's 5-DOF model: [controller.model] changes it key by key).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ..checks import NONNEGATIVE, POSITIVE, number, setting


def _mass(default, doc):
    return setting(default, number(**POSITIVE), "kg", doc)


def _inertia(default, doc):
    return setting(default, number(**POSITIVE), "kg m^2", doc)


def _damping(default, unit, doc):
    return setting(default, number(**NONNEGATIVE), unit, doc)


@dataclass(frozen=True)
class Vehicle:
    """[vehicle]: Eq. (4) parameters, d_ii = linear + quadratic ``|.|`` (docs/model.md §3-4)."""

    SECTION: ClassVar[str] = "vehicle"
    m11: float = _mass(215.0, "surge mass incl. added mass")
    m22: float = _mass(265.0, "sway mass incl. added mass")
    m33: float = _mass(265.0, "heave mass incl. added mass (m - Z_wdot; Eq. 4 misprints N_rdot)")
    m55: float = _inertia(80.0, "pitch inertia incl. added inertia")
    m66: float = _inertia(80.0, "yaw inertia incl. added inertia")
    X_u: float = _damping(70.0, "kg/s", "linear surge damping")
    X_uu: float = _damping(100.0, "kg/m", "quadratic surge damping")
    Y_v: float = _damping(100.0, "kg/s", "linear sway damping")
    Y_vv: float = _damping(200.0, "kg/m", "quadratic sway damping")
    Z_w: float = _damping(100.0, "kg/s", "linear heave damping")
    Z_ww: float = _damping(200.0, "kg/m", "quadratic heave damping")
    M_q: float = _damping(50.0, "kg m^2/s", "linear pitch damping")
    M_qq: float = _damping(100.0, "kg m^2", "quadratic pitch damping")
    N_r: float = _damping(50.0, "kg m^2/s", "linear yaw damping")
    N_rr: float = _damping(100.0, "kg m^2", "quadratic yaw damping")
    W_GM: float = setting(
        36.3, number(), "N m", "rho g Nabla GM_L, pitch restoring (an assumption: docs/model.md §4)")
    m: float = _mass(185.0, "rigid-body mass (Section 5): the inertia of the water's acceleration in a current")
