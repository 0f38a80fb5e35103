"""Names of a package imported when first used (PEP 562).

``auvsim --help``, a user error found in the arguments and a Ctrl-C at the
start of a command should not wait for xarray, pandas and CasADi: the
packages whose entry points need them (``auvsim``, ``auvsim.campaign``,
``auvsim.tune``) import them on first access instead.
"""

from __future__ import annotations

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


class module:  # noqa: N801  (used as a module)
    """The module ``name``, imported when one of its attributes is first used: for a module that registering
    the command line names but does not run.  Each use goes through :func:`importlib.import_module` (a
    failed import, a Ctrl-C in it, is retried next time; importlib's LazyLoader kept the half-loaded module)."""

    def __init__(self, name):
        self._name = name

    def __getattr__(self, attribute):
        return getattr(import_module(self._name), attribute)

    def __repr__(self):
        return f"<lazy module {self._name!r}>"
