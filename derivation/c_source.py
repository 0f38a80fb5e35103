"""What both generators (derivation/codegen.py, derivation/sensitivity.py) do with CasADi functions:
write them into one C source and header, and describe them in a manifest."""

from __future__ import annotations

import math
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


def c_literal(value):
    """A double as a C literal that reads back to its bits (INFINITY and NAN from math.h)."""
    value = float(value)
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    text = repr(value)
    return text if any(c in text for c in ".eEn") else text + "."


def check_dense(f, error):
    """Raise ``error`` (an exception class) naming the first input or output of ``f`` that is not dense: the
    generators that write C of a function's algorithm themselves index its vectors by entry."""
    for kind, n, sparsity, name in (("input", f.n_in(), f.sparsity_in, f.name_in),
                                    ("output", f.n_out(), f.sparsity_out, f.name_out)):
        for i in range(n):
            if not sparsity(i).is_dense():
                raise error(f"{f.name()}: {kind} {name(i)} is not dense")
