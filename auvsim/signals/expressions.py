"""Expressions of time from user text, parsed without evaluating anything.

Scenario and campaign files are shared between people and shipped to
cluster workers, so the text of an expression (``x = "100*sin(0.01*t)"``)
must never reach ``eval``: not Python's, not SymPy's ``parse_expr`` (which
calls ``eval``).  :func:`parse` reads the text with :func:`ast.parse` (which
only builds a syntax tree), checks every node against a whitelist, and
builds the SymPy expression itself, node by node.

Allowed: numeric literals (int or float), the variable ``t`` (or the
variables a caller names), the constant ``pi``, ``+ - * / **``, unary ``+ -``,
parentheses and calls of the functions in :data:`FUNCTIONS` with positional
arguments.  Everything else (attribute access, subscripts, lambdas,
comprehensions, keyword arguments, strings, comparisons, any other name) is
an :class:`ExpressionError`.  The text, the number of nodes, the nesting
depth and the exponents are bounded (:data:`LIMITS`), so that no expression
can make SymPy's differentiation or the evaluation explode.
"""

from __future__ import annotations

import ast
import math
import sys

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from .. import libm

#: Function name -> (SymPy function, number of arguments).
FUNCTIONS = {
    "sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1),
    "asin": (sp.asin, 1), "acos": (sp.acos, 1), "atan": (sp.atan, 1), "atan2": (sp.atan2, 2),
    "sinh": (sp.sinh, 1), "cosh": (sp.cosh, 1), "tanh": (sp.tanh, 1),
    "exp": (sp.exp, 1), "log": (sp.log, 1), "sqrt": (sp.sqrt, 1),
}
#: Named constants.
CONSTANTS = {"pi": sp.pi}
#: Bounds on the text and its tree.
LIMITS = {"characters": 500, "nodes": 200, "depth": 30, "exponent": 8.0, "literal": 1e12}

_BINARY = {ast.Add: sp.Add, ast.Sub: lambda a, b: a - b, ast.Mult: sp.Mul, ast.Div: lambda a, b: a / b,
           ast.Pow: sp.Pow}
_UNARY = {ast.UAdd: lambda a: a, ast.USub: lambda a: -a}
_OPERATOR_TEXT = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitAnd: "&", ast.BitOr: "|",
                  ast.BitXor: "^", ast.LShift: "<<", ast.RShift: ">>", ast.Not: "not", ast.Invert: "~"}


class ExpressionError(ValueError):
    """The text is not an allowed expression; the message says what is wrong."""


def describe_grammar(variables=("t",)):
    """One line listing what an expression may contain (for error messages and docs)."""
    return (f"numbers, {', '.join(variables)}, pi, + - * / ** (exponents up to {LIMITS['exponent']:g} in size), "
            f"parentheses and {', '.join(FUNCTIONS)}")


def parse(text, variables=("t",)):
    """Parse ``text`` into a SymPy expression of the real symbols ``variables``.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"100*sin(0.01*t)"``.
    variables : tuple of str
        The names the expression may use (default: ``t`` only).

    Returns
    -------
    sympy.Expr

    Raises
    ------
    ExpressionError
        For anything outside the grammar or the limits.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expected a string, got {type(text).__name__} {text!r}")
    if len(text) > LIMITS["characters"]:
        raise ExpressionError(f"is {len(text)} characters long; at most {LIMITS['characters']} are allowed")
    if not text.strip():
        raise ExpressionError("is empty")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"is not a valid expression ({exc.msg} at column {exc.offset})") from None
    nodes = sum(1 for _ in ast.walk(tree))
    if nodes > LIMITS["nodes"]:
        raise ExpressionError(f"has {nodes} syntax nodes; at most {LIMITS['nodes']} are allowed")
    symbols = {name: sp.Symbol(name, real=True) for name in variables}
    expr = _Builder(symbols, variables).build(tree.body, 0)
    check_finite(expr)
    return expr


#: What a compiled expression calls: the C library's functions (:mod:`auvsim.libm`), whatever the CPU.
_NAMESPACE = {"sin": libm.sin, "cos": libm.cos, "tan": libm.tan, "arcsin": libm.arcsin, "arccos": libm.arccos,
              "arctan": libm.arctan, "arctan2": libm.arctan2, "sinh": libm.sinh, "cosh": libm.cosh,
              "tanh": libm.tanh, "exp": libm.exp, "log": libm.log, "power": libm.power, "sqrt": np.sqrt}


class _LibmPrinter(NumPyPrinter):
    """NumPy code in which every power is the C library's ``pow``, except the exactly rounded ones that
    NumPy's ``**`` also computes exactly (squares, reciprocals, square roots)."""

    def _print_Pow(self, expr, rational=False):
        base, exponent = expr.as_base_exp()
        b = self._print(base)
        value = float(exponent) if exponent.is_number else None
        if value == 2.0:
            return f"({b})*({b})"
        if value == -1.0:
            return f"1.0/({b})"
        if value == 0.5:
            return f"sqrt({b})"
        return f"power({b}, {self._print(sp.Float(exponent))})"


def to_numpy(expr, variables=("t",)):
    """A function of arrays computing ``expr`` (of the real symbols ``variables``) with the C library's
    elementary functions (:mod:`auvsim.libm`), so that its values do not depend on the CPU's SIMD level.

    >>> f = to_numpy(parse("exp(-t) * t**3"))
    >>> float(f(np.array([2.0]))[0]) == math.exp(-2.0) * math.pow(2.0, 3.0)
    True
    """
    symbols = [sp.Symbol(name, real=True) for name in variables]
    printer = _LibmPrinter({"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": False})
    return sp.lambdify(symbols, expr, modules=[_NAMESPACE], printer=printer)


#: The largest double: a constant beyond it is refused as it is built.
DOUBLE_MAX = sys.float_info.max


#: Seconds SymPy may take to prove an expression continuous (a tan of exp(t) has millions of poles to list).
CONTINUITY_DEADLINE_S = 2.0


class _Deadline(BaseException):
    """Raised by the alarm into SymPy (a BaseException: SymPy's ``except Exception`` must not swallow it)."""


def discontinuity(expr, t0, t1, variable="t", deadline_s=None):
    """Where ``expr`` (of the real symbol ``variable``) is not continuous on ``[t0, t1]``: a text naming the
    first such time (a pole, a jump, the edge of its domain), or None when SymPy proves it continuous there,
    or cannot decide within ``deadline_s`` (default :data:`CONTINUITY_DEADLINE_S`, read at the call; then the
    check grid of the scenario is what remains).

    A pole between two points of any grid is found: ``tan(t)`` on [0, 2] s has one at pi/2.  The deadline
    is an interval timer, so it holds in the main thread only, and only where the caller runs no timer of its
    own; elsewhere (a campaign's worker thread, under a watchdog) the check is left to the grid and the scan.
    """
    import signal  # noqa: PLC0415
    import threading  # noqa: PLC0415

    from sympy.calculus.util import continuous_domain  # noqa: PLC0415

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        return None
    if signal.getitimer(signal.ITIMER_REAL)[0] > 0 or signal.getsignal(signal.SIGALRM) not in (
            signal.SIG_DFL, signal.SIG_IGN, None):
        return None  # the caller's own alarm (a watchdog) is left alone: the grid and the scan remain
    symbol = sp.Symbol(variable, real=True)
    interval = sp.Interval(float(t0), float(t1))
    deadline_s = CONTINUITY_DEADLINE_S if deadline_s is None else deadline_s

    active = [True]

    def expired(signum, frame):
        if active[0]:
            raise _Deadline

    previous = signal.signal(signal.SIGALRM, expired)
    # Repeating: one alarm can be swallowed (mpmath's from_float has a bare ``except:``, and an alarm that
    # lands in it was lost, and SymPy ran on for minutes); the next, 0.1 s later, ends the proof.
    signal.setitimer(signal.ITIMER_REAL, deadline_s, 0.1)
    try:
        try:
            domain = continuous_domain(expr, symbol, interval)
            missing = interval - domain
            first = None if missing.is_empty else float(missing.inf)
        finally:
            active[0] = False
            signal.setitimer(signal.ITIMER_REAL, 0)
    except (_Deadline, NotImplementedError, ValueError, TypeError, AttributeError, RecursionError):
        return None
    finally:
        active[0] = False
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    if first is None:
        return None
    return f"is not continuous at t = {first:.6g} s (a pole, a jump or the edge of its domain)"


def check_finite(expr):
    """Raise :class:`ExpressionError` if ``expr`` contains an infinity, NaN or an imaginary number
    (``1/0``, ``sqrt(-1)``, ``acos(2)``)."""
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        raise ExpressionError("is not finite (a division by zero or an infinite value)")
    imaginary = expr.has(sp.I)
    if not imaginary and not expr.free_symbols:  # a constant such as acos(2) stays unevaluated
        imaginary = complex(sp.N(expr)).imag != 0
    if imaginary:
        raise ExpressionError("is not real (a root or logarithm of a negative number, or acos/asin beyond 1)")


class _Builder:
    def __init__(self, symbols, variables):
        self.symbols, self.variables = symbols, variables

    def fail(self, what):
        raise ExpressionError(f"{what} is not allowed; allowed: {describe_grammar(self.variables)}")

    def build(self, node, depth):
        if depth > LIMITS["depth"]:
            raise ExpressionError(f"is nested more than {LIMITS['depth']} levels deep")
        if isinstance(node, ast.Constant):
            return self.literal(node.value)
        if isinstance(node, ast.Name):
            if node.id in self.symbols:
                return self.symbols[node.id]
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            if node.id in FUNCTIONS:
                self.fail(f"the function name {node.id!r} without a call")
            self.fail(f"the name {node.id!r}")
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            if op not in _BINARY:
                self.fail(f"the operator {_OPERATOR_TEXT.get(op, op.__name__)!r}")
            left = self.build(node.left, depth + 1)
            if op is ast.Pow:
                return self.bounded(self.power(left, self.exponent(node.right, depth + 1)))
            return self.bounded(_BINARY[op](left, self.build(node.right, depth + 1)))
        if isinstance(node, ast.UnaryOp):
            op = type(node.op)
            if op not in _UNARY:
                self.fail(f"the operator {_OPERATOR_TEXT.get(op, op.__name__)!r}")
            return self.bounded(_UNARY[op](self.build(node.operand, depth + 1)))
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        self.fail(_describe_node(node))

    def literal(self, value):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"the literal {value!r} ({type(value).__name__})")
        if not math.isfinite(value) or abs(value) > LIMITS["literal"]:
            raise ExpressionError(f"the number {value!r} is beyond +-{LIMITS['literal']:g}")
        return sp.Integer(value) if isinstance(value, int) else sp.Float(value)

    def exponent(self, node, depth):
        value = self.build(node, depth)
        if value.free_symbols:
            self.fail("an exponent that depends on a variable")
        number = float(value)
        if not math.isfinite(number) or abs(number) > LIMITS["exponent"]:
            raise ExpressionError(f"the exponent {number:g} is beyond +-{LIMITS['exponent']:g}")
        return value

    def bounded(self, value):
        """``value``; a constant beyond the doubles' range is refused as it is built: SymPy's numbers have no
        range, and a function of one such (sinh(sinh(1e300))) made mpmath compute ln 2 to 1e299 bits."""
        if value.free_symbols or not value.is_number:
            return value
        try:
            number = sp.N(value, 17)
            beyond = bool(number.is_real) and abs(number) > DOUBLE_MAX
        except (TypeError, ValueError, ArithmeticError):  # zoo, nan: refused by check_finite
            return value
        if beyond:
            text = sp.sstr(value)
            raise ExpressionError(f"the constant {text if len(text) <= 30 else text[:27] + '...'} is beyond "
                                  f"+-{DOUBLE_MAX:.3g}")
        return value

    def power(self, base, exponent):
        """``base ** exponent``; a constant beyond +-1e308 is refused before SymPy computes it exactly (an
        integer tower such as ((9**8)**8)**8... has about a billion digits ten levels up)."""
        if not base.free_symbols:
            try:
                size = abs(complex(sp.N(base, 17)))
            except (TypeError, ValueError):  # zoo, nan: refused by check_finite
                size = 0.0
            if 0 < size < math.inf and float(exponent) * math.log10(size) > 308:
                text = sp.sstr(base)
                text = text if len(text) <= 30 else text[:27] + "..."
                raise ExpressionError(f"the constant {text} ** {float(exponent):g} is beyond +-1e308")
        return sp.Pow(base, exponent)

    def call(self, node, depth):
        if not isinstance(node.func, ast.Name):
            self.fail(f"calling {_describe_node(node.func)}")
        name = node.func.id
        if name not in FUNCTIONS:
            self.fail(f"the function {name!r}")
        if node.keywords:
            self.fail(f"a keyword argument to {name}")
        if any(isinstance(a, ast.Starred) for a in node.args):
            self.fail(f"a starred argument to {name}")
        function, arity = FUNCTIONS[name]
        if len(node.args) != arity:
            raise ExpressionError(f"{name} takes {arity} argument{'s' if arity > 1 else ''}, got {len(node.args)}")
        args = [self.build(a, depth + 1) for a in node.args]
        try:
            value = function(*args)
        except (TypeError, ValueError, ArithmeticError) as exc:  # SymPy refusing the arguments
            raise ExpressionError(f"{name}{tuple(args)} cannot be formed ({exc})") from None
        check_finite(value)  # as it is built, so that no later function sees an imaginary argument
        return self.bounded(value)


def _describe_node(node):
    kinds = {ast.Attribute: "attribute access", ast.Subscript: "a subscript", ast.Lambda: "a lambda",
             ast.ListComp: "a comprehension", ast.SetComp: "a comprehension", ast.DictComp: "a comprehension",
             ast.GeneratorExp: "a comprehension", ast.Compare: "a comparison", ast.BoolOp: "and/or",
             ast.IfExp: "a conditional expression", ast.List: "a list", ast.Tuple: "a tuple",
             ast.Dict: "a dict", ast.Set: "a set", ast.JoinedStr: "an f-string", ast.NamedExpr: "an assignment",
             ast.Await: "await", ast.Yield: "yield", ast.Starred: "a starred expression"}
    return kinds.get(type(node), type(node).__name__)
