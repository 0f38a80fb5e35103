"""The layout of the generated code, read from the installed ``manifest.json``.

The manifest is written by ``derivation.codegen`` next to the C it describes
and installed with the extension, so the runtime never guesses an order.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

#: Index of each generated function kind in the C registry (auvsim/_core.c).
KIND_INDEX = {"rhs": 0, "step": 1, "control": 2, "outputs": 3, "step_record": 4}


@lru_cache(maxsize=1)
def load():
    """Return the manifest as a dict."""
    text = resources.files("auvsim").joinpath("_generated", "manifest.json").read_text()
    return json.loads(text)


def variant_names():
    return tuple(load()["variants"])


def variant_index(name):
    names = variant_names()
    if name not in names:
        raise KeyError(f"no generated variant {name!r}; generated: {names}")
    return names.index(name)


STATE_NAMES = tuple(load()["state_names"])
EXO_NAMES = tuple(load()["exo_names"])
PARAM_NAMES = tuple(load()["param_names"])
OUTPUT_NAMES = tuple(load()["output_names"])
CONTROL_NAMES = tuple(load()["control_names"])
HOLD_NAMES = tuple(load()["hold_names"])
