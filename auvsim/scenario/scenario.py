"""A scenario: the typed sections of a TOML file (or dict) and what a run derives from them.

Each TOML section is one frozen dataclass of its own module (:mod:`.run`, :mod:`.plant`,
:mod:`.vehicle`, :mod:`.controller`, :mod:`.reference`, :mod:`.initial`, :mod:`.water`,
:mod:`.sensing`, :mod:`.actuation`), its keys declared with :func:`auvsim.checks.setting` (default,
checker, unit, description, and the layout entries the value sets).  Every key defaults to the
faithful paper scenario (``paper_exact``: the values of the paper's Section 5 as corrected in
docs/model.md §4 and docs/law.md §8), so a file need only say what it changes.  Invalid input raises
:class:`~auvsim.exceptions.ScenarioError` naming the file, the key, what is wrong and what is
allowed.  :class:`Scenario` holds the sections and derives the generated variant it runs, its
parameter vector and initial state in the manifest's layouts, and the exogenous signal at any time.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import checks, manifest
from ..checks import Where
from ..exceptions import ScenarioError
from ..signals import environment, references
from . import reference, run_inputs, tables
from .actuation import Actuators, Limits
from .controller import _LAW, _PAPER_OPTIONS, Controller, _describe, variant_for
from .initial import Initial
from .navigation import Navigation
from .plant import Plant
from .reference import ReferenceSettings
from .run import Events, Integrator, Output, ScenarioInfo
from .sections import SECTIONS, parse
from .sensing import Sensors
from .vehicle import Vehicle
from .water import CurrentSettings, Disturbance


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: one typed section per TOML section, and the built reference.

    Each section is the attribute of its name (``sc.controller.k``, ``sc.reference.type``, ...), in file order
    (:data:`auvsim.scenario.SECTION_NAMES`); :attr:`sections` gives them all by name.  Build one with
    :func:`load_scenario` or :func:`from_dict`, change one with :meth:`updated`.

    Attributes
    ----------
    scenario : ScenarioInfo
        ``[scenario]``: name and description.
    plant : Plant
        ``[plant]``: the plant model, its inputs and its own keys.
    vehicle : Vehicle
        ``[vehicle]``: the parameters of Eq. (4) (docs/model.md §3-4).
    controller : Controller
        ``[controller]``: the law's structure, gains and regulator constants (docs/law.md §8-9).
    reference : ReferenceSettings
        ``[reference]``: the reference trajectory's settings, a subclass chosen by its ``type``.
    initial : Initial
        ``[initial]``: the initial closed-loop state.
    disturbance : Disturbance
        ``[disturbance]``: forces and moments on (u, v, w, q, r).
    current : CurrentSettings
        ``[current]``: the water current in the earth frame, a subclass chosen by its ``type``
        (docs/environment.md §1).
    sensors : Sensors
        ``[sensors]``: what the controller measures, when it is not the true state (docs/environment.md §3).
    navigation : Navigation
        ``[navigation]``: the extended Kalman filter that fuses the ``[sensors]`` samples, when it is on.
    actuators : Actuators
        ``[actuators]``: first-order lag and rate limit per input channel.
    limits : Limits
        ``[limits]``: the input limits of Assumption 1.
    integrator : Integrator
        ``[integrator]``: RK4 step, start and end times, optional sampled control.
    events : Events
        ``[events]``: what ends a run early.
    output : Output
        ``[output]``: what a run records and writes.
    source : str
        The file (or "<dict>") it came from.
    raw : dict
        The input as given, its ``[scenario] base`` merged in (for :meth:`updated` and for the result's
        record).
    trajectory : references.Reference
        The reference trajectory built from ``[reference]``.
    """

    scenario: ScenarioInfo
    plant: Plant
    vehicle: Vehicle
    controller: Controller
    reference: ReferenceSettings
    initial: Initial
    disturbance: Disturbance
    current: CurrentSettings
    sensors: Sensors
    navigation: Navigation
    actuators: Actuators
    limits: Limits
    integrator: Integrator
    events: Events
    output: Output
    source: str = "<dict>"
    raw: dict = dataclasses.field(default_factory=dict)
    trajectory: references.Reference = None

    @property
    def sections(self):
        """Every section by its name (``{"plant": ..., "controller": ..., ...}``)."""
        return {cls.SECTION: getattr(self, cls.SECTION) for cls in SECTIONS}

    @property
    def plant_type(self):
        """The plant the scenario drives (:class:`auvsim.plants.base.PlantType`)."""
        return self.plant.type

    @functools.cached_property
    def run_inputs(self):
        """Everything the compiled loop needs of a run of this scenario, in the manifest's layouts
        (:class:`~auvsim.scenario.run_inputs.RunInputs`), built once."""
        return run_inputs.build(self)

    @property
    def name(self):
        """``[scenario] name``: the name the outputs show."""
        return self.scenario.name

    @property
    def description(self):
        """``[scenario] description``: one line on what the scenario is."""
        return self.scenario.description

    # -- derived run-time inputs ------------------------------------------
    @property
    def law_options(self):
        """The structural options of the generated loop (``derivation.controller.LawOptions`` fields):
        the controller's, the plant and its inputs ([plant]), and "ocean" where the paper's vehicle has a
        current, sensors or actuators (the REMUS 100 takes the current always: "still")."""
        ocean = self.plant_type.ocean(self.sections)
        return dict(self.controller.law_options(), environment="ocean" if ocean else "still", plant=self.plant.model,
                    inputs=self.plant.inputs)

    @property
    def variant(self):
        """Name of the generated variant this scenario runs."""
        return variant_for(self.law_options)

    @property
    def layouts(self):
        """The vector layouts of the variant's family (:class:`auvsim.manifest.FamilyLayouts`)."""
        return manifest.family_layouts(self.plant.model)

    def departures(self):
        """How this scenario departs from the paper's own law and setting (docs/default_scenario.md §3).

        Structural options that differ from the paper's (the first allowed
        value of each ``_PAPER_OPTIONS`` option), and the run-time remedies
        that are on.
        """
        options = self.law_options
        out = [f"{k}={options[k]}" for k in _PAPER_OPTIONS if options[k] != _LAW[k][0]]
        c = self.controller
        if any(math.isfinite(b) for b in c.estimate_bounds):
            out.append(f"estimate_bounds={list(c.estimate_bounds)}")
        if self.reference.initial_blend_time > 0:
            out.append(f"initial_blend_time={self.reference.initial_blend_time:g} s")
        if any(math.isfinite(b) for b in self.limits.tau_max):
            out.append(f"tau_max={list(self.limits.tau_max)}")
        return out

    def law_description(self):
        """One line naming the generated law a scenario runs and how it departs from the paper's (a baseline:
        which baseline, and the paper's law's options it ignores)."""
        o = self.law_options
        baseline = o["family"] != "paper"
        if baseline:
            law = _FAMILY_NAMES[o["family"]]
        else:
            law = (f"Eq. {23 if o['virtual_rates'] == 'eq23' else 47}, {o['cross_terms']} cross terms, "
                   f"{o['regulator']} regulator")
        plant = self.plant_type.describe(self)
        if plant:
            law += f"; {plant}"
        if o["environment"] == "ocean":
            water = [w for w, on in (("current", self.current.type != "none"), ("sensors", self.sensors.enabled),
                                                     ("navigation filter", self.navigation.enabled),
                                     ("actuators", self.actuators.enabled)) if on]
            law += f"; ocean loop: {', '.join(water)} (docs/environment.md)"
        if baseline:
            ignored = self.controller.paper_law_options()
            if ignored:
                law += f"; the paper's law's options {', '.join(f'{k}={v}' for k, v in ignored.items())} do not apply"
            return f"law {self.variant} ({law}): a baseline, not the paper's law (docs/baselines.md)"
        departures = self.departures()
        if not departures:
            return f"law {self.variant} ({law}): the paper's own law, no departures"
        return (f"law {self.variant} ({law}), NOT the paper's own law: departures {', '.join(departures)} "
                "(docs/default_scenario.md)")

    @property
    def model_vehicle(self):
        """The controller's model of the vehicle, with [controller.model] applied: [vehicle] (the paper's
        plant), or the paper's 5-DOF parameters derived from the REMUS 100 at [plant] model_speed
        (``derivation.remus100.paper_model_parameters``, docs/remus100.md §6): the plant's
        :meth:`~auvsim.plants.base.PlantType.model_vehicle`."""
        return {**self.plant_type.model_vehicle(self), **(self.controller.model or {})}

    def param_vector(self):
        """The parameter vector in the order of the manifest's parameter layout of the variant's family
        (a new array; the scenario is immutable, so it is assembled once)."""
        return self._param_vector.copy()

    @functools.cached_property
    def _param_vector(self):
        values = self.plant_type.parameters(self)  # the plant's own (and [plant] keys that set parameters)
        values.update({f"model_{k}": v for k, v in self.model_vehicle.items()})
        for name, section in self.sections.items():  # every other key declared with setting(params=...)
            if name != "plant":
                values.update(checks.entries(section, "params"))
        return _in_layout_order(values, self.layouts.param, "parameter")

    def initial_state(self):
        """The initial state in the order of the manifest's state layout of the variant's family; a baseline's
        reference models at rest at the initial attitude, the depth command's filter at the initial depth
        (docs/baselines.md §3)."""
        values = checks.entries(self.initial, "states")
        values.update(psi_ref=values["psi"], theta_ref=values["theta"], psi_ref_rate=0.0, psi_ref_acc=0.0,
                      theta_ref_rate=0.0, theta_ref_acc=0.0, depth_cmd_filtered=values["z"], int_depth=0.0)
        return _in_layout_order(values, self.layouts.state, "state")

    def exo(self, t):
        """The exogenous signal at times ``t``: (len(t), the family's exo layout's length).

        The jet, the current, the disturbances and the sensor errors, with the
        random processes (Gauss-Markov currents, forces, sensor noise) at their
        mean, and NaN sensor errors where a sensor is lost (``[sensors]
        <group>_outages``); a run draws their realisation
        (:class:`auvsim.core.exogenous.ExoRows`).

        Parameters
        ----------
        t : float or array_like
            Times [s].

        Returns
        -------
        numpy.ndarray
            One row per time, in the order of ``self.layouts.exo.names``.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        exo = self.layouts.exo
        out = np.empty((t.size, len(exo)))
        out[:, exo.slice("jet")] = self.trajectory.jet(t)  # contiguous, then one strided copy
        return self._environment.fill_deterministic(out, t, out[:, exo.slice("jet")])

    @functools.cached_property
    def _environment(self):
        """The water at arbitrary times (random processes at their mean; a run uses auvsim.core.exogenous)."""
        return environment.Environment(self, self.integrator.h / 2)

    def updated(self, changes):
        """A new scenario with ``changes`` ({section: {key: value}}) merged in, re-validated.

        Tables merge key by key at every depth (``{"controller": {"model":
        {"m11": 230}}}`` keeps the other model keys); other values replace.
        A ``[reference]`` or ``[current]`` given another ``type`` merges too:
        the keys set before stay (``paper_remedied``'s ``initial_blend_time``
        of 60 s), and one that only the old type takes is refused.

        Parameters
        ----------
        changes : dict
            ``{section: {key: value}}``, as a scenario file's tables (docs/scenario_reference.rst).

        Returns
        -------
        Scenario
            The changed scenario; this one is unchanged (scenarios are frozen).

        Raises
        ------
        ScenarioError
            When the changed scenario is invalid: the key, what is wrong and what is allowed.
        """
        if not isinstance(changes, dict):
            raise ScenarioError(self.source, "", f"changes must be a table of sections, got {changes!r}")
        try:
            return from_dict(tables.merged(self.raw, changes, Where(self.source, "")), source=self.source)
        except RecursionError:  # tables nested thousands deep (a scenario needs four levels)
            raise ScenarioError(self.source, "", "the changes nest tables too deeply", "a few levels") from None


#: The baselines as the law description names them (docs/baselines.md).
_FAMILY_NAMES = {
    "los_pid": "LOS guidance, along-track speed law, PI surge and PID pitch and heading autopilots",
    "ilos_pid": "integral LOS guidance, along-track speed law, PI surge and PID pitch and heading autopilots",
    "alos_smc": "adaptive LOS guidance, along-track speed law, PI surge and integral sliding-mode pitch and heading "
                "autopilots",
    "pvs_autopilots": "LOS heading guidance, PythonVehicleSimulator's REMUS 100 depth and heading autopilots on the "
                      "fins",
}


def _in_layout_order(values, vector_layout, what):
    missing = [n for n in vector_layout.names if n not in values]
    if missing:
        raise RuntimeError(f"the scenario sets no {what} {missing}: a section lacks a setting for it")
    return np.array([values[n] for n in vector_layout.names], dtype=float)


def from_dict(raw, source="<dict>", folder=None):
    """Validate a scenario given as a dict (the parsed TOML).

    ``folder`` is where a relative ``[scenario] base`` path is looked up
    (default: the working directory).

    Parameters
    ----------
    raw : dict
        The tables of a scenario file: section name -> {key: value} (:data:`SECTION_NAMES`); a key it does not
        give takes its default (``paper_exact``'s value), or its base's value where ``[scenario] base`` names
        one (a built-in name or a TOML path, merged under ``raw`` recursively).
    source : str
        Where the table came from, as the error messages and :attr:`Scenario.source` name it.
    folder : str or Path, optional
        The folder a relative ``[scenario] base`` path is taken from (default: the working directory).

    Returns
    -------
    Scenario
        The validated scenario, its reference trajectory built; its ``raw`` is ``raw`` with the base merged in.

    Raises
    ------
    ScenarioError
        Naming ``source``, the key, what is wrong and what is allowed: an unknown section or key, an invalid
        value, a base that cannot be read or a cycle of bases, or options for which no variant is generated.
    """
    top = Where(source, "")
    if not isinstance(raw, dict):
        top.fail(f"expected a table of sections, got {type(raw).__name__}")
    raw = tables.resolve_base(raw, source, Path(folder) if folder is not None else Path.cwd())
    sc = Scenario(**parse(raw, top), source=source, raw=copy.deepcopy(raw))
    if sc.controller.family == "pvs_autopilots":
        _check_pvs_autopilots(sc, top)
    if sc.variant is None and sc.controller.family != "paper" and sc.plant.model == "remus100":
        top.at("plant").at("inputs").fail(
            f"is {sc.plant.inputs!r}, but a baseline family ({sc.controller.family}) flies the REMUS 100 through its "
            "fins only (docs/baselines.md)", '"fins"')
    if sc.variant is None:
        generated = "; ".join(f"{n} ({_describe(v['options'])})" for n, v in manifest.load()["variants"].items())
        top.at("controller").fail(f"no generated variant has {_describe(sc.law_options)}", generated)
    return dataclasses.replace(sc, trajectory=reference.build_trajectory(sc, top.at("reference")))


def _check_pvs_autopilots(sc, top):
    """PythonVehicleSimulator's autopilots command the REMUS 100's fins, continuously (docs/baselines.md §2.5)."""
    if (sc.plant.model, sc.plant.inputs) != ("remus100", "fins"):
        top.at("controller").at("family").fail(
            f"is 'pvs_autopilots', which commands the REMUS 100's fins, but the plant is {sc.plant.model!r} with "
            f"inputs {sc.plant.inputs!r} (docs/baselines.md §2.5)",
            f"a family of the plant ({', '.join(f for f in _LAW['family'] if f != 'pvs_autopilots')}), or [plant] "
            'model = "remus100", inputs = "fins"')
    if sc.integrator.sample_period is not None:
        top.at("integrator").at("sample_period").fail(
            f"is {sc.integrator.sample_period:g} s, but family 'pvs_autopilots' commands the fins continuously "
            "(no zero-order hold of fin commands; docs/baselines.md §2.5)", "no sample_period")


def defaults():
    """The scenario every file starts from (``paper_exact``'s values)."""
    return from_dict({}, source="<defaults>")


def load_scenario(name_or_path="paper_remedied"):
    """Load a built-in scenario by name (e.g. ``"paper_remedied"``) or a TOML file by path.

    A file may name a ``[scenario] base`` (a built-in or another file) whose
    values it changes.

    Parameters
    ----------
    name_or_path : str or Path or Scenario
        A built-in name (:func:`auvsim.scenario.builtin_names`; a bare name is looked up among the built-ins
        first, so that a file of that name in the working directory never hides one), or the path of a TOML
        file (relative: to the working directory; its relative ``base`` paths: to its folder).  A
        :class:`Scenario` is returned as it is.  Default: ``"paper_remedied"``.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        When no file or built-in has that name, the file cannot be read or is not valid TOML, or the scenario
        is invalid (as for :func:`from_dict`).
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    raw, source, folder = tables.read_table(name_or_path)
    return from_dict(raw, source=source, folder=folder)
