"""The documentation site: it builds with warnings as errors, and its generated pages are complete.

One build of docs/ (``sphinx -W``, the gallery's examples run in it) serves every test here: the scenario,
campaign and objective references are held against the validators (every key they accept is on the page,
every key on the page is accepted, and the page's default is the value the validator gives), the API page
has an entry for every public name, the results page lists every variable of a run with its unit, and every
example of the gallery shows its figure. Where ``unshare -rn`` works (Linux with user namespaces, as in CI)
the build runs with no network at all, which proves that it fetches nothing.
"""

from __future__ import annotations

import dataclasses
import html.parser
import importlib
import inspect
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from docutils import nodes

import auvsim
from auvsim import checks
from auvsim.campaign import spec
from auvsim.exceptions import ArgumentError, ScenarioError
from auvsim.scenario import sections
from auvsim.tune import objectives

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GALLERY = ROOT / "examples" / "gallery"
# every test of this file on one xdist worker: the site is built once
pytestmark = [pytest.mark.xdist_group("docs"), pytest.mark.slow]


class Tables(html.parser.HTMLParser):
    """The key tables of a page (class ``auvsim-keys``): id -> rows of cell texts; and every element id."""

    def __init__(self):
        super().__init__()
        self.tables, self.ids, self.images = {}, set(), []
        self._table = self._row = self._cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "table" and "auvsim-keys" in (attrs.get("class") or "").split():
            self._table = self.tables.setdefault(attrs.get("id"), [])
        elif tag == "tr" and self._table is not None:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self._table.append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _without_network():
    """``unshare -rn``: a command prefix that runs it with no network at all (a new, empty network namespace),
    or None where the system cannot (no util-linux, no user namespaces)."""
    if shutil.which("unshare") is None:
        return None
    done = subprocess.run(["unshare", "-rn", "true"], capture_output=True)
    return ["unshare", "-rn"] if done.returncode == 0 else None


OFFLINE = _without_network()


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The built site's folder (a failed build fails every test here, with Sphinx's output); built with no
    network where the system allows it (:data:`OFFLINE`)."""
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([*(OFFLINE or []), sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                          cwd=out, env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, f"the docs build failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    return out / "html"


def page(site, name):
    parser = Tables()
    parser.feed((site / f"{name}.html").read_text(encoding="utf-8"))
    return parser


def keys_of(table):
    """The first column of a key table's body rows."""
    return [row[0] for row in table[1:]]


def by_key(table):
    header = table[0]
    return {row[0]: dict(zip(header, row)) for row in table[1:]}


# --- the scenario reference -----------------------------------------------------------------------


def schema():
    """table id -> (section, type or None, {key: default}) as the validator accepts them: the section classes'
    fields (what :func:`auvsim.checks.parse_section` accepts), the types of :data:`sections.TYPES` (what the
    parser selects by ``type``), and the REMUS 100 plant's own table of ``[plant.parameters]``."""
    out = {}

    def accepted(cls):
        return {f.name: f.default for f in dataclasses.fields(cls) if f.init and "check" in f.metadata}

    for cls in sections.SECTIONS:
        out[f"keys-{cls.SECTION}"] = (cls.SECTION, None, accepted(cls))
        for kind, sub in sections.TYPES.get(cls, {}).items():
            own = {k: v for k, v in accepted(sub).items() if k not in accepted(cls)}
            if own:
                out[f"keys-{cls.SECTION}-{kind}"] = (cls.SECTION, kind, own)
    remus = auvsim.load_scenario("remus100")
    table = remus.plant_type.parameter_table(remus)
    assert set(table) == set(remus.plant_type.parameter_names())
    out["keys-plant-parameters"] = ("plant.parameters", None, table)
    return {nodes.make_id(name): value for name, value in out.items()}  # docutils' ids: gauss_markov -> gauss-markov


def test_the_scenario_reference_lists_every_key_the_validator_accepts_and_no_other(site):
    tables = page(site, "scenario_reference").tables
    expected = schema()
    assert set(tables) == set(expected), f"tables: extra {set(tables) - set(expected)}, missing " \
                                         f"{set(expected) - set(tables)}"
    for table_id, (section, kind, keys) in expected.items():
        shown = keys_of(tables[table_id])
        assert len(shown) == len(set(shown)), f"{table_id}: a key twice"
        assert set(shown) == set(keys), f"{table_id}: missing {set(keys) - set(shown)}, extra {set(shown) - set(keys)}"
    # the file that lists every key with comments (tests/test_scenario.py holds it to the defaults) agrees
    listed = tomllib.loads((ROOT / "auvsim" / "scenario" / "builtin" / "paper_exact.toml").read_text())
    for section, table in listed.items():
        for key in table:
            if not isinstance(table[key], dict) or key == "model":
                assert key in keys_of(tables[f"keys-{section}"]), f"[{section}] {key} of paper_exact.toml not shown"


#: A value for each key that a type requires, so that a probe of its other keys can validate.
REQUIRED_SAMPLES = {"points": [[0.0, 0.0, 0.0], [100.0, 0.0, 10.0]], "x": "0.5*t", "y": "0", "z": "0"}


def required_keys(section, kind):
    """The keys the section's type marks ``required`` (:func:`auvsim.checks.setting`)."""
    cls = next(c for c in sections.SECTIONS if c.SECTION == section)
    sub = sections.TYPES[cls][kind] if kind else cls
    return [f.name for f in dataclasses.fields(sub) if f.metadata.get("required")]


def probe(section, kind, table):
    """Validate a scenario that sets ``table`` in ``section`` (of type ``kind``, with the keys that type
    requires); the plant's own keys with its model. Returns (scenario, None) or (None, the error)."""
    if section == "plant.parameters":
        raw = {"plant": {"model": "remus100", "parameters": table}}
    else:
        required = {k: REQUIRED_SAMPLES[k] for k in required_keys(section, kind) if k not in table}
        raw = {section: {**({"type": kind} if kind else {}), **required, **table}}
    try:
        return auvsim.scenario.from_dict(raw), None
    except ScenarioError as exc:
        if section == "plant" and "model" not in table:  # a key of the REMUS 100 plant
            return probe(section, kind, {"model": "remus100", **table})
        return None, exc


def test_every_default_on_the_scenario_reference_is_what_the_validator_gives(site):
    """Each shown default, parsed as TOML and validated alone, gives the section's default; "absent" keys
    validate when absent; "required" keys are refused when absent."""
    tables = page(site, "scenario_reference").tables
    expected = schema()
    for table_id, table in tables.items():
        section, kind, keys = expected[table_id]
        for key, row in by_key(table).items():
            where = f"{table_id}.{key} (page: {row['default']})"
            if row["default"] == "required":
                others = {k: REQUIRED_SAMPLES[k] for k in required_keys(section, kind) if k != key}
                with pytest.raises(ScenarioError, match=rf"{section}\.{key}: missing"):
                    auvsim.scenario.from_dict({section: {"type": kind, **others}})
                continue
            if row["default"] == "absent":
                assert keys[key] is None, f"{where}: the default is {keys[key]!r}"
                sc, error = probe(section, kind, {})
                assert error is None, f"{where}: {error}"
                got = getattr(getattr(sc, section), key) if section != "plant.parameters" else None
                assert got is None, f"{where}: gives {got!r}"
                continue
            value = tomllib.loads(f"v = {row['default']}")["v"]
            sc, error = probe(section, kind, {key: value})
            assert error is None, f"{where}: refused: {error}"
            if section == "plant.parameters":
                got = sc.plant_type.parameter_table(sc)[key]
            else:
                got = getattr(getattr(sc, section), key)
            assert got == keys[key], f"{where}: validates to {got!r}, the default is {keys[key]!r}"


def test_the_probe_can_fail():
    """The probe itself can fail: an unknown key, a key of another type, a value out of range."""
    _, error = probe("vehicle", None, {"m12": 1.0})
    assert error is not None and error.problem == "unknown key"
    _, error = probe("reference", "helix", {"points": [[0.0, 0.0, 0.0]]})
    assert error is not None and error.problem.startswith("not used by type")
    _, error = probe("vehicle", None, {"m11": -215.0})
    assert error is not None and error.key == "vehicle.m11"
    _, error = probe("plant.parameters", None, {"rho": 1.0})
    assert error is not None and "rho" in error.key


def test_the_allowed_column_is_the_validators_description(site):
    tables = page(site, "scenario_reference").tables
    row = by_key(tables["keys-vehicle"])["m11"]
    assert row["allowed"] == checks.describe_fields(sections.SECTIONS[2])[0][2] == "a number > 0"
    assert row["unit"] == "kg" and row["type"] == "float"
    for cls, types in sections.TYPES.items():  # a type key lists the types the parser selects
        assert by_key(tables[f"keys-{cls.SECTION}"])["type"]["allowed"] == " | ".join(types)


# --- the campaign and objective references ----------------------------------------------------------


def test_the_campaign_reference_is_the_campaign_validator(site):
    tables = page(site, "campaign_reference").tables
    assert keys_of(tables["keys-campaign"]) == list(spec.CAMPAIGN_KEYS)
    assert keys_of(tables["keys-vary"]) == list(spec.VARY_KEYS)
    assert {row[0]: row[1] for row in tables["keys-distributions"][1:]} == \
        {k: ", ".join(v) for k, v in spec.DISTRIBUTIONS.items()}
    assert keys_of(tables["keys-designs"]) == list(spec.DESIGNS)
    base = {"campaign": {"t_final": 1.0}, "compare": {"controller.regulator": ["bio"]}}
    plain = spec.from_dict(base)
    for key, row in by_key(tables["keys-campaign"]).items():
        raw = {**base, "campaign": {**base["campaign"]}}
        if row["default"] == "absent":  # absent means derived from the rest (the design, the samples, ...)
            assert spec.CAMPAIGN_KEYS[key][1] is None, key
            continue
        value = tomllib.loads(f"v = {row['default']}")["v"]
        raw["campaign"][key] = value
        spec.from_dict(raw)  # the default, given, validates
        if key == "base":
            assert plain.base_source == f"<built-in {value}>"
        elif key != "t_final":
            assert getattr(plain, key) == value, f"campaign.{key}: the page says {value!r}"
    with pytest.raises(ScenarioError, match=r"distribution: missing"):
        spec.from_dict({"campaign": {"samples": 2, "t_final": 1.0},
                        "vary": {"vehicle.m11": {"low": 0.9, "high": 1.1}}})  # the page: "required"
    assert by_key(tables["keys-vary"])["distribution"]["default"] == "required"
    for kind, names in spec.DISTRIBUTIONS.items():
        values = {"low": 0.9, "high": 1.1, "mean": 1.0, "std": 0.1, "mu": 0.0, "sigma": 0.1}
        table = {"distribution": kind, "scale": "relative", **{n: values[n] for n in names}}
        campaign = spec.from_dict({"campaign": {"samples": 2, "t_final": 1.0}, "vary": {"vehicle.m11": table}})
        assert campaign.vary[0].key == "vehicle.m11"


def test_the_objective_reference_is_the_objective_parser(site):
    tables = page(site, "objective_reference").tables
    assert keys_of(tables["keys-objective-terms"]) == list(objectives.TERMS)
    for term, row in by_key(tables["keys-objective-terms"]).items():
        assert objectives.parse(term).names == (term,)
        assert row["unit"] == objectives.TERMS[term][0]
    settings = by_key(tables["keys-objective-settings"])
    fields = {f.name: f.default for f in dataclasses.fields(objectives.Objective)}
    assert set(settings) == set(fields) - {"weights", "corners"}
    sc = auvsim.load_scenario("paper_remedied")
    tune_source = (ROOT / "auvsim" / "commands" / "tune.py").read_text()
    for name, row in settings.items():
        value = None if row["default"] == "absent" else tomllib.loads(f"v = {row['default']}")["v"]
        assert value == fields[name], f"{name}: the page says {row['default']}, the default is {fields[name]!r}"
        assert getattr(objectives.parse("tracking", **{name: value}), name) == value
        for flag in row["set by"].split(", ") if row["set by"] else ():
            assert f'"{flag}"' in tune_source, f"{name}: auvsim tune has no option {flag!r}"
        if name not in objectives.SETTING_RANGES:
            assert row["allowed"] in ("any number", "any numbers, or absent"), name
            continue
        low, high, low_open = objectives.SETTING_RANGES[name]
        inside = [low * (1 + 1e-9) + 1e-12 if low_open else low] + ([high] if math.isfinite(high) else [1e300])
        outside = [low] if low_open else [low - 1e-9]
        outside += [high * (1 + 1e-9)] if math.isfinite(high) else [math.inf]
        for v in inside:
            objectives.cost_parameters(objectives.parse("tracking", **{name: v}), sc)
        for v in outside:
            with pytest.raises(ArgumentError, match=name):
                objectives.cost_parameters(objectives.parse("tracking", **{name: v}), sc)
    with pytest.raises(ArgumentError):
        objectives.parse("not_a_term")


# --- the API, the results, the gallery ----------------------------------------------------------------


def test_the_api_page_has_an_entry_for_every_public_name(site):
    import test_docstrings  # the same list of modules as the docstring test

    ids = page(site, "api").ids
    names, classes = [], set()  # a class's members are listed where the page first documents it
    for m, n in test_docstrings.public_names():
        obj = getattr(importlib.import_module(m), n)
        if inspect.ismodule(obj):
            continue
        names.append(f"{m}.{n}")
        if inspect.isclass(obj) and not issubclass(obj, BaseException) and not hasattr(obj, "SECTION") \
                and id(obj) not in classes:  # its methods and properties (``:members:``)
            classes.add(id(obj))
            names += [f"{m}.{n}.{name}" for name, _, _ in test_docstrings.public_members(obj)]
    missing = [n for n in names if n not in ids]
    assert len(names) > 60 and "auvsim.Scenario.updated" in names and not missing, \
        f"not on docs/api.rst's page: {missing}"


def test_the_results_page_lists_every_variable_of_a_run_with_its_unit(site):
    table = by_key(page(site, "results_reference").tables["keys-results"])
    ds = auvsim.simulate(auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 0.1}}))
    for var in [*ds.coords, *ds.data_vars]:
        assert var in table, f"{var} is not on the results page"
        assert table[var]["units"] == ds[var].attrs.get("units", ""), var
    assert table["x"]["units"] == "m" and table["time"]["dimensions"] == "time"


def test_every_gallery_example_shows_its_figure(site):
    examples = sorted(GALLERY.glob("plot_*.py"))
    assert len(examples) >= 8
    for example in examples:
        images = page(site, f"gallery/{example.stem}").images
        assert any(f"sphx_glr_{example.stem}_" in src and src.endswith(".png") for src in images), example.name


def test_the_site_has_the_pages_the_issue_asks_for(site):
    for name in ("index", "getting_started", "architecture", "api", "scenario_reference", "campaign_reference",
                 "objective_reference", "results_reference", "gallery/index", "law", "model", "errata"):
        assert (site / f"{name}.html").exists(), name
    architecture = (site / "architecture.html").read_text(encoding="utf-8")
    assert "architecture.svg" in architecture


def test_no_page_loads_anything_from_the_network(site):
    """The site opens offline: no script, stylesheet or image is fetched from another host."""
    remote = re.compile(r'<(?:script|link|img)\b[^>]*\b(?:src|href)="(?:https?:)?//[^"]*"')
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 40
    found = {str(p.relative_to(site)): remote.findall(p.read_text(encoding="utf-8")) for p in pages}
    assert not any(found.values()), {k: v[:3] for k, v in found.items() if v}


@pytest.mark.skipif(OFFLINE is None, reason="unshare -rn is not available: the build ran with the network")
def test_the_site_builds_without_a_network(site):
    """The build above ran in a network namespace of its own, with no interface up: nothing was fetched."""
    done = subprocess.run([*OFFLINE, sys.executable, "-c", "import socket; socket.create_connection(('pypi.org', "
                           "443), timeout=5)"], capture_output=True, text=True)
    assert done.returncode != 0 and (site / "index.html").exists()
