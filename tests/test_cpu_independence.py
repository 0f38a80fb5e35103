"""Every number that enters the compiled loop is the same whatever NumPy's SIMD level (README: "Same bits
everywhere"; auvsim/libm.py).

NumPy computes exp, log, pow, tan, atan, ... with code it chooses by the CPU (with AVX-512 other last
bits than with AVX2).  ``NPY_DISABLE_CPU_FEATURES`` switches its dispatch targets off, so this machine
can play the machines of lower SIMD levels: tests/cpu_fingerprint.py digests the loop's inputs (the
reference, the exogenous rows, the parameters, campaign designs), runs, a gradient and a few steps of
tuning, in a subprocess per level, and every digest must agree; so must they with OpenBLAS's kernels of
other CPUs (``OPENBLAS_CORETYPE``: the tuning's optimiser calls BLAS).
"""

import ast
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auvsim import libm

HERE = Path(__file__).resolve().parent
PACKAGE = HERE.parent / "auvsim"


def _dispatch_levels():
    """NUMPY_DISABLE_CPU_FEATURES values from none to every dispatch target this CPU has, highest first."""
    from numpy._core import _multiarray_umath as umath

    found = [name for name in umath.__cpu_dispatch__ if umath.__cpu_features__.get(name)]
    return ["", *(" ".join(reversed(found[i:])) for i in reversed(range(len(found))))]


def _blas_kernels():
    """OPENBLAS_CORETYPE values this CPU can run besides the one OpenBLAS picks: its SSE3 kernels always,
    and its AVX2 kernels where the CPU has AVX2 and FMA (SciPy's BLAS chooses kernels by CPU too)."""
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    return ["Prescott", *(["Haswell"] if " avx2" in flags and " fma" in flags else [])]


def _fingerprint(disabled, folder, blas=None):
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=disabled)
    if blas:
        env["OPENBLAS_CORETYPE"] = blas
    done = subprocess.run([sys.executable, str(HERE / "cpu_fingerprint.py"), str(folder)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def test_loop_inputs_runs_and_gradients_do_not_depend_on_numpys_simd_level(tmp_path):
    levels = _dispatch_levels()
    if len(levels) < 2:
        pytest.skip("NumPy dispatches nothing beyond its baseline on this CPU: one level, nothing to compare")
    prints = {level: _fingerprint(level, tmp_path) for level in levels}
    enabled = {level: p.pop("_enabled") for level, p in prints.items()}
    assert len({tuple(e) for e in enabled.values()}) == len(levels), f"the levels did not take effect: {enabled}"
    first = prints[""]
    assert len(first) >= 40
    for level, p in prints.items():
        differ = sorted(k for k in first if p[k] != first[k])
        assert not differ, f"with NPY_DISABLE_CPU_FEATURES={level!r} these differ: {differ}"
    for kernels in _blas_kernels():
        p = _fingerprint("", tmp_path, blas=kernels)
        p.pop("_enabled")
        differ = sorted(k for k in first if p[k] != first[k])
        assert not differ, f"with OPENBLAS_CORETYPE={kernels!r} these differ: {differ}"


FUNCTIONS = {"exp": (-700, 700), "log": (1e-300, 1e300), "log1p": (-0.99, 1e10), "expm1": (-50, 700),
             "sin": (-1e4, 1e4), "cos": (-1e4, 1e4), "tan": (-1e3, 1e3), "arcsin": (-1, 1), "arccos": (-1, 1),
             "arctan": (-1e6, 1e6), "sinh": (-700, 700), "cosh": (-700, 700), "tanh": (-30, 30)}


@pytest.mark.skipif(not libm.compiled(), reason="auvsim._libm is not built (a source folder)")
@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_compiled_libm_equals_pythons_math(name, monkeypatch):
    """The compiled helper and the fallback through Python's math module call the same C functions."""
    lo, hi = FUNCTIONS[name]
    x = np.random.default_rng(7).uniform(lo, hi, 3000)
    compiled = getattr(libm, name)(x)
    monkeypatch.setattr(libm, "_compiled", None)
    np.testing.assert_array_equal(getattr(libm, name)(x), compiled)


EDGES = (0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -0.5, 3.0, -3.0, math.inf, -math.inf, math.nan, 1e308, -1e308, 1e-308,
         710.0, -745.5, 1e-320)


def _same(a, b):
    """Equal, both NaN, and zeros of the same sign."""
    return (a == b and math.copysign(1.0, a) == math.copysign(1.0, b)) or (math.isnan(a) and math.isnan(b))


@pytest.mark.skipif(not libm.compiled(), reason="auvsim._libm is not built (a source folder)")
def test_the_fallback_gives_the_c_librarys_edges_too():
    """Zeros of both signs, infinities, NaN, overflow, underflow, poles and the domain's edges: the fallback
    through Python's math (which raises where C returns inf or NaN) gives what the compiled helper does."""
    x = np.array(EDGES)
    for name in FUNCTIONS:
        with np.errstate(all="ignore"):
            compiled = getattr(libm, name)(x)
        c_name = {"arcsin": "asin", "arccos": "acos", "arctan": "atan"}.get(name, name)
        for v, a in zip(EDGES, compiled):
            assert _same(a, libm._python(c_name, v)), (name, v)
    for name, c_name in (("power", "pow"), ("arctan2", "atan2")):
        for v in EDGES:
            with np.errstate(all="ignore"):
                compiled = getattr(libm, name)(v, x)
            for w, a in zip(EDGES, compiled):
                assert _same(a, libm._python(c_name, v, w)), (name, v, w)
    assert libm.power(-0.0, -3.0) == -math.inf and libm.power(-0.0, -2.0) == math.inf


@pytest.mark.skipif(not libm.compiled(), reason="auvsim._libm is not built (a source folder)")
def test_binary_functions_and_edges(monkeypatch):
    rng = np.random.default_rng(8)
    x, y = rng.uniform(1e-3, 50, 2000), rng.uniform(-8, 8, 2000)
    for name, (a, b) in {"power": (x, y), "arctan2": (y, x)}.items():
        compiled = getattr(libm, name)(a, b)
        with monkeypatch.context() as m:
            m.setattr(libm, "_compiled", None)
            np.testing.assert_array_equal(getattr(libm, name)(a, b), compiled, err_msg=name)
    assert libm.power([[2.0], [3.0]], [1.0, 2.0]).tolist() == [[2.0, 4.0], [3.0, 9.0]]  # broadcast
    np.testing.assert_array_equal(libm.logaddexp([-math.inf, 0.0, 1000.0], [-math.inf, 0.0, 0.0]),
                                  [-math.inf, math.log(2.0), 1000.0])


#: NumPy functions whose results depend on the SIMD level (or, for the BLAS ones, on the CPU's kernel).
CPU_DEPENDENT = {"exp", "exp2", "expm1", "log", "log2", "log10", "log1p", "power", "float_power", "tan", "arcsin",
                 "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh", "arcsinh", "arccosh", "arctanh", "cbrt",
                 "logaddexp", "logaddexp2", "dot", "matmul", "einsum", "inner", "vdot", "linalg"}


def _numpy_names(path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "np":
            if node.attr in CPU_DEPENDENT:
                yield node.lineno, node.attr
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.MatMult):
            yield node.lineno, "@"


def test_no_module_that_computes_loop_inputs_calls_numpys_cpu_dependent_functions():
    """A static guard for the dynamic test above: the modules whose numbers reach the loop (references,
    the water, expressions, the exogenous rows, campaign designs, sensitivities, objectives) take their
    elementary functions from auvsim.libm.  (np.linalg.norm with an axis sums in order: allowed.)"""
    modules = [*PACKAGE.glob("signals/*.py"), *PACKAGE.glob("scenario/*.py"), *PACKAGE.glob("plants/*.py"),
               PACKAGE / "core" / "exogenous.py", PACKAGE / "tune" / "objectives.py", PACKAGE / "tune" / "sensitivity.py",
               PACKAGE / "campaign" / "spec.py", PACKAGE / "campaign" / "design.py"]
    found = []
    for path in modules:
        for line, attr in _numpy_names(path):
            source = path.read_text().splitlines()[line - 1]
            if attr == "linalg" and "axis=" in source:
                continue
            found.append(f"{path.relative_to(PACKAGE)}:{line}: np.{attr}")
    assert len(modules) >= 8
    assert not found, "use auvsim.libm (or a sum in order) instead:\n" + "\n".join(found)
