"""The REMUS 100: Fossen's six-DOF model of Prestero's vehicle, with its propeller, stern planes and rudder.

The plant's mathematics is ``derivation/remus100.py`` (every coefficient with its source in
``derivation/remus100_parameters.py``; docs/remus100.md).  Here: its ``[plant]`` keys (the
controller's model speed, parameter changes, the actuators' limits and lags), its ``[initial]``
keys (roll and the actuator states), the checks of a scenario on it, its metrics and figure
(the actuators and roll, docs/remus100_study.md) and the units of its recorded variables.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from derivation import remus100_parameters

from .. import checks
from ..checks import POSITIVE, number, setting, vector
from ..metric_spec import Metric, Statistic, Value
from .base import PlantType

_ACTUATOR_VALUES = remus100_parameters.actuator_values()
_PARAMETERS = remus100_parameters.values()
_PARAMETER_UNITS = {k: v[1] for k, v in remus100_parameters.PARAMETERS.items()}
DEGREES = 180.0 / math.pi
#: The actuators: name, label, unit, and the factor from the internal unit (rpm, rad).
ACTUATORS = (("n", "shaft speed", "rpm", 1.0), ("delta_s", "stern planes", "deg", DEGREES),
             ("delta_r", "rudder", "deg", DEGREES))


#: Physical ranges of [plant.parameters]: (low, high, what bounds them); a bound of None is open.  Added
#: masses are <= 0 and damping >= 0 by Fossen's sign conventions (Fossen 2021, §6.3 and §6.4).
_RANGES = {
    **{name: (950.0, 1100.0, "the density of water, fresh to hypersaline") for name in ("rho", "rho_spheroid")},
    "g": (9.78, 9.84, "WGS-84 normal gravity, 9.780 m/s^2 at the equator to 9.832 at the poles"),
    "latitude": (-90.0, 90.0, "a latitude"),
    **{name: (0.0, None, "a mass, inertia, length, area or time (positive)")
       for name in ("m", "I_x", "I_y", "I_z", "buoyancy", "S_hull", "L_hull", "D_hull", "D_prop", "A_rudder",
                    "A_stern", "J_max", "U_alloc_min", "L_auv", "D_auv", "spheroid_scale", "S_fin", "T1", "T2",
                    "T6")},
    **{name: (None, 0.0, "an added mass") for name in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot",
                                                             "N_rdot")},
    **{name: (0.0, None, "a damping, or a drag, lift or propeller coefficient")
       for name in ("D11", "D22", "D33", "D44", "D55", "D66", "D11_decay", "CD_0", "CL_alpha", "CD_induced",
                    "Cd_crossflow", "KT_0", "KT_max", "KQ_0", "KQ_max", "K_prop_scale", "CL_rudder", "CL_stern",
                    "r44", "Cd_hull", "zeta4", "zeta5", "munk_factor")},
    **{name: (0.0, 1.0, "a fraction") for name in ("t_prop", "wake_factor", "planform_fraction", "oswald")},
    **{name: (-10.0, 10.0, "a position on a vehicle of 1.6 m, in metres")
       for name in ("x_g", "y_g", "z_g", "x_b", "y_b", "z_b", "x_rudder", "x_stern")},
}


def _parameter_changes(value, where):
    """[plant.parameters]: REMUS 100 parameters that differ from derivation/remus100_parameters.py, each within
    its physical range (:data:`_RANGES`)."""
    if not isinstance(value, dict):
        where.fail(f"expected a table of REMUS 100 parameters, got {value!r}")
    out = {}
    for key, v in value.items():
        if key not in _PARAMETERS:
            where.at(key).fail("is not a REMUS 100 parameter", ", ".join(_PARAMETERS))
        out[key] = number()(v, where.at(key))
        low, high, what = _RANGES.get(key, (None, None, ""))
        below = low is not None and (out[key] <= low if what.endswith("(positive)") else out[key] < low)
        if below or (high is not None and out[key] > high):
            where.at(key).fail(f"is {out[key]:g} {_PARAMETER_UNITS[key]}", _allowed(key))
    return out


def _allowed(name):
    """What [plant.parameters] accepts for ``name``: its range and what bounds it (:data:`_RANGES`)."""
    low, high, what = _RANGES.get(name, (None, None, ""))
    if low is None and high is None:
        return "a number"
    span = f"{'>' if what.endswith('(positive)') else '>='} {low:g}" if high is None else \
        (f"<= {high:g}" if low is None else f"{low:g} to {high:g}")
    return f"{span}: {what}"


_parameter_changes.describe = lambda: "a table of REMUS 100 parameters (derivation/remus100_parameters.py)"


def describe_parameters():
    """(name, default, allowed, unit, source) of every [plant.parameters] key, for the scenario reference."""
    return [(name, _PARAMETERS[name], _allowed(name), unit, source)
            for name, (value, unit, source) in remus100_parameters.PARAMETERS.items()]


def _actuator_setting(names, unit, doc, degrees=False, allow_inf=False, high=None):
    """A [plant] actuator setting: default from derivation/remus100_parameters.py ACTUATORS; at most ``high``
    (fins: 60 deg, beyond which a control surface stalls and its lift model means nothing)."""
    values = tuple(_ACTUATOR_VALUES[n] for n in names)
    bounds = dict(POSITIVE, hi=high) if high is not None else POSITIVE
    check = number(allow_inf=allow_inf, **bounds) if len(names) == 1 else vector(len(names), allow_inf=allow_inf,
                                                                                 **bounds)
    source = "; ".join(f"{n}: {remus100_parameters.ACTUATORS[n][2]}" for n in names)
    return setting(values[0] if len(names) == 1 else values, check, unit, f"{doc} ({source})", params=names,
                   to_vector=np.deg2rad if degrees else None)


@dataclass(frozen=True)
class Remus100Keys:
    """The REMUS 100's [plant] keys: the controller's model is the paper's 5-DOF model derived from the
    six-DOF one at ``model_speed`` (docs/remus100.md §6), changed by [controller.model]; the actuator keys
    are used by ``inputs = "fins"`` (docs/remus100.md §5.3)."""

    model_speed: float = setting(1.0, number(**POSITIVE), "m/s",
                                 "forward speed U0 of the 5-DOF model derived for the controller (remus100)")
    parameters: dict = setting(None, checks.optional(_parameter_changes), "",
                               "REMUS 100 parameters that differ from derivation/remus100_parameters.py")
    shaft_speed_max: float = _actuator_setting(("n_max",), "rpm", "propeller: largest |n|")
    fin_angle_max_deg: tuple = _actuator_setting(("delta_s_max", "delta_r_max"), "deg",
                                                 "stern planes, rudder: largest |delta|", degrees=True, high=60.0)
    shaft_rate_max: float = _actuator_setting(("n_rate_max",), "rpm/s", "propeller: largest |n'|", allow_inf=True)
    fin_rate_max_deg: tuple = _actuator_setting(("delta_s_rate_max", "delta_r_rate_max"), "deg/s",
                                                "stern planes, rudder: largest |delta'|", degrees=True,
                                                allow_inf=True)
    shaft_time_constant: float = _actuator_setting(("T_n",), "s", "propeller: first-order lag")
    fin_time_constant: tuple = _actuator_setting(("T_delta_s", "T_delta_r"), "s",
                                                 "stern planes, rudder: first-order lag")

    def remus100_values(self):
        """The REMUS 100 run-time parameters (name -> float): the documented values with ``parameters``."""
        return {**_PARAMETERS, **(self.parameters or {})}


@dataclass(frozen=True)
class Remus100Initial:
    """The [initial] keys of the REMUS 100's own states."""

    roll: tuple = setting((0.0, 0.0), vector(2), "deg, deg/s", "roll angle phi and rate p (the REMUS 100)",
                          states=("phi", "p"), to_vector=np.deg2rad)
    remus100_actuators: tuple = setting((0.0, 0.0, 0.0), vector(3), "rpm, deg, deg",
                                        "shaft speed, stern planes, rudder (the REMUS 100's actuator states)",
                                        states=("n_act", "delta_s_act", "delta_r_act"),
                                        to_vector=lambda v: np.r_[v[0], np.deg2rad(v[1:])])


def _actuator_metrics():
    out = [Metric(("actuators", "roll_max_deg"), "roll_max_deg", "deg",
                  "largest |phi| (REMUS 100; NaN for the paper's vehicle)", Statistic("peak", "phi", scale=DEGREES)),
           Metric(("actuators", "speed_min"), "speed_min", "m/s", "slowest speed through the water (REMUS 100)",
                  Statistic("minimum", "U_r")),
           Metric(("actuators", "speed_max"), None, "m/s", "fastest speed through the water (REMUS 100)",
                  Statistic("maximum", "U_r"))]
    for name, _, unit, scale in ACTUATORS:
        out += [
            Metric(("actuators", name, "units"), None, "", f"units of {name}", Value(lambda r, u=unit: u)),
            Metric(("actuators", name, "peak_allocated"), f"{name}_peak_allocated", unit,
                   f"peak |allocation| (what the demand needs) of {name} (REMUS 100)",
                   Statistic("peak", f"{name}_alloc", scale=scale)),
            Metric(("actuators", name, "peak_output"), f"{name}_peak_output", unit,
                   f"peak |actuator output| of {name} (REMUS 100)", Statistic("peak", f"{name}_out", scale=scale)),
            Metric(("actuators", name, "limit"), None, unit, f"the magnitude limit of {name}",
                   Value(lambda r, n=name, s=scale: r.parameters[f"{n}_max"] * s)),
            Metric(("actuators", name, "time_saturated_s"), f"{name}_time_saturated_s", "s",
                   f"time the allocation asked beyond the limit of {name} (REMUS 100)",
                   Statistic("total", f"saturated_{name}", scale="h")),
        ]
    return tuple(out)


def _variables():
    """Units and descriptions of the REMUS 100's recorded variables (docs/remus100.md)."""
    out = {"phi": ("rad", "roll angle (REMUS 100; not controlled)"), "p": ("rad/s", "roll rate (REMUS 100)")}
    for n, unit in (("phi", "rad"), ("p", "rad/s")):  # sampled like pitch and its rate (docs/navigation.md §5.7)
        out[f"meas_{n}"] = (unit, f"{n} as the sensors give it (measured when [sensors] is on; the laws do not read it)")
    for a, unit, desc in (("n", "rpm", "shaft speed"), ("delta_s", "rad", "stern-plane angle (> 0: nose down)"),
                          ("delta_r", "rad", "rudder angle (> 0: bow to starboard)")):
        for what, label in (("act", "actuator output (state):"),
                            ("alloc", "what the allocation asks for (the demand inverted at the current speed, "
                                      "unlimited):"),
                            ("cmd", "command within the magnitude limit (what the actuator is driven to):")):
            out[f"{a}_{what}"] = (unit, f"{label} {desc}")
    for f, unit, label in (("X", "N", "surge force"), ("Y", "N", "sway force"), ("Z", "N", "heave force"),
                           ("K", "N m", "roll moment"), ("M", "N m", "pitch moment"), ("N", "N m", "yaw moment")):
        out[f"{f}_act"] = (unit, f"{label} the actuators produce on the plant (fins mode; the ideal forces otherwise)")
    out["U_r"] = ("m/s", "speed through the water")
    return out


class Remus100(PlantType):
    """The REMUS 100 six-DOF plant (docs/remus100.md), ideal forces or its fins and propeller."""

    name = "remus100"
    label = "REMUS 100"
    summary = "the REMUS 100 six-DOF plant"
    keys = Remus100Keys
    initial_keys = Remus100Initial
    metrics = _actuator_metrics()
    variables = _variables()

    def check(self, sections, where):
        vehicle = sections["vehicle"]
        defaults = type(vehicle)()
        changed = [f.name for f in dataclasses.fields(vehicle) if getattr(vehicle, f.name) != getattr(defaults, f.name)]
        if changed:
            where.at(f"vehicle.{changed[0]}").fail(
                "changes the paper's 5-DOF vehicle, which the remus100 plant does not use (it takes "
                "[plant.parameters], and the controller's model from [plant] model_speed and [controller.model])",
                "the defaults of [vehicle] with model = \"remus100\"")
        if sections["actuators"].enabled:
            where.at("actuators.enabled").fail(
                "is true, but the remus100 family has no first-order force actuators (its actuators "
                "are [plant] inputs = \"fins\")", "false with model = \"remus100\"")

    def check_unchosen(self, plant, where):
        if plant.parameters:
            where.at("plant.parameters").fail(f"are REMUS 100 parameters, but model is {plant.model!r}",
                                              "model = \"remus100\"")

    def ocean(self, sections):
        # the REMUS loop always takes the current and reads the sensors where they are on (its hold's flag)
        return False

    def parameters(self, sc):
        values = {f"plant_{k}": v for k, v in sc.plant.remus100_values().items()}
        values.update(checks.entries(sc.plant, "params"))
        return values

    def model_vehicle(self, sc):
        return dict(_model(tuple(sorted(sc.plant.remus100_values().items())), sc.plant.model_speed))

    def describe(self, sc):
        inputs = "its fins and propeller" if sc.plant.inputs == "fins" else "ideal forces"
        return (f"on the REMUS 100 six-DOF plant with {inputs}, the controller's model derived at "
                f"{sc.plant.model_speed:g} m/s (docs/remus100.md)")

    def figures(self, ds, sc):
        """The actuators (docs/remus100.md §5): what the allocation asks, the command within the limit, the
        actuator's output; and the roll angle, which the law does not control."""
        p = dict(zip(sc.layouts.param.names, sc.param_vector()))
        fins = sc.plant.inputs == "fins"
        note = "" if fins else " (ideal forces: what the propeller and fins would need; they are not simulated)"
        panels, limits = [], []
        for name, label, unit, scale in ACTUATORS:
            limit = p[f"{name}_max"] * scale
            shown = [f"{name}_cmd"] + ([f"{name}_act"] if fins else [])
            # the axis fits the command, the output and the limit; an allocation beyond it is named, not drawn
            span = 1.15 * max([limit] + [float(np.nanmax(np.abs(ds[v].values))) * scale for v in shown if v in ds])
            peak = float(np.nanmax(np.abs(ds[f"{name}_alloc"].values))) * scale if f"{name}_alloc" in ds else 0.0
            asked = "allocation" + (f" (up to {peak:.3g} {unit}, off the axis)" if peak > span else "")
            curves = [(f"{name}_alloc", asked, scale, ":"), (f"{name}_cmd", "command (limited)", scale, "-")]
            if fins:
                curves.append((f"{name}_act", "actuator output", scale, "--"))
            panels.append((f"{label} [{unit}]", curves, limit))
            limits.append((-span, span))
        panels.append(("roll phi [deg]", [("phi", "phi", DEGREES, "-")], None))
        limits.append(None)
        return {"actuators": ("REMUS 100 actuators and roll" + note, panels, limits)}

    def parameter_names(self):
        return tuple(_PARAMETERS)

    def parameter_table(self, sc):
        return sc.plant.remus100_values()


@functools.lru_cache(maxsize=32)
def _model(values, model_speed):
    """The paper's 5-DOF parameters derived from the six-DOF model (``derivation.remus100``), cached: every
    run of a campaign asks for the same few."""
    from derivation import remus100  # noqa: PLC0415  (CasADi is imported only for a REMUS 100 scenario)

    return tuple(remus100.paper_model_parameters(dict(values), model_speed).items())


PLANT = Remus100()
