"""Every public name is documented (python-control holds itself to the same).

The public API is the ``__all__`` of each module that docs/api.rst documents (``.. auvsim-api:: module``).
Each name needs a docstring; a function or class documents every parameter of its signature in its numpydoc
``Parameters`` section (a dataclass: each field under ``Parameters`` or ``Attributes``), and nothing that is
not a parameter, and so does each public method of a class (a property: a docstring); a scenario section
class (a ``SECTION`` attribute) gives every key a description (its table is the scenario reference,
docs/scenario_reference.rst); a constant has a ``#:`` comment.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import re
import sys
from pathlib import Path

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

ROOT = Path(__file__).resolve().parents[1]
API_PAGE = ROOT / "docs" / "api.rst"
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import auvsim_docs  # noqa: E402

#: The modules the issue names as the public API (issue 27): the page must document at least these.
REQUIRED = {"auvsim", "auvsim.scenario", "auvsim.campaign", "auvsim.tune", "auvsim.tune.objectives",
            "auvsim.core.results"}


def api_modules():
    return re.findall(r"^\.\. auvsim-api:: (\S+)$", API_PAGE.read_text(), flags=re.M)


def public_names():
    for module_name in api_modules():
        module = importlib.import_module(module_name)
        for name in module.__all__:
            yield module_name, name


def documented(doc, *sections):
    """The names a numpydoc docstring documents in ``sections`` ("a, b : float" documents a and b)."""
    names = set()
    for section in sections:
        for item in doc[section]:
            names |= {part.strip() for part in item.name.split(",") if part.strip()}
    return names


def signature_names(obj):
    """The parameters of a callable as numpydoc names them (``*args``, ``**kwargs``); self and cls left out."""
    try:
        parameters = inspect.signature(obj).parameters.values()
    except (TypeError, ValueError):
        return set()
    names = set()
    for p in parameters:
        if p.name in ("self", "cls"):
            continue
        names.add({p.VAR_POSITIONAL: f"*{p.name}", p.VAR_KEYWORD: f"**{p.name}"}.get(p.kind, p.name))
    return names


def problems(module, name):
    """What is missing from the documentation of ``module.name`` (empty when it is complete)."""
    obj = getattr(module, name)
    if inspect.ismodule(obj):
        return [] if inspect.getdoc(obj) else ["the module has no docstring"]
    if not callable(obj):
        comment = auvsim_docs.data_comment(auvsim_docs.defining_module(module, name), name)
        return [] if comment else ["no #: comment above its definition"]
    if not inspect.getdoc(obj):
        return ["no docstring"]
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return []
    if inspect.isclass(obj) and hasattr(obj, "SECTION"):
        return [f"key {f.name!r} has no description" for f in dataclasses.fields(obj)
                if f.init and "check" in f.metadata and not f.metadata["doc"] and f.name != "type"]
    if inspect.isclass(obj):
        doc = ClassDoc(obj, config={"show_class_members": False})
        given = documented(doc, "Parameters", "Attributes")
        wanted = ({f.name for f in dataclasses.fields(obj) if f.init} if dataclasses.is_dataclass(obj)
                  else signature_names(obj.__init__))
    else:
        doc = FunctionDoc(obj)
        given = documented(doc, "Parameters")
        wanted = signature_names(obj)
    out = parameter_problems(given, wanted)
    if inspect.isclass(obj):
        out += member_problems(obj)
    return out


def parameter_problems(given, wanted, prefix=""):
    """The parameters ``wanted`` (the signature's) that ``given`` (the docstring's) lacks, and the other way."""
    return ([f"{prefix}parameter {p!r} is not documented" for p in sorted(wanted - given)]
            + [f"{prefix}documents {p!r}, which is not a parameter" for p in sorted(given - wanted)])


def public_members(cls):
    """(name, function, is a property) of the public methods and properties ``cls`` itself defines: what
    docs/api.rst lists of a class (``:members:``)."""
    for name, member in vars(cls).items():
        function = member.fget if isinstance(member, property) else getattr(member, "__func__", member)
        if not name.startswith("_") and inspect.isfunction(function):
            yield name, function, isinstance(member, property)


def member_problems(cls):
    """The public methods and properties of a class, each documented as a function is (a property: a
    docstring)."""
    out = []
    for name, function, is_property in public_members(cls):
        if not inspect.getdoc(function):
            out.append(f"{name}: no docstring")
        elif not is_property:
            out += parameter_problems(documented(FunctionDoc(function), "Parameters"), signature_names(function),
                                      prefix=f"{name}: ")
    return out


def test_the_api_page_documents_the_modules_the_issue_names():
    assert REQUIRED <= set(api_modules()), f"docs/api.rst lacks {sorted(REQUIRED - set(api_modules()))}"


@pytest.mark.parametrize("module_name", sorted(set(api_modules())))
def test_every_public_name_is_documented(module_name):
    module = importlib.import_module(module_name)
    assert module.__all__, f"{module_name} has an empty __all__"
    found = {f"{module_name}.{name}": problems(module, name) for name in module.__all__}
    missing = {name: p for name, p in found.items() if p}
    assert not missing, "undocumented:\n" + "\n".join(f"  {n}: {'; '.join(p)}" for n, p in missing.items())


def test_the_checker_finds_an_undocumented_parameter():
    """The checker itself can fail: a function with an undocumented and a stale parameter."""

    def f(a, b, *rest, **options):
        """Summary.

        Parameters
        ----------
        a : int
        c : int
        *rest
        """

    module = type(sys)("fake")
    module.f, module.__all__ = f, ["f"]
    assert problems(module, "f") == ["parameter '**options' is not documented", "parameter 'b' is not documented",
                                     "documents 'c', which is not a parameter"]


    class C:
        """A class.

        Parameters
        ----------
        x : int
        """

        def __init__(self, x):
            self.x = x

        def shifted(self, by):
            """Summary, no parameters."""

        @property
        def double(self):
            return 2 * self.x

    module.C, module.__all__ = C, ["C"]
    assert problems(module, "C") == ["shifted: parameter 'by' is not documented", "double: no docstring"]
