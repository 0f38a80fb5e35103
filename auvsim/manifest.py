"""The layout and vocabulary of the generated code, read from the installed ``manifest.json``.

The manifest is written by ``derivation.codegen`` next to the C it describes
and installed with the extension, so the runtime never guesses an order or an
allowed option value: the vector layouts (names and named slices), the
allowed values of the law options and the generated variants all come from
it.

Each variant belongs to a family (``LawOptions.plant``: "paper", "remus100"),
and each family has its own layouts (:func:`family_layouts`,
:func:`variant_layouts`); the module-level ``STATE``, ``OUTPUT``, ... are
those of the paper's family.

Working from a clone: the source folder ``auvsim/`` has no ``_generated/``
(it is made by ``pip install``).  There the manifest is read from the
repository's ``generated/manifest.json`` instead, and the runtime falls back
to in-process CasADi evaluation (with a warning) because the compiled
extension is absent.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

from derivation.layout import VectorLayout

from .exceptions import AuvsimError

#: Index of each generated function kind in the C registry (auvsim/core/_core.c).
KIND_INDEX = {"rhs": 0, "step": 1, "control": 2, "outputs": 3, "step_record": 4, "aux": 5}

_SOURCE_TREE = Path(__file__).resolve().parent.parent / "generated"


def read(name):
    """The JSON file ``name`` that the generator wrote beside the C (``manifest.json``,
    ``sensitivity_manifest.json``): the installed copy, or a clone's ``generated/``."""
    installed = resources.files("auvsim").joinpath("_generated", name)
    if installed.is_file():
        return json.loads(installed.read_text())
    if (_SOURCE_TREE / name).is_file():
        return json.loads((_SOURCE_TREE / name).read_text())
    raise AuvsimError(
        f"auvsim's generated {name} is missing (looked for {installed} and {_SOURCE_TREE / name}). "
        "Install the package (`pip install .` in the repository) and run it from outside the source folder, "
        "or regenerate with `python -m derivation.codegen`.")


@lru_cache(maxsize=1)
def load():
    """Return the manifest as a dict."""
    return read("manifest.json")


def from_source_tree():
    """True when the manifest was not installed with the package (a clone's source folder)."""
    return not resources.files("auvsim").joinpath("_generated", "manifest.json").is_file()


def layout(name):
    """The :class:`~derivation.layout.VectorLayout` named ``name`` ("state", "exo", ...)."""
    return _layouts()[name]


@lru_cache(maxsize=1)
def _layouts():
    return {name: VectorLayout.from_manifest(entry) for name, entry in load()["layouts"].items()}


@dataclass(frozen=True)
class FamilyLayouts:
    """The vector layouts of one variant family (attributes as the manifest names them)."""

    family: str
    state: VectorLayout
    exo: VectorLayout
    jet: VectorLayout
    param: VectorLayout
    hold: VectorLayout
    step_aux: VectorLayout
    control: VectorLayout
    output: VectorLayout
    loop: VectorLayout


def families():
    """Names of the variant families (the paper's first)."""
    return tuple(load()["families"])


@lru_cache(maxsize=None)
def family_layouts(family):
    """The :class:`FamilyLayouts` of a family ("paper", "remus100")."""
    entries = load()["families"]
    if family not in entries:
        raise KeyError(f"no variant family {family!r}; families: {', '.join(entries)}")
    return FamilyLayouts(family, **{name: VectorLayout.from_manifest(entry)
                                    for name, entry in entries[family]["layouts"].items()})


def family_of(variant):
    """The family of a generated variant."""
    return load()["variants"][variant]["family"]


def variant_layouts(variant):
    """The :class:`FamilyLayouts` of a generated variant's family."""
    return family_layouts(family_of(variant))


def navigation_layouts(family):
    """The vectors of the navigation filter in the loop of ``family`` (``"filter"``, ``"record"``, ``"param"``:
    derivation/layout.py ``navigation_layouts``), or None where the family has none."""
    entry = load().get("navigation", {}).get(family)
    if entry is None:
        return None
    return {name: VectorLayout.from_manifest(v) for name, v in entry["layouts"].items()}


def navigation_filter_number(family):
    """The loop setting ``navigation_filter`` of ``family``'s filter: its position among the generated
    filters + 1 (the C loop's ``NAVIGATION_FILTERS``; 0 means off)."""
    return tuple(load()["navigation"]).index(family) + 1


def law_option_values():
    """Allowed values of every structural law option (the first is the default)."""
    return {name: tuple(values) for name, values in load()["law_options"].items()}


def params_read(variant):
    """The parameters a generated variant's closed loop reads (its right-hand side or its control output
    depends on them; ``derivation/codegen.py``): what ``auvsim tune`` may tune for it."""
    return tuple(load()["variants"][variant]["params_read"])


def variant_names():
    return tuple(load()["variants"])


def variant_index(name):
    names = variant_names()
    if name not in names:
        raise KeyError(f"no generated variant {name!r}; generated: {names}")
    return names.index(name)


#: The paper family's layouts.
PAPER = family_layouts("paper")
STATE = layout("state")
EXO = layout("exo")
JET = layout("jet")
PARAM = layout("param")
HOLD = layout("hold")
CONTROL = layout("control")
STEP_AUX = layout("step_aux")
OUTPUT = layout("output")
LOOP = layout("loop")
#: Names of the closed-loop state vector of the paper's family, in order (position, attitude, velocities,
#: regulator states S, estimates, command filters, ...): the order of the ``state`` :func:`auvsim.evaluate`
#: takes and of a result's state variables.  A scenario's own family: ``sc.layouts.state.names``.
STATE_NAMES = STATE.names
EXO_NAMES = EXO.names
#: Names of the parameter vector of the paper's family, in order (the plant's and the controller's model of
#: the vehicle, the gains, the limits, ...): the order of :meth:`auvsim.Scenario.param_vector`.  A scenario's
#: own family: ``sc.layouts.param.names``.
PARAM_NAMES = PARAM.names
#: Names of the outputs of the paper's family, in order (commanded and applied inputs, errors, virtual
#: controls, ``decoupling_det``, V5, E, ...): the keys :func:`auvsim.evaluate` returns them by, and recorded
#: variables of a result.  A scenario's own family: ``sc.layouts.output.names``.
OUTPUT_NAMES = OUTPUT.names
CONTROL_NAMES = CONTROL.names
HOLD_NAMES = HOLD.names
