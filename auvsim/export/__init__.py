"""The verified controller out of Python: a standalone C99 library (:mod:`auvsim.export.library`) and FMUs
(docs/export.md)."""

from .library import ExportError, write_library

__all__ = ["ExportError", "write_library"]
