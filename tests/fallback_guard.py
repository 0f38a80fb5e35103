"""The test suite refuses to run on the CasADi fallback unless asked (issue 26): ``python -m pytest`` from the
repository's root imports the source folder, which has no compiled extension, and every simulation would run in
CasADi's virtual machine, many times slower, with only a warning (tests/conftest.py calls :func:`refusal`)."""

from __future__ import annotations

import os

#: Set to 1 to run the tests on the in-process CasADi fallback anyway.
ALLOW = "AUVSIM_TESTS_ON_CASADI"


def compiled_error():
    """Why the compiled extension cannot be imported (None if it can)."""
    try:
        from auvsim.core import backend  # noqa: PLC0415

        backend.CompiledBackend()
    except ImportError as exc:
        return exc
    return None


def refusal(error, environ=os.environ):
    """The message that stops the session where the extension cannot be imported and the fallback is not asked
    for; None otherwise."""
    if error is None or environ.get(ALLOW) == "1":
        return None
    import auvsim  # noqa: PLC0415

    return (f"auvsim's compiled extension cannot be imported ({error}), so the tests would run on the in-process "
            f"CasADi fallback, many times slower. auvsim was imported from {os.path.dirname(auvsim.__file__)}: run "
            "pytest from outside the repository on the installed package (README's test command does), or install "
            f"it in editable mode (pip install --no-build-isolation -e .); set {ALLOW}=1 to run on the fallback "
            "anyway.")
