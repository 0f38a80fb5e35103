"""The paper's vehicle: the diagonal 5-DOF model of Eq. (3)-(4) with the parameters of [vehicle].

Its parameters are the [vehicle] section's (docs/model.md §3-4), which is also the controller's
model of it (changed by [controller.model]).  It has generalised forces only, and it takes a
current, sensors and first-order actuators in the ocean variant of its loop.
"""

from __future__ import annotations

import dataclasses

from .base import PlantType


class PaperVehicle(PlantType):
    """The 5-DOF vehicle of Eq. (3)-(4) (docs/model.md)."""

    name = "paper"
    label = "the paper's vehicle"
    summary = "the 5-DOF vehicle of Eq. (3)-(4), [vehicle]"

    def check(self, sections, where):
        plant = sections["plant"]
        if plant.inputs != "forces":
            where.at("plant.inputs").fail(f"is {plant.inputs!r}, but the paper's vehicle has generalised forces only",
                                          "forces (or model = \"remus100\")")

    def parameters(self, sc):
        return {f"plant_{k}": v for k, v in dataclasses.asdict(sc.vehicle).items()}


PLANT = PaperVehicle()
