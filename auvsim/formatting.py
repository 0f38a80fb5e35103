"""Text for reports: Markdown table cells and strict JSON (one helper each, for every report)."""

from __future__ import annotations

import json
import math

import numpy as np


def markdown_cell(text):
    """A Markdown table cell: a literal ``|`` would split the cell, a newline would end the row."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def json_clean(obj):
    """``obj`` with non-finite floats as None and NumPy scalars and arrays as Python values."""
    if isinstance(obj, np.ndarray):
        return json_clean(obj.tolist())
    if isinstance(obj, np.generic):
        return json_clean(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {str(k): json_clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_clean(v) for v in obj]
    return obj


def to_json(obj, indent=2):
    """Strict JSON text (NaN and inf written as null), ending with a newline."""
    return json.dumps(json_clean(obj), indent=indent, allow_nan=False) + "\n"


def toml_ready(obj):
    """A scenario or campaign table as ``tomli_w`` writes it.

    Tuples become lists, NumPy scalars Python values, and keys whose value
    is None are left out (TOML has no null); non-finite floats are kept
    (TOML writes ``inf`` and ``nan``).

    Parameters
    ----------
    obj : dict, list, tuple or scalar
        The table (e.g. a result's ``scenario_json``, a run of a campaign's
        design, a tuned scenario).

    Returns
    -------
    dict, list or scalar
    """
    if isinstance(obj, dict):
        return {k: toml_ready(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [toml_ready(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def duration(seconds):
    """A length of time in the unit that reads best: "14 s", "3.9 min", "2.1 h" (a campaign of 14 s was
    "0.231 min")."""
    seconds = float(seconds)
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"
