"""[controller]: the law's structure, gains and regulator constants, and the choice of the generated variant
(docs/law.md §8-9)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from .. import checks, manifest
from ..checks import NONNEGATIVE, POSITIVE, axes, number, setting, vector
from .vehicle import Vehicle

_LAW = manifest.law_option_values()
#: The options whose first value is the paper's own law (the others choose between compared laws).
_PAPER_OPTIONS = ("derivatives", "rate_error", "position_coupling", "velocity_feedforward", "virtual_velocity_limit")


def _law_option(name, doc):
    return setting(_LAW[name][0], checks.choice(_LAW[name]), doc=doc)


def _vehicle_overrides(value, where):
    """[controller.model]: some [vehicle] keys, for the controller's internal model only."""
    if not isinstance(value, dict):
        where.fail(f"expected a table of vehicle parameters, got {value!r}")
    given = checks.parse_section(Vehicle, value, where)
    return {k: getattr(given, k) for k in value}


_vehicle_overrides.describe = lambda: "a table of [vehicle] keys"


@dataclass(frozen=True)
class Controller:
    """[controller]: law structure, gains and regulator constants (docs/law.md §8-9)."""

    SECTION: ClassVar[str] = "controller"
    virtual_rates: str = _law_option("virtual_rates", "Eq. 23 (eq23) or Xu et al.'s Eq. 47 (eq47)")
    cross_terms: str = _law_option("cross_terms", "corrected pairing (Eq. 27) or Eq. 29 as printed")
    regulator: str = _law_option("regulator", "shunting model Eq. 28 (bio) or (B/A) e (linear)")
    derivatives: str = _law_option("derivatives", "q_d', r_d' exact (implicit law) or command-filtered")
    rate_error: str = _law_option("rate_error", "e_q = q - q_d (virtual) or q - x_f (filter_output)")
    position_coupling: str = _law_option("position_coupling", "cross terms e_i (raw) or e_i / e (normalized)")
    velocity_feedforward: str = _law_option("velocity_feedforward", "-v, +w of Eq. 17 (sway_heave) or none")
    k: tuple = setting((2.0, 0.5, 1.0, 0.5, 0.5), vector(5, **POSITIVE), "", "k1..k5 (k5 not printed: assumed)",
                       params=("k1", "k2", "k3", "k4", "k5"))
    c: tuple = setting((0.5, 0.1, 0.1), vector(3, **POSITIVE), "", "estimator weights c_u, c_q, c_r",
                       params=axes("c"))
    sigma: tuple = setting((0.0, 0.0, 0.0), vector(3, **NONNEGATIVE), "1/s", "estimator leakage",
                           params=axes("sigma"))
    A: tuple = setting((12.0, 14.5, 14.0), vector(3, **POSITIVE), "1/s", "shunting decay rates A_j",
                       params=axes("A"))
    B: tuple = setting((10.0, 9.0, 9.5), vector(3, **POSITIVE), "", "shunting upper bounds B_j", params=axes("B"))
    D: tuple = setting((10.0, 9.0, 9.5), vector(3, **POSITIVE), "", "shunting lower bounds D_j (= B_j)",
                       params=axes("D"))
    filter_omega: float = setting(10.0, number(**POSITIVE), "rad/s", "command-filter bandwidth",
                                  params=("filter_omega",))
    filter_zeta: float = setting(1.0, number(**POSITIVE), "", "command-filter damping", params=("filter_zeta",))
    estimate_bounds: tuple = setting((math.inf,) * 3, vector(3, allow_inf=True, **POSITIVE), "N, N m, N m",
                                     "projection |what_i| <= bound (inf = off)", params=axes("what_max"))
    virtual_velocity_max: float = setting(math.inf, number(allow_inf=True, **POSITIVE), "",
                                          "limit of |sin e| in alpha_d, beta_d (inf = off)",
                                          params=("virtual_velocity_max",))
    model: dict = setting(None, checks.optional(_vehicle_overrides), "",
                          "vehicle parameters of the controller's model only (model mismatch)")

    def check(self, where):
        for j, (b, d) in enumerate(zip(self.B, self.D)):
            if b != d:
                where.at(f"D[{j}]").fail(f"is {d:g} but B[{j}] is {b:g}; the stability proof needs B_j = D_j "
                                         "(Eq. 36-38)", "D equal to B")

    def law_options(self):
        """The builder's structural options (``derivation.controller.LawOptions`` fields).

        A finite ``virtual_velocity_max`` needs the structural limit; with inf
        either variant computes the same law (the limit is then the identity).
        """
        derived = ("virtual_velocity_limit", "environment", "plant", "inputs")
        options = {name: getattr(self, name) for name in _LAW if name not in derived}
        options["virtual_velocity_limit"] = "smooth" if math.isfinite(self.virtual_velocity_max) else "none"
        return options


def variant_for(options):
    """The generated variant with these options, or None (see :meth:`Controller.law_options`)."""
    variants = manifest.load()["variants"]
    for name, variant in variants.items():
        if variant["options"] == options:
            return name
    if options["virtual_velocity_limit"] == "none":
        relaxed = dict(options, virtual_velocity_limit="smooth")
        for name, variant in variants.items():
            if variant["options"] == relaxed:
                return name
    return None


def _describe(options):
    return ", ".join(f"{k}={v}" for k, v in options.items())
