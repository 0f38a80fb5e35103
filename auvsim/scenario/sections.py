"""Every section of a scenario file, in file order, and how a table of sections is parsed and cross-checked."""

from __future__ import annotations

from .. import checks, plants
from . import reference, water
from .actuation import Actuators, Limits
from .controller import Controller
from .initial import Initial
from .navigation import Navigation
from .plant import Plant
from .reference import ReferenceSettings
from .run import Events, Integrator, Output, ScenarioInfo
from .sensing import Sensors
from .vehicle import Vehicle
from .water import CurrentSettings, Disturbance

#: Every section class in file order; [reference] and [current] are parsed by their ``type``.
SECTIONS = (ScenarioInfo, Plant, Vehicle, Controller, ReferenceSettings, Initial, Disturbance, CurrentSettings, Sensors,
            Navigation, Actuators, Limits, Integrator, Events, Output)
#: The section names of a scenario file (``[scenario]``, ``[plant]``, ...), in file order: the ``SECTION`` of each
#: class of :data:`SECTIONS`; any other top-level table is refused.
SECTION_NAMES = tuple(cls.SECTION for cls in SECTIONS)
#: Sections whose ``type`` key chooses their settings class: base class -> {type: its class}; the base's own
#: fields are the keys every type shares, and its ``type`` default the type of an absent key (docs/
#: scenario_reference.rst is generated from this table).
TYPES = {ReferenceSettings: reference.REFERENCE_TYPES, CurrentSettings: water.CURRENT_TYPES}


def parse(raw, top):
    """Every section of ``raw`` (the tables of a scenario file, its base merged in), validated, then the checks
    across sections: the sensors' rates against the step, and the plant's own (:meth:`PlantType.check`)."""
    unknown = sorted(set(raw) - set(SECTION_NAMES))
    if unknown:
        top.at(unknown[0]).fail("unknown section", ", ".join(SECTION_NAMES))
    out = {}
    for cls in SECTIONS:
        given, where = raw.get(cls.SECTION, {}), top.at(cls.SECTION)
        out[cls.SECTION] = (checks.parse_tagged(given, where, cls, TYPES[cls], cls.type) if cls in TYPES
                            else checks.parse_section(cls, given, where))
    out["sensors"].check(top.at("sensors"), h=out["integrator"].h, t_start=out["integrator"].t_start)
    out["navigation"].check_sections(top.at("navigation"), out)
    if hasattr(out["current"], "check_horizon"):
        out["current"].check_horizon(out["integrator"].t_start, out["integrator"].t_final, top.at("current"))
    chosen = out["plant"].type
    chosen.check(out, top)
    for plant in plants.all_types():
        if plant is not chosen:
            plant.check_unchosen(out["plant"], top)
    return out
