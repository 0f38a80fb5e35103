"""Checkers of scenario values and the machinery that turns a TOML table into a typed section.

A scenario section is a frozen dataclass whose fields are declared with
:func:`setting`: the default, the checker, the unit and a description, and
optionally the run-time parameters or states the value sets.  :func:`parse_section`
validates a table against such a class and returns an instance; every
failure raises :class:`~auvsim.exceptions.ScenarioError` naming the file,
the dotted key, what is wrong and what is allowed.  Adding a section is one
dataclass (and, where values depend on each other, one ``check`` method).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import field

import numpy as np

from .exceptions import ScenarioError


class Where:
    """Where a value came from, to build error messages."""

    def __init__(self, source, key):
        self.source, self.key = source, key

    def at(self, key):
        """The location of a key inside this one (``key`` is appended with a dot or as an index)."""
        sep = "" if key.startswith("[") else "."
        return Where(self.source, f"{self.key}{sep}{key}" if self.key else key)

    def fail(self, problem, allowed=None):
        raise ScenarioError(self.source, self.key, problem, allowed)


def _is_real(value):
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _is_integer(value):
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def _digits(value):
    return int(abs(int(value)).bit_length() * math.log10(2)) + 1  # str() refuses beyond 4300 digits


def number(lo=None, hi=None, lo_open=False, hi_open=False, allow_inf=False, integer=False):
    """A real number (or an integer) within bounds; NaN never passes, inf only with ``allow_inf``."""

    def describe():
        parts = ["an integer" if integer else "a number"]
        if lo is not None:
            parts.append(f"{'>' if lo_open else '>='} {lo:g}")
        if hi is not None:
            parts.append(f"{'and ' if lo is not None else ''}{'<' if hi_open else '<='} {hi:g}")
        if allow_inf:
            parts.append("or inf")
        return " ".join(parts)

    def check(value, where):
        if not (_is_integer(value) if integer else _is_real(value)):
            where.fail(f"expected {describe()}, got {type(value).__name__} {value!r}")
        try:
            value = int(value) if integer else float(value)
        except OverflowError:  # an integer of hundreds of digits
            where.fail(f"is an integer of about {_digits(value)} digits, beyond +-1.8e308", describe())
        if integer and abs(value) > 2**63:
            where.fail(f"is an integer of about {_digits(value)} digits", describe())
        if not integer and math.isnan(value):
            where.fail("is NaN", describe())
        if not integer and math.isinf(value) and not (allow_inf and value > 0):
            where.fail(f"is {value}", describe())
        if lo is not None and (value < lo or (lo_open and value == lo)):
            where.fail(f"is {value:g}", describe())
        if hi is not None and (value > hi or (hi_open and value == hi)):
            where.fail(f"is {value:g}", describe())
        return value

    check.describe = describe
    return check


def _is_sequence(value):
    return isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)


def vector(n, **kw):
    """A list (or tuple, or 1-D array) of ``n`` numbers, each checked by :func:`number`; a tuple."""
    item = number(**kw)

    def check(value, where):
        if not _is_sequence(value) or len(value) != n:
            where.fail(f"expected a list of {n} numbers, got {value!r}", f"{n} values, each {item.describe()}")
        return tuple(item(v, where.at(f"[{i}]")) for i, v in enumerate(value))

    bounds = item.describe().partition(" ")[2].partition(" ")[2]  # "a number >= 0" -> ">= 0"
    check.describe = lambda: f"a list of {n} numbers" + (f", each {bounds}" if bounds else "")
    return check


def intervals(value, where):
    """A list of ``[start, stop]`` pairs of finite numbers, each start before its stop, in increasing order and
    not overlapping; a tuple of tuples (an empty list: none)."""
    if not _is_sequence(value):
        where.fail(f"expected a list of [start, stop] pairs, got {value!r}", intervals.describe())
    pair = vector(2)
    out = []
    for i, v in enumerate(value):
        w = where.at(f"[{i}]")
        start, stop = pair(v, w)
        if not start < stop:
            w.fail(f"starts at {start:g} and stops at {stop:g}", "a start before its stop")
        if out and start < out[-1][1]:
            w.fail(f"starts at {start:g}, before the pair before it stops ({out[-1][1]:g})",
                   "pairs in increasing order, not overlapping")
        out.append((start, stop))
    return tuple(out)


intervals.describe = lambda: "a list of [start, stop] pairs (start < stop, increasing, not overlapping)"


def choice(options):
    """One of the strings ``options``."""

    def check(value, where):
        if not isinstance(value, str) or value not in options:
            where.fail(f"is {value!r}", ", ".join(options))
        return value

    check.describe = lambda: " | ".join(options)
    return check


def subset(options):
    """A list of distinct strings, each one of ``options``; a tuple in the given order."""

    def check(value, where):
        items = strings(value, where)
        for i, item in enumerate(items):
            if item not in options:
                where.at(f"[{i}]").fail(f"is {item!r}", ", ".join(options))
        if len(set(items)) != len(items):
            where.fail(f"names a group twice: {list(items)}", "each of " + ", ".join(options) + " at most once")
        return items

    check.describe = lambda: "a list of distinct " + " | ".join(options)
    return check


def typed(kind, label):
    """A value of Python type ``kind`` (bool is not an int here)."""

    def check(value, where):
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            where.fail(f"expected {label}, got {type(value).__name__} {value!r}")
        return value

    check.describe = lambda: label
    return check


def points(value, where):
    """A list of at least two [x, y, z] points; a tuple of tuples."""
    if not _is_sequence(value) or len(value) < 2:
        where.fail(f"expected a list of at least two [x, y, z] points, got {value!r}")
    point = vector(3)
    return tuple(point(p, where.at(f"[{i}]")) for i, p in enumerate(value))


points.describe = lambda: "a list of [x, y, z] points"


def strings(value, where):
    """A list of strings; a tuple."""
    if not _is_sequence(value) or not all(isinstance(v, str) for v in value):
        where.fail(f"expected a list of strings, got {value!r}")
    return tuple(value)


strings.describe = lambda: "a list of strings"


def numbers_list(value, where):
    """A list of numbers of any length; a tuple."""
    if not _is_sequence(value):
        where.fail(f"expected a list of numbers, got {value!r}")
    item = number()
    return tuple(item(v, where.at(f"[{i}]")) for i, v in enumerate(value))


numbers_list.describe = lambda: "a list of numbers"


def optional(check):
    """``check``, or None (the key absent means None)."""

    def wrapped(value, where):
        return None if value is None else check(value, where)

    wrapped.describe = lambda: f"{check.describe()}, or absent"
    return wrapped


POSITIVE = dict(lo=0.0, lo_open=True)
NONNEGATIVE = dict(lo=0.0)
STRING = typed(str, "a string")


def text(max_characters):
    """A string of at most ``max_characters`` (a name shown in every figure and page)."""
    def check(value, where):
        value = STRING(value, where)
        if len(value) > max_characters:
            where.fail(f"is {len(value):,} characters long", f"a string of at most {max_characters:,} characters")
        return value

    check.describe = lambda: f"a string of at most {max_characters:,} characters"
    return check
BOOL = typed(bool, "true or false")


def setting(default, check, unit="", doc="", *, required=False, params=None, states=None, exo=None,
            to_vector=None):
    """A dataclass field of a scenario section.

    Parameters
    ----------
    default
        The value when the key is absent (the faithful paper scenario's).
    check : callable
        ``check(value, where) -> value``; raises through ``where.fail``.
    unit, doc : str
        For the documentation and the scenario listing.
    required : bool
        The key has no default (``default`` is None): the section's ``check`` refuses its absence, and the
        scenario reference says "required" (tests/test_docs.py holds the two to each other).
    params, states, exo : tuple of str, optional
        Names in the parameter, state or exogenous layout this value sets
        (one per element of a vector value, or one for a scalar).
    to_vector : callable, optional
        Converts the value to what those entries hold (e.g. degrees to radians).
    """
    metadata = {"check": check, "unit": unit, "doc": doc, "required": required, "params": params, "states": states,
                "exo": exo, "to_vector": to_vector}
    return field(default=default, metadata=metadata)


def parse_section(cls, given, where):
    """Validate the table ``given`` into an instance of the section dataclass ``cls``.

    Unknown keys are errors; absent keys take their defaults; then the
    class's ``check(where)`` (if any) validates values against each other.
    """
    if not isinstance(given, dict):
        where.fail(f"expected a table [{where.key}], got {type(given).__name__} {given!r}")
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and "check" in f.metadata}
    unknown = sorted(set(given) - set(fields))
    if unknown:
        where.at(unknown[0]).fail("unknown key", ", ".join(fields) or "no keys")
    values = {}
    for name, f in fields.items():
        if name in given:
            values[name] = f.metadata["check"](given[name], where.at(name))
    section = cls(**values)
    check = getattr(section, "check", None)
    if check is not None:
        check(where)
    return section


def parse_tagged(given, where, base, types, default):
    """A section whose ``type`` key selects its dataclass (``types``: type -> subclass of ``base``)."""
    if not isinstance(given, dict):
        where.fail(f"expected a table [{where.key}], got {given!r}")
    kind = choice(tuple(types))(given.get("type", default), where.at("type"))
    cls = types[kind]
    common = {f.name for f in dataclasses.fields(base)}
    own = {f.name for f in dataclasses.fields(cls)} - common
    extra = sorted(set(given) - common - own)
    if extra:
        where.at(extra[0]).fail(f"not used by type {kind!r}", ", ".join(sorted(own)) or "no other keys")
    return parse_section(cls, dict(given, type=kind), where)


def axes(prefix, names="uqr"):
    """``prefix_u, prefix_q, prefix_r``: the layout names of a value per regulated axis."""
    return tuple(f"{prefix}_{a}" for a in names)


def entries(section, kind):
    """``{name: value}`` of the layout entries (``kind``: "params", "states" or "exo") a section sets."""
    out = {}
    for f in dataclasses.fields(section):
        names = f.metadata.get(kind) if f.metadata else None
        if not names:
            continue
        value = getattr(section, f.name)
        if f.metadata["to_vector"] is not None:
            value = f.metadata["to_vector"](value)
        values = np.atleast_1d(np.asarray(value, dtype=float))
        if len(values) != len(names):
            raise ValueError(f"{type(section).__name__}.{f.name} has {len(values)} values for {names}")
        out.update(zip(names, values.tolist()))
    return out


def describe_fields(cls):
    """(key, default, allowed, unit, doc, required) of every key of a section class, for listings and docs."""
    rows = []
    for f in dataclasses.fields(cls):
        if f.init and "check" in f.metadata:
            describe = getattr(f.metadata["check"], "describe", lambda: "")
            rows.append((f.name, f.default, describe(), f.metadata["unit"], f.metadata["doc"],
                         f.metadata.get("required", False)))
    return rows
