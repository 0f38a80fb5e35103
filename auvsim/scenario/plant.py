"""[plant]: the vehicle the law drives, and its own keys (docs/remus100.md for the REMUS 100).

``model`` names a plant of :mod:`auvsim.plants` (the paper's 5-DOF vehicle or the REMUS 100) and
``inputs`` its inputs; the section's other keys are the plants' own (:attr:`PlantType.keys`), so
that a new plant brings its keys with it (docs/extending.md §1).  A plant checks its keys when the
scenario is assembled (:meth:`PlantType.check`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from .. import checks, manifest, plants
from ..checks import setting

_LAW = manifest.law_option_values()


@dataclass(frozen=True)
class PlantChoice:
    """The [plant] keys every plant has."""

    model: str = setting(_LAW["plant"][0], checks.choice(_LAW["plant"]), "",
                         " | ".join(f"{p.name}: {p.summary}" for p in plants.all_types()))
    inputs: str = setting(_LAW["inputs"][0], checks.choice(_LAW["inputs"]), "",
                          "forces: ideal generalised forces | fins: propeller, stern planes and rudder (remus100)")


_KEYS = tuple(p.keys for p in plants.all_types() if p.keys is not None)


@dataclass(frozen=True)
class Plant(*reversed(_KEYS), PlantChoice):
    """[plant]: the plant (``model``), its inputs, and every plant's own keys (each used by its plant)."""

    SECTION: ClassVar[str] = "plant"

    @property
    def type(self):
        """The :class:`~auvsim.plants.base.PlantType` this section chooses."""
        return plants.get(self.model)
