"""The documentation site: it builds with warnings as errors, and its generated pages are complete.

One build of docs/ (``sphinx -W``, the gallery's examples run in it) serves every test here: the scenario,
campaign and objective references are held against the validators (every key they accept is on the page,
every key on the page is accepted, and the page's default is the value the validator gives), the API page
has an entry for every public name, the results page lists every variable of a run with its unit, and every
example of the gallery shows its figure.
"""

from __future__ import annotations

import dataclasses
import html.parser
import importlib
import inspect
import os
import re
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
from auvsim.plants import remus100
from auvsim.scenario import reference, sections, water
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


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The built site's folder (a failed build fails every test here, with Sphinx's output)."""
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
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
    """table id -> (section, type or None, {key: default}) as the validator accepts them."""
    tagged = {reference.ReferenceSettings: reference.REFERENCE_TYPES, water.CurrentSettings: water.CURRENT_TYPES}
    out = {}

    def accepted(cls):
        return {f.name: f.default for f in dataclasses.fields(cls) if f.init and "check" in f.metadata}

    for cls in sections.SECTIONS:
        out[f"keys-{cls.SECTION}"] = (cls.SECTION, None, accepted(cls))
        for kind, sub in tagged.get(cls, {}).items():
            own = {k: v for k, v in accepted(sub).items() if k not in accepted(cls)}
            if own:
                out[f"keys-{cls.SECTION}-{kind}"] = (cls.SECTION, kind, own)
    out["keys-plant-parameters"] = ("plant.parameters", None, {n: v for n, v, *_ in remus100.describe_parameters()})
    return {nodes.make_id(name): value for name, value in out.items()}  # docutils' ids: "gauss_markov" -> "gauss-markov"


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


def probe(section, kind, key, value):
    """Validate a scenario that sets one key (and the type that owns it); the error, if any."""
    table = {key: value}
    if section == "plant.parameters":
        raw = {"plant": {"model": "remus100", "parameters": table}}
    else:
        raw = {section: {**({"type": kind} if kind else {}), **table}}
    try:
        return auvsim.scenario.from_dict(raw), None
    except ScenarioError as exc:
        return None, exc


def test_every_key_on_the_scenario_reference_is_accepted_with_the_default_it_shows(site):
    tables = page(site, "scenario_reference").tables
    expected = schema()
    for table_id, table in tables.items():
        section, kind, keys = expected[table_id]
        for key, row in by_key(table).items():
            default = row["default"]
            if default == "absent":
                assert keys[key] is None, f"{table_id}.{key}: shown absent, the default is {keys[key]!r}"
                sc, error = probe(section, kind, key, [])  # any value: only whether the key is known counts
            else:
                value = tomllib.loads(f"v = {default}")["v"]
                sc, error = probe(section, kind, key, value)
                if sc is not None and section != "plant.parameters" and key != "type":
                    got = getattr(getattr(sc, section), key)
                    assert got == keys[key], f"{table_id}.{key}: the page's default {default} gives {got!r}"
            if error is not None:
                problem = error.problem
                assert not (problem == "unknown key" or problem.startswith("not used by type")
                            or problem == "is not a REMUS 100 parameter"), f"{table_id}.{key}: refused: {error}"


def test_the_probe_tells_an_unknown_key():
    """The probe itself can fail: a key that does not exist is refused as unknown."""
    _, error = probe("vehicle", None, "m12", 1.0)
    assert error is not None and error.problem == "unknown key"
    _, error = probe("reference", "helix", "points", [[0.0, 0.0, 0.0]])
    assert error is not None and error.problem.startswith("not used by type")


def test_the_allowed_column_is_the_validators_description(site):
    tables = page(site, "scenario_reference").tables
    row = by_key(tables["keys-vehicle"])["m11"]
    assert row["allowed"] == checks.describe_fields(sections.SECTIONS[2])[0][2] == "a number > 0"
    assert row["unit"] == "kg" and row["type"] == "float"


# --- the campaign and objective references ----------------------------------------------------------


def test_the_campaign_reference_is_the_campaign_validator(site):
    tables = page(site, "campaign_reference").tables
    assert keys_of(tables["keys-campaign"]) == list(spec.CAMPAIGN_KEYS)
    assert keys_of(tables["keys-vary"]) == list(spec.VARY_KEYS)
    assert {row[0]: row[1] for row in tables["keys-distributions"][1:]} == \
        {k: ", ".join(v) for k, v in spec.DISTRIBUTIONS.items()}
    assert keys_of(tables["keys-designs"]) == list(spec.DESIGNS)
    base = {"campaign": {"base": "paper_remedied", "t_final": 1.0}, "compare": {"controller.regulator": ["bio"]}}
    for key, row in by_key(tables["keys-campaign"]).items():
        raw = {**base, "campaign": {**base["campaign"]}}
        if row["default"] != "absent":
            raw["campaign"][key] = tomllib.loads(f"v = {row['default']}")["v"]
        try:
            spec.from_dict(raw)
        except ScenarioError as exc:
            assert exc.problem != "unknown key", f"campaign.{key}: {exc}"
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
    for name, row in settings.items():
        value = None if row["default"] == "absent" else tomllib.loads(f"v = {row['default']}")["v"]
        assert value == fields[name], f"{name}: the page says {row['default']}, the default is {fields[name]!r}"
        assert getattr(objectives.parse("tracking", **{name: value}), name) == value
    with pytest.raises(ArgumentError):
        objectives.parse("not_a_term")


# --- the API, the results, the gallery ----------------------------------------------------------------


def test_the_api_page_has_an_entry_for_every_public_name(site):
    import test_docstrings  # the same list of modules as the docstring test

    ids = page(site, "api").ids
    names = [f"{m}.{n}" for m, n in test_docstrings.public_names()
             if not inspect.ismodule(getattr(importlib.import_module(m), n))]
    missing = [n for n in names if n not in ids]
    assert len(names) > 60 and not missing, f"not on docs/api.rst's page: {missing}"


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
