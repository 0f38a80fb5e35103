"""Sphinx directives that write auvsim's reference pages from the code, so that they cannot drift from it.

- ``auvsim-scenario-reference``: every scenario section and key as the validator knows it (the section
  dataclasses' :func:`auvsim.checks.setting` fields: type, unit, default, allowed values, description).
- ``auvsim-campaign-reference``: the keys of a campaign file (:mod:`auvsim.campaign.spec`).
- ``auvsim-objective-reference``: the tuning objectives' terms and settings (:mod:`auvsim.tune.objectives`).
- ``auvsim-api``: the public names of a module (its ``__all__``), each through autodoc.
- ``auvsim-results-variables``: the variables of ``simulate``'s dataset with their units, read from short runs.

Each key table is a ``list-table`` with the class ``auvsim-keys`` and the id ``keys-<section>``:
``tests/test_docs.py`` reads them back from the built HTML and holds them against the validator.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

_SPECIAL = re.compile(r"([\\`*_|])")


def escape(text):
    """Plain text for reStructuredText: no markup, roles or references."""
    return _SPECIAL.sub(r"\\\1", str(text)).replace("\n", " ")


def literal(text):
    """Inline literal text (`` ``...`` ``); a backtick or an empty value falls back to escaped text."""
    text = str(text)
    return f"``{text}``" if text and "`" not in text and not text.startswith(" ") and not text.endswith(" ") \
        else escape(text)


def toml_value(value):
    """A default as it would be written in a TOML file (``absent`` for None)."""
    if value is None:
        return "absent"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + "}"
    return str(value)


def toml_type(default, allowed):
    """The TOML type of a key, from its default and the checker's description."""
    if isinstance(default, bool):
        return "boolean"
    if isinstance(default, int):
        return "integer"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "string"
    if isinstance(default, (tuple, list)):
        return "array"
    if isinstance(default, dict):
        return "table"
    for word, kind in (("a table", "table"), ("a string", "string"), ("a list", "array"), ("an integer", "integer"),
                       ("a number", "float"), ("true or false", "boolean")):
        if allowed.startswith(word):
            return kind
    return "array" if "list" in allowed else "string"


def key_table(name, rows, header=("key", "type", "default", "allowed", "unit", "description"),
              widths=(20, 8, 12, 18, 7, 35)):
    """A ``list-table`` of key rows (the first column a key, written as a literal)."""
    lines = [".. list-table::", "   :header-rows: 1", f"   :widths: {' '.join(map(str, widths))}",
             f"   :name: keys-{name}", "   :class: auvsim-keys", ""]
    for row in (header, *rows):
        first, *rest = row
        lines.append(f"   * - {first if row is header else literal(first)}")
        lines.extend(f"     - {cell}" for cell in rest)
    return lines + [""]


def section_rows(cls, skip=(), types=None):
    """The rows of every key of a scenario section class (:func:`auvsim.checks.describe_fields`); ``types``:
    the names its ``type`` key selects, for a section whose type chooses its keys."""
    from auvsim import checks

    rows = []
    for key, default, allowed, unit, doc, required in checks.describe_fields(cls):
        if key in skip:
            continue
        if key == "type" and types:
            allowed = " | ".join(types)
        kind = toml_type(default, allowed)
        if required:
            allowed, shown = allowed.removesuffix(", or absent"), "required"
        else:
            shown = literal(toml_value(default))
        rows.append((key, kind, shown, escape(allowed), escape(unit), escape(doc)))
    return rows


def heading(text, char):
    return [text, char * max(len(text), 4), ""]


def docstring(obj):
    return [*(inspect.getdoc(obj) or "").splitlines(), ""]


def scenario_reference():
    """The lines of the scenario reference: one subsection per section, tagged sections one more per type."""
    from auvsim.plants import remus100
    from auvsim.scenario import sections

    lines = []
    for cls in sections.SECTIONS:
        lines += heading(f"[{cls.SECTION}]", "-") + docstring(cls)
        lines += key_table(cls.SECTION, section_rows(cls, types=sections.TYPES.get(cls)))
        if cls.SECTION == "plant":
            lines += heading("[plant.parameters]", "~")
            lines += ["The REMUS 100's run-time parameters (``[plant] model = \"remus100\"``), each with its source;",
                      "a scenario sets those that differ (docs/remus100.md §4).", ""]
            rows = [(name, "float", literal(toml_value(value)), escape(allowed), escape(unit), escape(source))
                    for name, value, allowed, unit, source in remus100.describe_parameters()]
            lines += key_table("plant-parameters", rows, header=("key", "type", "default", "allowed", "unit",
                                                                  "source"))
        common = {f.name for f in dataclasses.fields(cls)}
        for kind, sub in sections.TYPES.get(cls, {}).items():
            lines += heading(f'type = "{kind}"', "~") + docstring(sub)
            rows = section_rows(sub, skip=common)
            lines += key_table(f"{cls.SECTION}-{kind}", rows) if rows else ["No keys beyond the common ones.", ""]
    return lines


def campaign_reference():
    """The lines of the campaign file reference (:data:`auvsim.campaign.spec.CAMPAIGN_KEYS` and the rest)."""
    from auvsim.campaign import spec

    lines = heading("[campaign]", "-")
    rows = []
    for key, (check, default, doc) in spec.CAMPAIGN_KEYS.items():
        allowed = getattr(check, "describe", lambda: "")()
        rows.append((key, toml_type(default, allowed), literal(toml_value(default)), escape(allowed), "",
                     escape(doc)))
    lines += key_table("campaign", rows)
    lines += heading('[vary."key"]', "-")
    lines += ["One table per varied scenario key (a dotted key such as ``vehicle.m11``); the key must be numeric",
              "in the base scenario.", ""]
    shown = {"distribution": "required", "scale": literal(toml_value("absolute")), "elements": "absent"}
    rows = [(key, "string" if key != "elements" else "array", shown[key], "", "", escape(doc))
            for key, doc in spec.VARY_KEYS.items()]
    lines += key_table("vary", rows)
    lines += ["The parameters of each distribution (a number, or a list with one per drawn element):", ""]
    rows = [(kind, escape(", ".join(names)), escape(_DISTRIBUTION_NOTES.get(kind, ""))) for kind, names
            in spec.DISTRIBUTIONS.items()]
    lines += key_table("distributions", rows, header=("distribution", "parameters", "meaning"), widths=(20, 30, 50))
    for name, text in (("grid", "A full factorial over scenario keys, crossed with the samples: ``\"key\" = [value, "
                                "...]``, each value what the scenario file would hold."),
                       ("compare", "Settings run on every condition, paired: ``\"key\" = [setting, ...]``; the "
                                   "report gives the paired differences.")):
        lines += heading(f"[{name}]", "-") + [text, ""]
    lines += heading("Designs", "-")
    lines += key_table("designs", [(d, escape(_DESIGN_NOTES[d])) for d in spec.DESIGNS],
                       header=("design", "what it draws"), widths=(20, 80))
    return lines


_DISTRIBUTION_NOTES = {"uniform": "uniform on [low, high)", "normal": "normal with this mean and standard deviation",
                       "lognormal": "the log of the draw is normal(mu, sigma)",
                       "truncnormal": "normal(mean, std) truncated to [low, high]"}
_DESIGN_NOTES = {"grid": "no random draws: the [grid] and [compare] values only",
                 "random": "independent draws, each sample from its own child of the campaign's design SeedSequence "
                           "(the conditions at the grid points of one sample share its draws)",
                 "lhs": "a Latin hypercube (scipy.stats.qmc.LatinHypercube)",
                 "sobol": "a scrambled Sobol sequence (scipy.stats.qmc.Sobol; samples a power of 2)",
                 "saltelli": "Saltelli's design for first-order and total Sobol indices (SALib; N (d + 2) runs for d "
                             "varied dimensions)"}


def objective_reference():
    """The lines of the objectives' reference: the terms, and the settings of :class:`Objective`."""
    from numpydoc.docscrape import ClassDoc

    from auvsim.tune import objectives

    lines = heading("Terms", "-")
    lines += ["``--objective`` (and :func:`auvsim.tune.objectives.parse`) takes ``name[=weight],...`` with these names",
              "(a name alone has weight 1; weights are finite and >= 0):", ""]
    rows = [(name, escape(unit), escape(text)) for name, (unit, text) in objectives.TERMS.items()]
    lines += key_table("objective-terms", rows, header=("term", "unit", "what it measures"), widths=(20, 10, 70))
    lines += heading("Settings", "-")
    described = {}
    for p in ClassDoc(objectives.Objective)["Attributes"]:
        for name in p.name.split(","):
            described[name.strip()] = (p.type, " ".join(p.desc))
    rows = []
    for f in dataclasses.fields(objectives.Objective):
        if f.name in ("weights", "corners"):
            continue
        kind, text = described.get(f.name, ("", ""))
        if f.name in objectives.SETTING_RANGES:
            allowed = escape(range_text(*objectives.SETTING_RANGES[f.name]))
        else:
            allowed = "any number" if kind == "float" else "any numbers, or absent"
        flags = ", ".join(literal(flag) for flag in _OBJECTIVE_FLAGS.get(f.name, ()))
        rows.append((f.name, escape(kind), literal(toml_value(f.default)), allowed, text, flags))  # text: RST
    lines += key_table("objective-settings", rows, header=("setting", "type", "default", "allowed", "meaning",
                                                           "set by"), widths=(14, 12, 9, 13, 40, 12))
    return lines


def range_text(low, high, low_open):
    """``[2, 64]``, ``(0, 1000]``, ``> 0`` of an interval (its high end closed, or infinite)."""
    if math.isinf(high):
        return f"{'>' if low_open else '>='} {low:g}, finite"
    return f"{'(' if low_open else '['}{low:g}, {high:g}]"


#: The command-line options of ``auvsim tune`` that set an Objective's settings (auvsim/commands/tune.py).
_OBJECTIVE_FLAGS = {"p_norm": ("--p-norm",), "lse_beta": ("--lse-beta",), "det_margin": ("--det-margin",)}


def defining_module(module, name):
    """The module whose source holds ``name``'s ``#:`` comment: the lazy table's target, or the module (or its
    package's module) that binds the same object."""
    import importlib
    import pkgutil

    lazy = getattr(module, "_LAZY", {})
    if name in lazy:
        return importlib.import_module(lazy[name].partition(":")[0], module.__name__)
    candidates = [module]
    if hasattr(module, "__path__"):
        candidates += [importlib.import_module(f"{module.__name__}.{info.name}")
                       for info in pkgutil.iter_modules(module.__path__) if not info.name.startswith("_")]
    value = getattr(module, name)
    for candidate in candidates:
        if getattr(candidate, name, None) is value and data_comment(candidate, name):
            return candidate
    return module


def data_comment(module, name):
    """The ``#:`` comment above ``name`` in ``module``'s source ("" if none)."""
    from sphinx.pycode import ModuleAnalyzer

    try:
        docs = ModuleAnalyzer.for_module(module.__name__).find_attr_docs()
    except Exception:  # noqa: BLE001  (a module without source: no comment)
        return ""
    return "\n".join(docs.get(("", name), [])).strip()


def short_value(value, limit=400):
    """The value of a public constant as shown on the API page, if it is short."""
    text = repr(value) if not isinstance(value, dict) else "{" + ", ".join(repr(k) for k in value) + "} (keys)"
    return text if len(text) <= limit else text[:limit].rsplit(",", 1)[0] + ", ..."


def api_lines(module_name, seen):
    """Autodoc directives for every name in ``module_name.__all__`` (submodules: their docstring only; a name
    documented earlier on the page, ``seen``: id -> its first name, a line that points to it)."""
    import importlib

    module = importlib.import_module(module_name)
    # after automodule the current module is module_name: the entries below take short names
    lines = [f".. automodule:: {module_name}", "   :no-members:", ""]
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.ismodule(obj):
            continue
        first = seen.setdefault(id(obj), f"{module_name}.{name}") if callable(obj) else None
        if first is not None and first != f"{module_name}.{name}":
            kind = "exception" if inspect.isclass(obj) and issubclass(obj, BaseException) else \
                "class" if inspect.isclass(obj) else "function"
            lines += [f".. py:{kind}:: {name}", "", f"   The same as :py:obj:`{first}`.", ""]
            continue
        if inspect.isclass(obj):
            directive = "autoexception" if issubclass(obj, BaseException) else "autoclass"
        elif callable(obj):
            directive = "autofunction"
        else:
            comment, value = data_comment(defining_module(module, name), name), short_value(obj)
            lines += [f".. py:data:: {name}", "", *(f"   {line}" for line in comment.splitlines()), "",
                      f"   Value: ``{value}``" if "`" not in value else "", ""]
            continue
        lines += [f".. {directive}:: {module_name}.{name}"]
        if directive == "autoclass" and not hasattr(obj, "SECTION"):
            lines += ["   :members:"]  # a section's keys are its reference table; its methods are the validator's
        lines += [""]
    return lines


class _Generated(SphinxDirective):
    """A directive whose content is reStructuredText written by :meth:`lines` (here: a generator function of
    this module; the API's takes the module's name)."""

    has_content = False
    write = None  # the generator function, set by :func:`generated`

    def lines(self):
        return type(self).write()

    def run(self):
        generated = getattr(self.env, "auvsim_generated", set())
        generated.add(self.env.docname)
        self.env.auvsim_generated = generated
        node = nodes.section()
        node.document = self.state.document
        source = f"<{self.name}>"
        content = StringList(self.lines(), source=source)
        nested_parse_with_titles(self.state, content, node)
        return node.children


def generated(write):
    """The directive class of a generator function that takes no argument."""
    return type(write.__name__, (_Generated,), {"write": staticmethod(write)})


class Api(_Generated):
    required_arguments = 1

    def lines(self):
        return api_lines(self.arguments[0], self.env.temp_data.setdefault("auvsim_api_seen", {}))


def results_variables():
    """Every variable of ``simulate``'s dataset, with dimensions, unit and long name, read from short runs of the
    paper's vehicle, the REMUS 100 on fins and a navigated run (the variables only some runs have say so)."""
    import auvsim

    runs = {"paper_remedied": "", "remus100_fins": "REMUS 100 on fins", "paper_remedied_navigated": "navigation"}
    seen = {}
    for name, label in runs.items():
        sc = auvsim.load_scenario(name).updated({"integrator": {"t_final": 0.05}})
        ds = auvsim.simulate(sc)
        for var in [*ds.coords, *ds.data_vars]:
            da = ds[var]
            entry = seen.setdefault(var, [da.dims, da.attrs.get("units", ""), da.attrs.get("long_name", ""), []])
            entry[3].append(label)
    rows = []
    for var, (dims, unit, long_name, labels) in seen.items():
        only = "" if "" in labels else ", ".join(labels)
        rows.append((var, escape(", ".join(dims)), escape(unit), escape(long_name), escape(only)))
    return key_table("results", rows, header=("variable", "dimensions", "units", "long name", "only in"),
                     widths=(18, 12, 12, 43, 15))


def _always_outdated(app, env, added, changed, removed):
    """The generated pages read the code, which Sphinx does not watch: rebuild them at every build."""
    return sorted(getattr(env, "auvsim_generated", set()) - set(removed))


def _merge_generated(app, env, docnames, other):
    """A parallel build's readers each note their generated pages: the main environment takes them all."""
    env.auvsim_generated = getattr(env, "auvsim_generated", set()) | getattr(other, "auvsim_generated", set())


def setup(app):
    app.connect("env-get-outdated", _always_outdated)
    app.connect("env-merge-info", _merge_generated)
    for name, write in (("auvsim-scenario-reference", scenario_reference),
                        ("auvsim-campaign-reference", campaign_reference),
                        ("auvsim-objective-reference", objective_reference),
                        ("auvsim-results-variables", results_variables)):
        app.add_directive(name, generated(write))
    app.add_directive("auvsim-api", Api)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
