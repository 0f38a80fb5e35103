"""Runs in SIMD lanes: a CasADi SX function written as C that evaluates it for ``LANES`` independent inputs at
once, one run per lane (issue 26; the batch counterpart of the tangent kernels of ``derivation/tangent_c.py``).

:func:`lane_source` walks the function's SX algorithm and writes each operation on vectors of ``LANES``
doubles (GCC's vector extension), so that one call advances ``LANES`` runs (different states, parameters,
exogenous rows) through the same operations.  Every lane must give the bits of CasADi's scalar C
(``derivation/c_source.py``) for its inputs, so each operation is the scalar code's on that lane:

- ``+ - * /``, negation, ``2 x`` and ``x x`` are IEEE operations, exactly rounded on vectors as on scalars:
  one vector operation for all lanes; so are comparisons and logic (1 or 0, C's truth), CasADi's ``if_else``
  selection ``c ? x : 0`` (a mask) and ``fabs`` (the sign bit cleared);
- so is ``sqrt`` (exactly rounded: one vector instruction in the AVX2 build), and so are the C library's
  ``fmax`` and ``fmin``, written as the selections glibc makes (signed zeros and NaNs included);
- the other functions of the C library (sin, cos, atan, atan2, exp, pow, ...) are called lane by lane, as the
  scalar code calls them: a transcendental function is not exactly rounded, and a vector implementation would
  give other last bits.

The inputs and outputs are interleaved: entry ``j`` of lane ``l`` of an input is ``in[j][l]``, one vector per
entry.  With ``-ffp-contract=off`` nothing is fused, as in the scalar kernels.  :data:`BUILDS` are those of
the tangent kernels: AVX2 on all lanes at once, or the baseline in passes over halves.
"""

from __future__ import annotations

import casadi as ca

from . import c_source
from .c_source import c_literal
from .tangent_c import _LINEAR, BUILDS, LANES, VECTOR_TYPE

#: Operations on whole vectors (exactly rounded per lane); {0}, {1}: the operands.
VECTOR = {
    **_LINEAR,  # the tangent kernels' operations: + - * /, negation, 2 x
    ca.OP_SQ: "{0} * {0}",
    # exact on vectors as CasADi's scalar C: comparisons and logic give 1 or 0 (C's truth: nonzero, NaN too);
    # c ? x : 0 keeps x's bits or gives +0; fabs clears the sign bit
    ca.OP_LT: "AUVSIM_TRUTH({0} < {1})", ca.OP_LE: "AUVSIM_TRUTH({0} <= {1})",
    ca.OP_EQ: "AUVSIM_TRUTH({0} == {1})", ca.OP_NE: "AUVSIM_TRUTH({0} != {1})",
    ca.OP_NOT: "AUVSIM_TRUTH({0} == 0)",
    ca.OP_AND: "AUVSIM_TRUTH(({0} != 0) & ({1} != 0))", ca.OP_OR: "AUVSIM_TRUTH(({0} != 0) | ({1} != 0))",
    ca.OP_IF_ELSE_ZERO: "(AUVSIM_V)((AUVSIM_M){1} & ({0} != 0))",
    ca.OP_FABS: "(AUVSIM_V)((AUVSIM_M){0} & AUVSIM_MB(0x7fffffffffffffffLL))",
    # sqrt is exactly rounded (IEEE 754), on vectors as on scalars: the scalar code's sqrtsd and a vector
    # square root give the same bits, NaN included (AUVSIM_SQRT: one instruction in the AVX2 build)
    ca.OP_SQRT: "AUVSIM_SQRT({0})",
    # the C library's fmax and fmin as glibc (2.36, x86-64) computes them: fmax(a, b) = a > b or b is NaN ? a : b,
    # fmin(a, b) = a < b or b is NaN ? a : b (fmax(+0, -0) = -0; of two NaNs the first); tests/test_lanes.py
    # holds both against the C library on signed zeros, infinities and NaNs
    ca.OP_FMAX: "AUVSIM_SELECT(({0} > {1}) | ({1} != {1}), {0}, {1})",
    ca.OP_FMIN: "AUVSIM_SELECT(({0} < {1}) | ({1} != {1}), {0}, {1})",
}
#: Operations lane by lane, as CasADi's scalar C writes them ({0}, {1}: the operands' lanes).
LANEWISE = {
    ca.OP_SIN: "sin({0})", ca.OP_COS: "cos({0})", ca.OP_TAN: "tan({0})", ca.OP_ATAN: "atan({0})",
    ca.OP_ASIN: "asin({0})", ca.OP_ACOS: "acos({0})", ca.OP_EXP: "exp({0})", ca.OP_LOG: "log({0})",
    ca.OP_TANH: "tanh({0})", ca.OP_SINH: "sinh({0})",
    ca.OP_COSH: "cosh({0})", ca.OP_FLOOR: "floor({0})", ca.OP_CEIL: "ceil({0})", ca.OP_INV: "1./{0}",
    ca.OP_SIGN: "({0}<0 ? -1 : {0}>0 ? 1 : {0})",
    ca.OP_ATAN2: "atan2({0}, {1})", ca.OP_POW: "pow({0}, {1})", ca.OP_CONSTPOW: "pow({0}, {1})",
    ca.OP_FMOD: "fmod({0}, {1})",
}


#: The variants whose closed-loop step is generated in lanes into the extension (generated/auvsim_lanes_<variant>.c;
#: auvsim.core.lanes runs their metrics-only runs 4 at a time): the paper's remedied law with both regulators (the
#: robustness campaign, the bio/linear comparison), its ocean loop, and the REMUS 100 on its fins.  Each adds
#: 2-7 s of compiler CPU (docs/performance.md); a campaign of any other variant runs its runs one by one.
LANES_VARIANTS = ("remedy_bio", "remedy_bio_ocean", "remedy_linear", "remus100_fins_remedy_bio")
#: The header of every lanes step and the X-macro over LANES_VARIANTS.
LANES_HEADER = "auvsim_lanes"


def source_name(variant):
    """The generated C file (without suffix) of one variant's lanes step."""
    return f"{LANES_HEADER}_{variant}"


def generated_files(functions):
    """``{file name: bytes}`` of the lanes steps of :data:`LANES_VARIANTS` (``functions``: each variant's CasADi
    functions by kind, as derivation.codegen builds them) and of their header ``auvsim_lanes.h``."""
    files = {}
    lines = ["/* Generated by derivation/lanes_c.py: do not edit. The lanes step of every variant in LANES_VARIANTS",
             " * (auvsim_<variant>_step_lanes_generic / _avx2) and an X-macro over them. */",
             f"#ifndef {LANES_HEADER.upper()}_H", f"#define {LANES_HEADER.upper()}_H"]
    for variant in LANES_VARIANTS:
        step = functions[variant]["step"]
        base = source_name(variant)
        source, header = lane_source({f"{step.name()}_lanes": step}, base)
        files[f"{base}.c"], files[f"{base}.h"] = source.encode(), header.encode()
        lines.append(f'#include "{base}.h"')
    lines += ["#define AUVSIM_LANES_VARIANTS(X) \\"] + [f"    X({v}) \\" for v in LANES_VARIANTS]
    lines += ["", "#endif", ""]
    files[f"{LANES_HEADER}.h"] = "\n".join(lines).encode()
    return files


class LaneError(ValueError):
    """An operation the lane writer does not know (add it with the scalar C CasADi gives it)."""


def _sincos_pairs(f):
    """``{cos instruction: sin instruction}`` where the sine and the cosine of one value are both computed (the
    value's slot not written between them): C's sincos gives both at once, as GCC makes of such a pair in the
    scalar kernels (glibc's sincos gives the bits of its sin and cos)."""
    pairs, open_sin = {}, {}  # slot of the argument -> the sin instruction reading it
    for k in range(f.n_instructions()):
        op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_COS and ins[0] in open_sin:
            pairs[k] = open_sin.pop(ins[0])
        elif op == ca.OP_SIN and ins[0] not in open_sin:
            open_sin[ins[0]] = k
        if op != ca.OP_OUTPUT:
            for slot in outs:  # a slot written: a sin of its old value pairs with no later cos
                open_sin.pop(slot, None)
    return pairs


def lane_body(f):
    """The C statements of ``f`` on vectors (see the module's docstring), reading ``in[i][j]`` and writing
    ``out[o][j]`` (``AUVSIM_V`` vectors); returns (body, counts of vector and lanewise operations)."""
    c_source.check_dense(f, LaneError)
    lines, slots = [], set()
    counts = {"vector": 0, "lanewise": 0}
    pending = _sincos_pairs(f)  # cos instruction -> the sin instruction that computes it with sincos
    for k in range(f.n_instructions()):
        op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if k in pending.values():  # a sin whose cos comes later: both by one sincos per lane
            lines.append(f"  for (int l = 0; l < AUVSIM_W; l++) sincos(w{ins[0]}[l], &w{outs[0]}[l], &c{k}[l]);")
            lines.append(f"  /* c{k}: cos(w{ins[0]}) of instruction {k} */")
            slots.add(outs[0])
            counts["lanewise"] += 1
            continue
        if k in pending:
            lines.append(f"  w{outs[0]} = c{pending[k]};")
            slots.add(outs[0])
            continue
        if op == ca.OP_INPUT:
            i, el = ins
            lines.append(f"  w{outs[0]} = in{i}[AUVSIM_AT({el})];")
            slots.add(outs[0])
        elif op == ca.OP_OUTPUT:
            o, el = outs
            lines.append(f"  out{o}[AUVSIM_AT({el})] = w{ins[0]};")
        elif op == ca.OP_CONST:
            lines.append(f"  w{outs[0]} = AUVSIM_B({c_literal(f.instruction_constant(k))});")
            slots.add(outs[0])
        elif op in VECTOR:
            lines.append(f"  w{outs[0]} = " + VECTOR[op].format(*(f"w{i}" for i in ins)) + ";")
            slots.add(outs[0])
            counts["vector"] += 1
        elif op in LANEWISE:
            operands = [f"w{i}[l]" for i in ins]
            lines.append(f"  for (int l = 0; l < AUVSIM_W; l++) w{outs[0]}[l] = " + LANEWISE[op].format(*operands)
                         + ";")
            slots.add(outs[0])
            counts["lanewise"] += 1
        else:
            raise LaneError(f"{f.name()}: operation {op} at instruction {k} has no lane form")
    declarations = ["  AUVSIM_V " + ", ".join(f"w{s}" for s in sorted(slots)[i:i + 16]) + ";"
                    for i in range(0, len(slots), 16)]
    if pending:
        declarations.append("  AUVSIM_V " + ", ".join(f"c{k}" for k in sorted(pending.values())) + ";")
    return "\n".join(declarations + lines), counts


def signature(name, f, suffix):
    """The C prototype of one build of a lane function: its inputs and outputs as arrays of vectors."""
    ins = ", ".join(f"const {VECTOR_TYPE} *restrict arg{i}" for i in range(f.n_in()))
    outs = ", ".join(f"{VECTOR_TYPE} *restrict res{o}" for o in range(f.n_out()))
    return f"void {name}_{suffix}({ins}, {outs})"


def lane_source(functions, base):
    """The C source and header (str) of lane versions of the CasADi SX ``functions`` (``{name: Function}``),
    each in the builds of :data:`BUILDS` (``<name>_avx2`` where the compiler targets x86-64, and
    ``<name>_generic``), for the files ``base``.c and ``base``.h."""
    guard = base.upper() + "_H"
    header = ["/* Generated by derivation/lanes_c.py: do not edit. */", f"#ifndef {guard}", f"#define {guard}",
              f"#define AUVSIM_LANES {LANES}",
              "#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))",
              "#define AUVSIM_HAVE_AVX2 1", "#else", "#define AUVSIM_HAVE_AVX2 0", "#endif",
              "#ifndef AUVSIM_LANES_TYPE_DEFINED", "#define AUVSIM_LANES_TYPE_DEFINED",
              f"typedef double {VECTOR_TYPE} __attribute__((vector_size({8 * LANES}), may_alias));",
              f"typedef double {VECTOR_TYPE}_half __attribute__((vector_size({4 * LANES}), may_alias));",
              "#endif",
              "#ifndef AUVSIM_LANES_MASK_DEFINED", "#define AUVSIM_LANES_MASK_DEFINED",
              f"typedef long long {VECTOR_TYPE}_mask __attribute__((vector_size({8 * LANES}), may_alias));",
              f"typedef long long {VECTOR_TYPE}_half_mask __attribute__((vector_size({4 * LANES}), may_alias));",
              "#endif"]
    bodies = {}
    for name, f in functions.items():
        bodies[name], counts = lane_body(f)
        header.append(f"/* {name}: {f.n_in()} inputs, {f.n_out()} outputs; {counts['vector']} vector and "
                      f"{counts['lanewise']} lane-by-lane operations */")
        header.append(signature(name, f, "generic") + ";")
        header += ["#if AUVSIM_HAVE_AVX2", signature(name, f, "avx2") + ";", "#endif"]
    header += ["#endif", ""]
    source = ["/* Generated by derivation/lanes_c.py: do not edit. */", "#include <math.h>", f'#include "{base}.h"',
              "void sincos(double, double *, double *); /* the C library's (a GNU extension; not in C99) */",
              f"static inline {VECTOR_TYPE}_half auvsim_sqrt_half({VECTOR_TYPE}_half x) {{",
              f"  for (int l = 0; l < {LANES // 2}; l++) x[l] = sqrt(x[l]);", "  return x;", "}", ""]
    for build, (vector, passes) in BUILDS.items():
        if build == "avx2":
            source.append("#if AUVSIM_HAVE_AVX2")
        lanes = ", ".join(["(x)"] * (LANES // passes))
        source += [f"#define AUVSIM_V {vector}", f"#define AUVSIM_M {vector}_mask", f"#define AUVSIM_W {LANES // passes}",
                   f"#define AUVSIM_AT(i) ({passes} * (i))", f"#define AUVSIM_B(x) (({vector}){{{lanes}}})",
                   f"#define AUVSIM_MB(x) ((AUVSIM_M){{{lanes}}})",
                   "#define AUVSIM_TRUTH(mask) __builtin_convertvector(-(mask), AUVSIM_V)",
                   "#define AUVSIM_SELECT(mask, a, b) ((AUVSIM_V)(((mask) & (AUVSIM_M)(a)) | (~(mask) & (AUVSIM_M)(b))))",
                   "#define AUVSIM_SQRT(x) " + ("__builtin_ia32_sqrtpd256(x)" if build == "avx2" else "auvsim_sqrt_half(x)"),
                   ""]
        for name, f in functions.items():
            if build == "avx2":
                source.append('__attribute__((target("avx2")))')
            source.append(signature(name, f, build) + " {")
            indent = "  "
            if passes > 1:
                source.append(f"  for (int pass = 0; pass < {passes}; pass++) {{")
                indent = "    "
            offset = " + pass" if passes > 1 else ""
            source += [f"{indent}const {vector} *restrict in{i} = (const {vector} *)arg{i}{offset};"
                       for i in range(f.n_in())]
            source += [f"{indent}{vector} *restrict out{o} = ({vector} *)res{o}{offset};" for o in range(f.n_out())]
            source += [indent[2:] + line for line in bodies[name].splitlines()]
            if passes > 1:
                source.append("  }")
            source += ["}", ""]
        source += ["#undef AUVSIM_V", "#undef AUVSIM_M", "#undef AUVSIM_W", "#undef AUVSIM_AT", "#undef AUVSIM_B",
                   "#undef AUVSIM_MB", "#undef AUVSIM_TRUTH", "#undef AUVSIM_SELECT", "#undef AUVSIM_SQRT"]
        if build == "avx2":
            source.append("#endif")
        source.append("")
    return "\n".join(source), "\n".join(header)
