"""Names of a package imported when first used (PEP 562).

``auvsim --help``, a user error found in the arguments and a Ctrl-C at the
start of a command should not wait for xarray, pandas and CasADi: the
packages whose entry points need them (``auvsim``, ``auvsim.campaign``,
``auvsim.tune``) import them on first access instead.
"""

from __future__ import annotations

import importlib.util
import sys
from importlib import import_module


def exports(package, table):
    """``(__getattr__, __dir__)`` for the package named ``package``.

    ``table`` maps each name to where it is defined, relative to the package: ``".module"`` (the name of
    that module, or the module itself when its name is the name) or ``".module:attribute"``.
    """

    def __getattr__(name):
        if name not in table:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        where, _, attribute = table[name].partition(":")
        module = import_module(where, package)
        value = module if not attribute and where.rpartition(".")[2] == name else getattr(module, attribute or name)
        import_module(package).__dict__[name] = value
        return value

    def __dir__():
        return sorted(set(import_module(package).__dict__) | set(table))

    return __getattr__, __dir__


def module(name):
    """The module ``name``, executed when one of its attributes is first used (``importlib.util.LazyLoader``):
    for a module that registering the command line names but does not run."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    lazy = importlib.util.module_from_spec(spec)
    sys.modules[name] = lazy
    loader.exec_module(lazy)
    return lazy
