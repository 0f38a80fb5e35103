"""The error of the export (a module of its own: the library, the reference generators and the FMUs raise it)."""

from __future__ import annotations

from ..exceptions import AuvsimError


class ExportError(AuvsimError):
    """A scenario, a prefix or an output folder the export cannot use; the message says which and why."""
