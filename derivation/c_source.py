"""What both generators (derivation/codegen.py, derivation/sensitivity.py) do with CasADi functions:
write them into one C source and header, and describe them in a manifest."""

from __future__ import annotations

import tempfile
from pathlib import Path

import casadi as ca


def generate(base, functions):
    """The C source and header (bytes) of ``functions`` in one file ``base``.c / ``base``.h."""
    cg = ca.CodeGenerator(f"{base}.c", {"with_header": True})
    for f in functions:
        cg.add(f)
    # CasADi writes relative to a directory given with a trailing separator.
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(str(Path(tmp)) + "/")
        return (Path(tmp) / f"{base}.c").read_bytes(), (Path(tmp) / f"{base}.h").read_bytes()


def describe(f):
    """A generated function in a manifest: its name, inputs and outputs with their sizes, and its size."""
    return {
        "name": f.name(),
        "inputs": [[f.name_in(i), f.numel_in(i)] for i in range(f.n_in())],
        "outputs": [[f.name_out(i), f.numel_out(i)] for i in range(f.n_out())],
        "instructions": f.n_instructions(),
    }
