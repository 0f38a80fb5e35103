"""Property-based: generated scenario files and expression strings, from the grammar and its near misses.

Whatever the file says, loading and running it ends in one of two ways: a clean
``ScenarioError`` (or another one-line ``AuvsimError``), or a run that ends with a
named outcome (completed, or an event of ``auvsim.core.events``).  Never another
exception, and never a file outside the run's output folder.
"""

import dataclasses
import json
import math
import string
import tomllib

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import auvsim  # noqa: E402
from auvsim import scenario  # noqa: E402
from auvsim.core import events  # noqa: E402
from auvsim.exceptions import AuvsimError  # noqa: E402
from auvsim.signals import expressions  # noqa: E402

SECTIONS = {cls.SECTION: cls for cls in scenario.SECTIONS}
SECTIONS["reference"] = None  # keys by type, below
REFERENCE_KEYS = sorted({f.name for cls in scenario.REFERENCE_TYPES.values() for f in dataclasses.fields(cls)})
FUNCTIONS = sorted(expressions.FUNCTIONS)


# --- expressions: the grammar, and tokens just outside it ------------------------------
def _expression(depth):
    leaf = st.one_of(st.just("t"), st.just("pi"), st.floats(-50, 50, allow_nan=False).map(lambda v: f"{v:.3g}"),
                     st.integers(-5, 5).map(str))
    if depth == 0:
        return leaf
    sub = _expression(depth - 1)
    return st.one_of(
        leaf,
        st.tuples(sub, st.sampled_from(["+", "-", "*", "/"]), sub).map(lambda p: f"({p[0]} {p[1]} {p[2]})"),
        st.tuples(sub, st.integers(-3, 3)).map(lambda p: f"({p[0]})**{p[1]}"),
        st.tuples(st.sampled_from([f for f in FUNCTIONS if expressions.FUNCTIONS[f][1] == 1]), sub)
        .map(lambda p: f"{p[0]}({p[1]})"),
        st.tuples(sub, sub).map(lambda p: f"atan2({p[0]}, {p[1]})"),
    )


NEAR_MISSES = ["__import__('os')", "t.real", "[t]", "t[0]", "lambda: t", "sin(x=t)", "'t'", "x", "I", "E",
               "t if t else 1", "t < 1", "t // 2", "t % 2", "{t}", "(t,)", "f'{t}'", "foo(t)", "sin", "t**t",
               "t**99", "1e999", "()", "", "sin(t", "t)", "os.system", "*t", "t;1", "t\n1", "exec('1')"]


@st.composite
def expression_texts(draw):
    text = draw(_expression(3))
    if draw(st.booleans()):
        miss = draw(st.sampled_from(NEAR_MISSES))
        position = draw(st.integers(0, len(text)))
        text = draw(st.sampled_from([f"{text} + {miss}", f"{miss}*({text})", text[:position] + miss + text[position:]]))
    return text


# --- scenario values: valid, perturbed, or of the wrong kind -------------------------------
def _values_like(default):
    wrong = st.one_of(st.text(string.printable, max_size=8), st.booleans(), st.none().map(lambda _: "nan"),
                      st.lists(st.integers(), max_size=3), st.dictionaries(st.text(string.printable, max_size=3), st.integers(),
                                                                          max_size=2))
    number = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.integers(-10**6, 10**6))
    if isinstance(default, bool):
        return st.one_of(st.booleans(), wrong)
    if isinstance(default, (int, float)) and default is not None:
        near = st.floats(-3, 3).map(lambda f: default * f if default else f)
        return st.one_of(near, number, wrong)
    if isinstance(default, tuple):
        n = len(default)
        return st.one_of(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n),
                         st.lists(number, min_size=max(0, n - 1), max_size=n + 1), wrong)
    if isinstance(default, str):
        return st.one_of(st.just(default), st.text(string.ascii_lowercase + "_", max_size=12), wrong)
    return st.one_of(number, wrong, st.text(string.printable, max_size=5))


@st.composite
def scenario_tables(draw):
    raw = {"scenario": {"base": draw(st.sampled_from(["paper_exact", "on_spiral", "paper_remedied"]))}}
    for _ in range(draw(st.integers(1, 5))):
        section = draw(st.sampled_from(sorted(SECTIONS) + ["nonsense"]))
        table = raw.setdefault(section, {})
        if section == "reference":
            kind = draw(st.sampled_from(sorted(scenario.REFERENCE_TYPES) + ["spiral"]))
            table["type"] = kind
            if kind == "expression":
                for axis in "xyz":
                    table[axis] = draw(expression_texts())
            key = draw(st.sampled_from(REFERENCE_KEYS))
            if key not in ("x", "y", "z", "type"):
                table[key] = draw(_values_like(1.0 if key != "points" else (0.0, 0.0)))
            continue
        cls = SECTIONS.get(section)
        if cls is None:
            table["key"] = 1
            continue
        fields = [f for f in dataclasses.fields(cls) if f.init and f.name != "base"]
        f = draw(st.sampled_from(fields + [None]))
        if f is None:
            table["unknown_key"] = 1.0
        else:
            table[f.name] = draw(_values_like(f.default))
    # keep runs short: a horizon of at most a few hundred steps
    raw.setdefault("integrator", {}).update({"t_start": 0.0, "t_final": draw(st.sampled_from([0.5, 2.0, 3.0]))})
    raw.setdefault("output", {}).update({"figures": False})
    return raw


def _toml(raw):
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            return json.dumps(v)  # a JSON string is a TOML basic string
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{value(str(k))} = {value(x)}" for k, x in v.items()) + "}"
        return '"?"'

    lines = []
    for section, table in raw.items():
        lines.append(f"[{section}]")
        lines += [f'"{k}" = {value(v)}' for k, v in table.items()]
    return "\n".join(lines) + "\n"


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(raw=scenario_tables())
def test_generated_scenarios_fail_cleanly_or_run_to_a_named_outcome(raw, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "generated.toml"
    path.write_text(_toml(raw))
    tomllib.loads(path.read_text())  # the generator writes valid TOML; the content is what is fuzzed
    before = set(folder.iterdir())
    out = folder / "out"
    try:
        sc = auvsim.load_scenario(path)
    except AuvsimError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return
    try:
        ds = auvsim.simulate(sc, progress=False)
    except AuvsimError as exc:  # e.g. a record too large for the memory limit
        assert "\n" not in str(exc)
        return
    assert ds.attrs["event"] == "" or ds.attrs["event"] in events.DESCRIPTIONS
    assert bool(ds.attrs["completed"]) == (ds.attrs["event"] == "")
    from auvsim.commands import cli  # noqa: PLC0415

    assert cli.main(["run", str(path), "--out", str(out), "--no-progress", "--no-figures"]) == 0
    assert set(folder.iterdir()) - before == {out}  # nothing written beside the output folder


@settings(max_examples=300, deadline=None)
@given(text=expression_texts())
def test_generated_expressions_parse_or_fail_cleanly(text):
    try:
        expr = expressions.parse(text)
    except expressions.ExpressionError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    assert {s.name for s in expr.free_symbols} <= {"t"}
    import sympy as sp  # noqa: PLC0415

    t = sp.Symbol("t", real=True)
    with np.errstate(all="ignore"):
        value = sp.lambdify(t, expr, modules="numpy")(np.linspace(0.0, 10.0, 5))
    assert np.shape(np.broadcast_to(value, (5,))) == (5,)
