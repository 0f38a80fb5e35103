"""Scenarios: TOML files (or dicts) validated into typed, frozen sections (docs/default_scenario.md).

:func:`load_scenario` reads a built-in name or a file, :func:`from_dict` validates a table, and a
:class:`Scenario` holds the sections (one module each: :mod:`.run`, :mod:`.plant`, :mod:`.vehicle`,
:mod:`.controller`, :mod:`.reference`, :mod:`.initial`, :mod:`.water`, :mod:`.sensing`,
:mod:`.actuation`; every section class in file order is :data:`SECTIONS`).  Built-in scenarios are
the TOML files of ``builtin/``.  The package imports the plants and the signals, never the core above it.
"""

from .actuation import Actuators, Limits
from .controller import Controller, variant_for
from .initial import Initial
from .navigation import Navigation
from .plant import Plant
from .reference import REFERENCE_TYPES, ReferenceSettings
from .run import MAX_STEPS, Events, Integrator, Output, ScenarioInfo
from .scenario import Scenario, defaults, from_dict, load_scenario
from .sections import SECTION_NAMES, SECTIONS
from .sensing import Sensors
from .tables import builtin_names, merged, read_table, resolve_base
from .vehicle import Vehicle
from .water import CURRENT_TYPES, CurrentSettings, Disturbance

__all__ = ["CURRENT_TYPES", "MAX_STEPS", "REFERENCE_TYPES", "SECTIONS", "SECTION_NAMES", "Actuators", "Controller",
           "CurrentSettings", "Disturbance", "Events", "Initial", "Integrator", "Limits", "Navigation", "Output",
           "Plant", "ReferenceSettings", "Scenario", "ScenarioInfo", "Sensors", "Vehicle", "builtin_names", "defaults",
           "from_dict", "load_scenario", "merged", "read_table", "resolve_base", "variant_for"]
