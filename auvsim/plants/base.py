"""What a plant contributes to auvsim: the interface that the paper's vehicle and the REMUS 100 implement.

A plant is the vehicle the law drives.  Its mathematics lives in ``derivation/`` (a variant family
of the generated code, with its own layouts: ``derivation/layout.py`` ``FAMILY_LAYOUTS``); what the
runtime needs to know of it is one :class:`PlantType`, registered in :mod:`auvsim.plants`:

- its name, the ``[plant] model`` value and the variant family of its generated code;
- its ``[plant]`` keys and its ``[initial]`` keys (frozen dataclasses of :func:`auvsim.checks.setting`
  fields), which the scenario's sections are composed of;
- the checks of a scenario on it, and whether its loop needs the ocean variant;
- its entries of the parameter vector and the controller's model of it (the paper's 5-DOF model);
- the line that describes it in the law's description;
- its metrics (each declared once, :class:`auvsim.core.metrics.Metric`), the units of its recorded
  variables and its figures (panels that :mod:`auvsim.outputs.plots` draws);
- the table behind ``[plant.parameters]`` (what a campaign may vary).

docs/extending.md §1 lists the files a new plant touches.
"""

from __future__ import annotations

import dataclasses


class PlantType:
    """A plant: the defaults of every hook are those of a plant that adds nothing.

    Attributes
    ----------
    name : str
        The ``[plant] model`` value and the variant family (``LawOptions.plant``).
    label : str
        Its name in messages ("REMUS 100").
    summary : str
        One line for the documentation of ``[plant] model``.
    keys : type or None
        A frozen dataclass of this plant's ``[plant]`` keys.
    initial_keys : type or None
        A frozen dataclass of the ``[initial]`` keys of its own states.
    metrics : tuple
        Its metrics (:class:`auvsim.core.metrics.Metric`), after the common ones.
    variables : dict
        Units and descriptions of its recorded variables: name -> (units, description).
    """

    name = ""
    label = ""
    summary = ""
    keys = None
    initial_keys = None
    metrics = ()
    variables = {}

    def check(self, sections, where):
        """Raise through ``where`` (the scenario's top :class:`~auvsim.checks.Where`) where the parsed
        ``sections`` (section name -> section) ask for something this plant does not have."""

    def check_unchosen(self, plant, where):
        """Raise through ``where`` where the [plant] section ``plant``, which chooses another plant, sets keys
        that only this plant uses."""

    def ocean(self, sections):
        """True when the loop needs the ocean variant (a current, sensors or actuators)."""
        return sections["current"].type != "none" or sections["sensors"].enabled or sections["actuators"].enabled

    def parameters(self, sc):
        """Its entries of the parameter vector (name -> value): the ``plant_*`` group and its own."""
        raise NotImplementedError

    def model_vehicle(self, sc):
        """The controller's 5-DOF model of it (``[vehicle]`` key -> value), before ``[controller.model]``."""
        return dataclasses.asdict(sc.vehicle)

    def describe(self, sc):
        """What the law's description says of the plant ('' for the paper's vehicle)."""
        return ""

    def figures(self, ds, sc):
        """Its figures beyond the common ones: name -> (title, panels, y limits or None per panel), drawn by
        :func:`auvsim.outputs.plots.series`."""
        return {}

    def parameter_names(self):
        """The names ``[plant.parameters]`` takes (none: it takes no such table)."""
        return ()

    def parameter_table(self, sc):
        """The parameters ``[plant.parameters]`` may change, with their values in ``sc`` (name -> value)."""
        return {}
