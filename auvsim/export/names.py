"""Name, unit and description of every entry the exported library exchanges (docs/export.md §2).

The units come from where the runtime keeps them: the results' variables (:data:`auvsim.core.results.VARIABLES`)
for states, measurements, commands and exogenous entries, the scenario sections' declared settings for the
parameters they set (degrees become radians where the section converts them), the [vehicle] section for the
paper vehicle's parameters and ``derivation.remus100_parameters`` for the REMUS 100's.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from derivation import remus100_parameters

from ..core import results

#: The converted unit of a setting whose section converts its value (``to_vector``) from degrees.
_CONVERTED = {"deg": "rad", "deg/s": "rad/s"}
_JET_WORDS = {"": "position", "1": "velocity", "2": "acceleration", "3": "jerk"}
_JET_UNITS = {"": "m", "1": "m/s", "2": "m/s^2", "3": "m/s^3"}


class Entry(NamedTuple):
    """One entry of an exported vector."""

    name: str
    unit: str
    description: str


#: The exported controller's command: the law's within the limits of Assumption 1, held between samples.
COMMAND = tuple(Entry(f"tau_{a}", unit, f"{what} commanded, within tau_max_{a} (held between samples)")
                for a, unit, what in (("u", "N", "surge force"), ("q", "N m", "pitch moment"),
                                      ("r", "N m", "yaw moment")))
#: On the REMUS 100 with fins: the actuator commands (the loop's ``*_cmd`` outputs).
FIN_COMMAND = tuple(Entry(n, *results.VARIABLES[n]) for n in ("n_cmd", "delta_s_cmd", "delta_r_cmd"))


def variable(name):
    """A state, measurement, command or exogenous entry by its name in the loop's layouts."""
    if name in results.VARIABLES:
        unit, description = results.VARIABLES[name]
        return Entry(name, unit, description)
    if name[:1] in "xyz" and name[1:3] == "_d":  # the reference's jet: x_d, x_d1, ..., z_d3
        level = name[3:]
        axis = {"x": "north", "y": "east", "z": "down"}[name[0]]
        return Entry(name, _JET_UNITS[level], f"reference {axis} {_JET_WORDS[level]}")
    for suffix, unit, what in (("_dot", "m/s^2", "rate of change"), ("_acc", "m/s^3", "second derivative")):
        if name.startswith("current_") and name.endswith(suffix) and name[:-len(suffix)] in results.VARIABLES:
            return Entry(name, unit, f"{what} of the {results.VARIABLES[name[:-len(suffix)]][1]}")
    raise KeyError(f"no unit is known for {name!r}")


def _section_parameters(sc):
    out = {}
    for section in sc.sections.values():
        for f in dataclasses.fields(section):
            names = f.metadata.get("params") if f.metadata else None
            if not names:
                continue
            units = [u.strip() for u in f.metadata["unit"].split(",")] if f.metadata["unit"] else [""]
            units = units if len(units) == len(names) else units[:1] * len(names)
            for name, unit in zip(names, units):
                if f.metadata["to_vector"] is not None:
                    unit = _CONVERTED.get(unit, unit)
                out[name] = Entry(name, unit or "1", f"{f.metadata['doc'] or f.name} ([{_section_name(sc, section)}] "
                                                     f"{f.name})")
    return out


def _section_name(sc, section):
    return next(name for name, s in sc.sections.items() if s is section)


def _vehicle_parameters(sc):
    """The paper vehicle's parameters (plant_*) and the controller's model of a vehicle (model_*)."""
    out = {}
    for f in dataclasses.fields(sc.vehicle):
        unit, doc = f.metadata.get("unit", ""), f.metadata.get("doc", f.name)
        out[f"model_{f.name}"] = Entry(f"model_{f.name}", unit, f"the controller's model: {doc}")
        if sc.layouts.family == "paper":
            out[f"plant_{f.name}"] = Entry(f"plant_{f.name}", unit, f"the plant: {doc}")
    if sc.layouts.family == "remus100":
        for name, (_, unit, source) in remus100_parameters.PARAMETERS.items():
            out[f"plant_{name}"] = Entry(f"plant_{name}", unit, f"the REMUS 100 plant ({source})")
    return out


def parameters(sc, names):
    """The :class:`Entry` of each parameter in ``names`` (the family's parameter layout's names)."""
    known = {**_vehicle_parameters(sc), **_section_parameters(sc)}
    missing = [n for n in names if n not in known]
    if missing:
        raise KeyError(f"no unit is known for the parameters {missing}")
    return [known[n] for n in names]


#: The filter state each process noise of the navigation filter drives (derivation/layout.py NAV_NOISE): the
#: gyros' noise the attitude, the others their own state (docs/navigation.md §3).
_NOISE_DRIVES = {"q": "theta", "r": "psi", "u": "u", "v": "v", "w": "w", "cn": "c_n", "ce": "c_e"}


def _squared(unit):
    return f"({unit})^2" if "/" in unit else f"{unit}^2"


def _psd(unit):
    """The unit of the PSD of white noise that drives a state of ``unit``'s rate: unit^2 / s."""
    base, _, per = unit.partition("/")
    return f"{base}^2/s^3" if per == "s" else f"{unit}^2/s"


def navigation_parameters(sc, names):
    """The :class:`Entry` of each setting of the navigation filter's kernel (the manifest's navigation ``param``
    layout; auvsim.navigation.noise.parameter_vector builds its values from [sensors] and [navigation])."""
    vehicle = _vehicle_parameters(sc)
    out = []
    for n in names:
        kind, _, rest = n.partition("_")
        if n == "nav_dt":
            e = Entry(n, "s", "the filter's step (every how many loop steps it runs, times h)")
        elif n == "model_aided":
            e = Entry(n, "1", "1: the model-aided process, 0: the kinematic one ([navigation] filter)")
        elif kind == "fuse":
            e = Entry(n, "1", f"1: the {rest} measurements are fused ([navigation])")
        elif kind == "k":
            e = Entry(n, "1/s", f"decay rate of the Gauss-Markov bias {rest} (1 / its time constant)")
        elif kind == "model":
            e = Entry(n, vehicle[n].unit, f"in the model-aided process, {vehicle[n].description}")
        elif kind == "Qc":
            noise = rest[2:]
            state = f"b_{noise[1:]}" if noise.startswith("b") and noise not in _NOISE_DRIVES else \
                _NOISE_DRIVES[noise]
            e = Entry(n, _psd(results._nav_unit(state)), f"power spectral density of the process noise on {state}")
        elif kind == "R":
            e = Entry(n, _squared(results._nav_unit(rest)), f"variance of the measurement of {rest}")
        elif kind == "gate":
            e = Entry(n, "1", f"chi-square gate of the {rest} update (inf: none rejected)")
        elif kind == "P0":
            e = Entry(n, _squared(results._nav_unit(rest)), f"initial variance of {rest}")
        else:
            raise KeyError(f"no unit is known for the navigation setting {n!r}")
        out.append(e)
    return out
