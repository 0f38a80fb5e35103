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
