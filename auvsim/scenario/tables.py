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
    """A new table: ``base`` with ``changes`` merged in, tables key by key at every depth.

    A table in ``changes`` merges into the table of the same key in ``base`` (which keeps its other keys);
    any other value replaces the base's.  Neither argument is modified (the values are copied).

    Parameters
    ----------
    base : dict
        The table changed (a scenario's tables, or a table inside them).
    changes : dict
        The keys to set: ``{section: {key: value}}`` at the top level (``{"controller": {"model": {"m11":
        230}}}`` changes one model key and keeps the others).
    where : auvsim.checks.Where
        Where ``changes`` is, for the error messages.  At the top level (``where.key == ""``) the nesting of
        ``changes`` is checked (at most :data:`MAX_TABLE_DEPTH` deep) and a section must be given as a table.

    Returns
    -------
    dict

    Raises
    ------
    ScenarioError
        A key that is not a string, tables nested too deeply, or a section that is not a table.
    """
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
    """``raw`` with its ``[scenario] base`` (recursively) merged under it; ``base`` removed.

    Parameters
    ----------
    raw : dict
        A scenario's tables, as read (:func:`read_table`).
    source : str
        Where ``raw`` came from: the error messages name it, and the chain of bases is checked for cycles by it.
    folder : str or Path or None
        The folder a relative ``base`` path is taken from (that of the file ``raw`` came from; None: the
        working directory).
    seen : tuple of str
        The sources of the files whose base chain leads to ``raw`` (the recursion's; default: none).

    Returns
    -------
    dict
        ``raw`` itself when it names no base, else a new table: the resolved base with ``raw`` merged over it
        (:func:`merged`).

    Raises
    ------
    ScenarioError
        A ``base`` that is not a string or cannot be read, a cycle of bases, or a chain of more than
        :data:`MAX_BASE_DEPTH` bases.
    """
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

    Parameters
    ----------
    name : str or Path
        A built-in scenario's name (:func:`builtin_names`; a bare name is looked up there before the file
        system), or the path of a TOML file.
    folder : str or Path, optional
        The folder a relative path is taken from (default: the working directory).
    where : auvsim.checks.Where, optional
        The key that names the file (``scenario.base``, ``campaign.base``): a missing file is reported there.
        Default: the message names the file itself.

    Returns
    -------
    raw : dict
        The file's tables, as ``tomllib`` reads them (its ``base`` not resolved: :func:`resolve_base`).
    source : str
        ``"<built-in NAME>"`` or the file's path.
    folder : Path or None
        The file's folder, where its relative paths are taken from (None for a built-in).

    Raises
    ------
    ScenarioError
        No such file or built-in (or a folder), a file that cannot be read, or text that is not valid TOML.
    """
    name = str(name)
    if _is_builtin_name(name):
        source = f"<built-in {name}>"
        text = resources.files("auvsim.scenario").joinpath("builtin", f"{name}.toml").read_text()
        return parse_toml(text, source), source, None
    path = Path(name)
    if folder is not None and not path.is_absolute():
        path = Path(folder) / path
    if not path.is_file():
        problem = "is a folder, not a scenario file" if path.is_dir() else "no such file or built-in scenario"
        allowed = "a TOML file path or one of " + ", ".join(builtin_names())
        if where is not None:
            where.fail(f"{name!r} {problem}", allowed)
        raise ScenarioError(name, "", problem, allowed)
    return read_toml(path), str(path), path.parent


def read_toml(path):
    """The tables of the TOML file ``path`` (a scenario or campaign file); every way it can fail is a one-line
    :class:`~auvsim.exceptions.ScenarioError` naming it."""
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(str(path), "", f"cannot be read: {exc}") from None
    return parse_toml(text, str(path))


def parse_toml(text, source):
    """The tables of a TOML text (a scenario or campaign file); every way it can fail is a one-line
    :class:`~auvsim.exceptions.ScenarioError` naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"is not valid TOML: {exc}") from None
    except RecursionError:  # arrays or tables nested thousands deep (a scenario needs four levels)
        raise ScenarioError(source, "", "nests arrays or tables too deeply to be read", "a few levels") from None
    except ValueError as exc:  # an integer beyond Python's 4300 digits
        raise ScenarioError(source, "", f"cannot be read: {exc}") from None
