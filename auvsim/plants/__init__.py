"""The plants the law can drive, each one :class:`~auvsim.plants.base.PlantType` (the seam a new plant
plugs into: docs/extending.md §1).

``paper`` (the paper's 5-DOF vehicle, :mod:`.paper`) and ``remus100`` (the REMUS 100 six-DOF plant,
:mod:`.remus100`).  ``[plant] model`` names one; its name is also the variant family of its generated
code (``derivation/layout.py`` ``FAMILY_LAYOUTS``).  This package imports nothing of auvsim above the
foundation (checks, manifest, metric_spec).
"""

from __future__ import annotations

from . import paper, remus100
from .base import PlantType

#: Every plant by its [plant] model name, the paper's first (the default).
PLANTS = {plant.name: plant for plant in (paper.PLANT, remus100.PLANT)}


def get(name):
    """The plant of a [plant] model name."""
    try:
        return PLANTS[name]
    except KeyError:
        raise KeyError(f"no plant {name!r}; plants: {', '.join(PLANTS)}") from None


def all_types():
    """Every plant, the paper's first."""
    return tuple(PLANTS.values())


__all__ = ["PLANTS", "PlantType", "all_types", "get"]
