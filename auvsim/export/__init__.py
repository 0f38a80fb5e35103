"""The verified controller out of Python (docs/export.md): a standalone C99 library of a scenario's controller
and plant (``library``: :func:`write_library`), FMI 2.0 Co-Simulation FMUs of both (``fmu``: :func:`write_fmus`),
and the command ``auvsim export`` (``command``). Every name is imported when first used."""

from ..lazy import exports

_LAZY = {"library": ".library", "fmu": ".fmu", "names": ".names", "command": ".command",
         "ExportError": ".errors:ExportError", "write_library": ".library:write_library",
         "write_fmus": ".fmu:write_fmus"}

__getattr__, __dir__ = exports(__name__, _LAZY)
__all__ = ["ExportError", "write_fmus", "write_library"]
