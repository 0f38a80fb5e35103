"""Scenario files as tables: built-in names and paths read as TOML, ``[scenario] base`` merged in, changes merged.

Nothing here knows what the sections mean (:mod:`.sections` does): a table is what ``tomllib`` reads.
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path

from .. import checks
from ..checks import Where
from ..exceptions import ScenarioError
from .sections import SECTION_NAMES

#: The deepest nesting of tables in a scenario (a scenario needs three: [plant.parameters], [controller.model]).
MAX_TABLE_DEPTH = 16


def check_depth(table, where):
    """Refuse tables nested more than :data:`MAX_TABLE_DEPTH` deep (a dict 5000 levels deep exhausted the
    recursion of the merge, or not, depending on the interpreter's limit); iterative, so that it cannot."""
    level = [table]
    for depth in range(MAX_TABLE_DEPTH + 1):
        level = [v for t in level for v in t.values() if isinstance(v, dict)]
        if not level:
            return
    where.fail(f"tables nested more than {MAX_TABLE_DEPTH} deep", "a few levels ([section] and [section.table])")


def merged(base, changes, where):
    if where.key == "":
        check_depth(changes, where)
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if not isinstance(key, str):
            where.fail(f"the key {key!r} ({type(key).__name__}) is not a string", "keys that are names")
        if isinstance(value, dict):
            current = out.get(key, {})
            if not isinstance(current, dict):
                current = {}
            out[key] = merged(current, value, where.at(key))
        else:
            if where.key == "" and key in SECTION_NAMES:
                where.at(key).fail(f"expected a table [{key}], got {type(value).__name__} {value!r}")
            out[key] = copy.deepcopy(value)
    return out


#: The most bases a chain of scenario files may have (file -> its base -> its base ...).
MAX_BASE_DEPTH = 32


def resolve_base(raw, source, folder, seen=()):
    """``raw`` with its ``[scenario] base`` (recursively) merged under it; ``base`` removed."""
    info = raw.get("scenario", {})
    base = info.get("base") if isinstance(info, dict) else None
    if base is None:
        return raw
    where = Where(source, "scenario.base")
    checks.STRING(base, where)
    if len(seen) >= MAX_BASE_DEPTH:
        where.fail(f"{base!r} would be base number {len(seen) + 1} of a chain ({seen[0]} -> ... -> {source})",
                   f"at most {MAX_BASE_DEPTH} bases in a chain")
    try:
        base_raw, base_source, base_folder = read_table(base, folder, where)
    except ScenarioError as exc:
        if exc.source == source:  # named already
            raise
        where.fail(f"{base!r}: {exc}")
    if base_source in seen or base_source == source:
        where.fail(f"{base!r} is part of a cycle of bases ({' -> '.join((*seen, source, base_source))})")
    resolved = resolve_base(base_raw, base_source, base_folder, (*seen, source))
    own = copy.deepcopy(raw)
    own["scenario"] = {k: v for k, v in own["scenario"].items() if k != "base"}
    return merged(resolved, own, Where(source, ""))


def builtin_names():
    """Names of the built-in scenarios."""
    folder = resources.files("auvsim.scenario").joinpath("builtin")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def _is_builtin_name(name):
    """A bare name (no folder, no suffix) that names a built-in scenario.

    Checked before the file system, so that a folder or file of the same name
    in the working directory never hides a built-in.
    """
    return name in builtin_names() and Path(name).name == name and not name.endswith(".toml")


def read_table(name, folder=None, where=None):
    """The parsed TOML of a built-in name or a file path; returns (raw, source, folder of the file).

    A relative path is taken relative to ``folder`` (default: the working directory).
    """
    name = str(name)
    if _is_builtin_name(name):
        source = f"<built-in {name}>"
        text = resources.files("auvsim.scenario").joinpath("builtin", f"{name}.toml").read_text()
        base_folder = None
    else:
        path = Path(name)
        if folder is not None and not path.is_absolute():
            path = Path(folder) / path
        if not path.is_file():
            problem = "is a folder, not a scenario file" if path.is_dir() else "no such file or built-in scenario"
            allowed = "a TOML file path or one of " + ", ".join(builtin_names())
            if where is not None:
                where.fail(f"{name!r} {problem}", allowed)
            raise ScenarioError(name, "", problem, allowed)
        source = str(path)
        base_folder = path.parent
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(source, "", f"cannot be read: {exc}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"is not valid TOML: {exc}") from None
    except RecursionError:  # arrays or tables nested thousands deep (a scenario needs four levels)
        raise ScenarioError(source, "", "nests arrays or tables too deeply to be read", "a few levels") from None
    except ValueError as exc:  # an integer beyond Python's 4300 digits
        raise ScenarioError(source, "", f"cannot be read: {exc}") from None
    return raw, source, base_folder
