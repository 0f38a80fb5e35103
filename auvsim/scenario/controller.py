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
#: The options that are no key of [controller]: derived from one, or set by [plant] and the water.
_NOT_KEYS = ("virtual_velocity_limit", "environment", "plant", "inputs")
#: The options of the paper's law alone (a baseline family ignores them).
_PAPER_LAW = tuple(n for n in _LAW if n not in ("family", "environment", "plant", "inputs"))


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
    family: str = _law_option("family", "the paper's law, or a baseline: LOS / integral LOS / adaptive LOS guidance "
                              "with PID or sliding-mode autopilots, or PythonVehicleSimulator's REMUS 100 "
                              "autopilots on the fins (docs/baselines.md)")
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
    # the baseline families (docs/baselines.md §5: how the defaults were chosen)
    lookahead: tuple = setting((10.0, 10.0), vector(2, **POSITIVE), "m", "LOS lookahead distances Delta_h, Delta_v",
                               params=("los_delta_h", "los_delta_v"))
    ilos_kappa: tuple = setting((0.5, 0.5), vector(2, **POSITIVE), "", "integral LOS gains kappa_h, kappa_v",
                                params=("ilos_kappa_h", "ilos_kappa_v"))
    alos_gamma: tuple = setting((0.002, 0.002), vector(2, **POSITIVE), "1/(m s)",
                                "adaptive LOS adaptation gains gamma_h, gamma_v", params=("alos_gamma_h", "alos_gamma_v"))
    speed_gain: float = setting(0.2, number(**POSITIVE), "1/s", "along-track speed law gain k_s", params=("speed_k",))
    speed_saturation: float = setting(5.0, number(**POSITIVE), "m", "along-track error where the speed law saturates",
                                      params=("speed_delta",))
    pid_surge: tuple = setting((1.0, 0.1), vector(2, **NONNEGATIVE), "1/s, 1/s^2", "PI surge Kp, Ki",
                               params=("pid_kp_u", "pid_ki_u"))
    pid_pitch: tuple = setting((1.0, 2.0, 0.1), vector(3, **NONNEGATIVE), "1/s^2, 1/s, 1/s^3", "PID pitch Kp, Kd, Ki",
                               params=("pid_kp_theta", "pid_kd_theta", "pid_ki_theta"))
    pid_heading: tuple = setting((1.0, 2.0, 0.1), vector(3, **NONNEGATIVE), "1/s^2, 1/s, 1/s^3",
                                 "PID heading Kp, Kd, Ki", params=("pid_kp_psi", "pid_kd_psi", "pid_ki_psi"))
    smc_lambda: tuple = setting((1.0, 1.0), vector(2, **POSITIVE), "1/s", "sliding surfaces' lambda (pitch, heading)",
                                params=("smc_lambda_theta", "smc_lambda_psi"))
    smc_kd: tuple = setting((1.0, 1.0), vector(2, **NONNEGATIVE), "1/s", "sliding-mode K_d (pitch, heading)",
                            params=("smc_kd_theta", "smc_kd_psi"))
    smc_switching: tuple = setting((0.05, 0.05), vector(2, **NONNEGATIVE), "rad/s^2",
                                   "sliding-mode switching gains K_sigma (pitch, heading)",
                                   params=("smc_k_theta", "smc_k_psi"))
    smc_boundary: tuple = setting((0.1, 0.1), vector(2, **POSITIVE), "rad/s",
                                  "sliding-mode boundary layers phi (pitch, heading)",
                                  params=("smc_phi_theta", "smc_phi_psi"))
    reference_omega: tuple = setting((1.0, 1.0), vector(2, **POSITIVE), "rad/s",
                                     "reference models' natural frequencies (pitch, heading)",
                                     params=("ref_omega_theta", "ref_omega_psi"))
    reference_zeta: tuple = setting((1.0, 1.0), vector(2, **POSITIVE), "", "reference models' damping (pitch, heading)",
                                    params=("ref_zeta_theta", "ref_zeta_psi"))
    # PythonVehicleSimulator's REMUS 100 autopilots (family pvs_autopilots, docs/baselines.md §2.5); the defaults
    # are PVS's, vehicles/remus100.py at commit c717e07, line numbers in the docs' table
    depth_autopilot: tuple = setting((0.02, 0.1, 100.0), vector(3, **POSITIVE), "rad/s, rad/m, s",
                                     "PVS depth loop: command low-pass omega_z, Kp_z, integral time T_z (l.234-236)",
                                     params=("pvs_omega_z", "pvs_kp_z", "pvs_t_z"))
    pitch_autopilot: tuple = setting((5.0, 2.0, 0.3, 5.0), vector(4, **NONNEGATIVE), "1, s, 1/s, s/m",
                                     "PVS pitch PID to the stern planes: Kp, Kd, Ki, heave-velocity gain K_w "
                                     "(l.237-240)",
                                     params=("pvs_kp_theta", "pvs_kd_theta", "pvs_ki_theta", "pvs_k_w"))
    nomoto: tuple = setting((1.0, 0.25), vector(2, **POSITIVE), "s, 1/s",
                            "Nomoto model of the PVS heading SMC: T, K = r_max / delta_max (l.206, 211-212)",
                            params=("pvs_nomoto_t", "pvs_nomoto_k"))
    heading_smc: tuple = setting((0.1, 0.5, 0.05, 0.1), vector(4, **POSITIVE), "1/s, 1, rad/s, rad/s",
                                 "PVS heading integral SMC: lambda, K_d, K_sigma, boundary layer phi_b (l.226-229)",
                                 params=("pvs_lambda", "pvs_kd", "pvs_k_sigma", "pvs_phi"))
    heading_reference: tuple = setting((0.1, 1.0, math.radians(5.0)), vector(3, **POSITIVE), "rad/s, 1, rad/s",
                                       "PVS heading reference model: omega, zeta, rate limit r_max (l.218-220)",
                                       params=("pvs_ref_omega", "pvs_ref_zeta", "pvs_r_max"))
    propeller_rpm: float = setting(0.0, number(**NONNEGATIVE), "rpm",
                                   "pvs_autopilots' constant shaft speed (PVS's step command, 1525 rpm in its "
                                   "demonstration); 0: the along-track speed law sets it", params=("pvs_rpm",))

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
        options = self._section_options()
        if self.family != "paper":  # a baseline: the paper's law's own options do not apply (docs/baselines.md)
            options.update({name: _LAW[name][0] for name in self.paper_law_options()})
        return options

    def paper_law_options(self):
        """The options of the paper's law alone that this section sets away from their defaults (a baseline
        family ignores them: its law description names them)."""
        options = self._section_options()
        return {k: options[k] for k in _PAPER_LAW if options[k] != _LAW[k][0]}

    def _section_options(self):
        """The structural options this section sets, as written (``virtual_velocity_limit`` from
        ``virtual_velocity_max``)."""
        options = {name: getattr(self, name) for name in _LAW if name not in _NOT_KEYS}
        options["virtual_velocity_limit"] = "smooth" if math.isfinite(self.virtual_velocity_max) else "none"
        return options


def variant_for(options):
    """The generated variant with these options, or None (see :meth:`Controller.law_options`).

    Parameters
    ----------
    options : dict
        Every structural option of the generated loop, ``derivation.controller.LawOptions`` field -> value
        (:attr:`auvsim.Scenario.law_options`).

    Returns
    -------
    str or None
        The name of the generated variant (``manifest.json``) whose options are ``options``; where
        ``virtual_velocity_limit`` is ``"none"`` and no variant has it, the variant with ``"smooth"`` and the
        same other options (with ``virtual_velocity_max`` = inf the limit is the identity: the same law).
        None when no variant matches.
    """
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
