"""Elementary functions of arrays computed by the C library, whatever the CPU's SIMD level.

NumPy computes ``np.exp``, ``np.log``, ``np.power``, ``np.tan``, ``np.arctan``, ... with
implementations it chooses by the CPU's SIMD extensions: with AVX-512 they give other last bits
than with AVX2 (``NPY_DISABLE_CPU_FEATURES`` switches them).  The compiled loop computes its own
transcendental functions with the C library (libm), so a number that enters it from NumPy would
make a run depend on the CPU.  Every exogenous row, parameter and design value that needs one of
these functions takes it from here instead: the C library's function applied elementwise
(``auvsim._libm``, or Python's :mod:`math`, which calls the same functions, where the extension is
not built).  Sums, products, quotients and ``np.sqrt`` are exactly rounded and stay NumPy's.
README ("Same bits everywhere") states what this promises.

Each function takes array_like arguments (broadcast against each other) and returns a new float64
array of their broadcast shape.

Examples
--------
>>> from auvsim import libm
>>> float(libm.exp(0.0)), libm.power([2.0, 3.0], 2.0).tolist()
(1.0, [4.0, 9.0])
"""

from __future__ import annotations

import math

import numpy as np

try:
    from ._libm import apply as _compiled
except ImportError:  # a clone's source folder: the same C functions through Python's math module
    _compiled = None

#: name -> the Python math function that calls the same C function (for the fallback), and its arity.
_FUNCTIONS = {
    "exp": (math.exp, 1), "log": (math.log, 1), "log1p": (math.log1p, 1), "expm1": (math.expm1, 1),
    "sin": (math.sin, 1), "cos": (math.cos, 1), "tan": (math.tan, 1), "asin": (math.asin, 1),
    "acos": (math.acos, 1), "atan": (math.atan, 1), "sinh": (math.sinh, 1), "cosh": (math.cosh, 1),
    "tanh": (math.tanh, 1), "pow": (math.pow, 2), "atan2": (math.atan2, 2),
}


def compiled():
    """True when the functions run in the compiled helper (``auvsim._libm``)."""
    return _compiled is not None


def _python(name, *args):
    """The C function through :mod:`math`, with the IEEE results where Python raises instead."""
    f = _FUNCTIONS[name][0]
    try:
        return f(*args)
    except OverflowError:  # exp, expm1, sinh, cosh, pow beyond the largest double
        if name == "pow":
            return math.copysign(math.inf, args[0]) if float(args[1]).is_integer() and args[1] % 2 else math.inf
        return math.copysign(math.inf, args[0]) if name == "sinh" else math.inf
    except ValueError:  # outside the domain (log of a negative number, acos(2)), or a pole
        if name in ("log", "log1p") and args[0] == (0.0 if name == "log" else -1.0):
            return -math.inf
        if name == "pow" and args[0] == 0.0 and args[1] < 0:  # C99 F.9.4.4: -0.0 to an odd negative power is -inf
            odd = float(args[1]).is_integer() and args[1] % 2 == 1
            return math.copysign(math.inf, args[0]) if odd else math.inf
        return math.nan


def _apply(name, *args):
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).reshape(-1) for a in arrays]
    out = np.empty(flat[0].size)
    if _compiled is not None:
        _compiled(name, out, *flat)
    else:
        for i, values in enumerate(zip(*flat)):
            out[i] = _python(name, *values)
    return out.reshape(shape)


def exp(x):
    """e**x (C ``exp``)."""
    return _apply("exp", x)


def log(x):
    """Natural logarithm (C ``log``)."""
    return _apply("log", x)


def log1p(x):
    """log(1 + x) (C ``log1p``)."""
    return _apply("log1p", x)


def expm1(x):
    """exp(x) - 1 (C ``expm1``)."""
    return _apply("expm1", x)


def sin(x):
    """Sine (C ``sin``)."""
    return _apply("sin", x)


def cos(x):
    """Cosine (C ``cos``)."""
    return _apply("cos", x)


def tan(x):
    """Tangent (C ``tan``)."""
    return _apply("tan", x)


def arcsin(x):
    """Inverse sine (C ``asin``)."""
    return _apply("asin", x)


def arccos(x):
    """Inverse cosine (C ``acos``)."""
    return _apply("acos", x)


def arctan(x):
    """Inverse tangent (C ``atan``)."""
    return _apply("atan", x)


def arctan2(y, x):
    """Angle of (x, y) (C ``atan2(y, x)``)."""
    return _apply("atan2", y, x)


def sinh(x):
    """Hyperbolic sine (C ``sinh``)."""
    return _apply("sinh", x)


def cosh(x):
    """Hyperbolic cosine (C ``cosh``)."""
    return _apply("cosh", x)


def tanh(x):
    """Hyperbolic tangent (C ``tanh``)."""
    return _apply("tanh", x)


def power(x, y):
    """x**y (C ``pow``): NumPy's ``**`` on arrays takes its own pow for any exponent but 2, 0.5 and -1."""
    return _apply("pow", x, y)


def logaddexp(a, b):
    """log(exp(a) + exp(b)) without overflow: max(a, b) + log1p(exp(-|a - b|)); -inf when both are."""
    a, b = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    top = np.maximum(a, b)
    with np.errstate(invalid="ignore"):
        gap = -np.abs(a - b)
    out = top + log1p(exp(np.where(np.isnan(gap), -np.inf, gap)))
    return np.where(np.isneginf(top), -np.inf, out)
