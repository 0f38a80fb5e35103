"""Forward-mode tangents in SIMD lanes: a one-direction CasADi JVP split into a nominal part and a
tangent part (docs/tuning.md §9).

A forward-mode derivative ``f(x, s) -> (y, dy)`` (``ca.jtimes`` with one direction; x the nominal
inputs, s the seeds) is linear in the seeds: every operation that depends on a seed is a sum,
difference, negation, or product or quotient with a value that does not.  :func:`split` walks
the function's SX algorithm once and separates it:

- the **nominal** part, a CasADi ``Function`` of the nominal inputs that returns the nominal
  outputs and the ``partials``, the seed-free values the tangent operations read (CasADi's code
  generator writes its C, as for every other kernel);
- the **tangent** part, C written here: the seed-dependent operations, in the algorithm's order,
  on vectors of doubles (GCC's vector extension), one direction per lane, reading the partials as
  scalars.  One call propagates ``LANES`` directions (:data:`BUILDS`: all at once with AVX2, or
  in passes over halves); the nominal part is computed once per step whatever the number of
  directions.

The nominal values are rebuilt with ``SX.unary``/``SX.binary``, which apply CasADi's
simplifications (x - x -> 0, x / x -> 1) again; give :func:`split` a function built with
``cse=True``, in which CSE has made them already, so that the rebuilt values are the function's own
(the tests compare the nominal kernels' outputs with the JVP's).

Each lane performs the operations of the one-direction function, in its order, on its operands,
so a lane's result is what the scalar JVP computes (with ``-ffp-contract=off``, nothing is fused).
Any other operation on a seed-dependent value (which a JVP cannot contain) stops the generation.
"""

from __future__ import annotations

import math

import casadi as ca

from .c_source import check_dense

#: Directions per vector (4 doubles: one AVX2 register, two SSE2 registers).
LANES = 4
#: The C vector type of the tangent kernels (defined in the generated source).
VECTOR_TYPE = "auvsim_lanes"

# C of the tangent operations; the operands are vectors (tangents) or scalars (partials, constants),
# which GCC's vector extension broadcasts.
_LINEAR = {
    ca.OP_ASSIGN: "{0}",
    ca.OP_ADD: "{0} + {1}",
    ca.OP_SUB: "{0} - {1}",
    ca.OP_MUL: "{0} * {1}",
    ca.OP_DIV: "{0} / {1}",
    ca.OP_NEG: "-{0}",
    ca.OP_TWICE: "AUVSIM_B(2.) * {0}",
}


class TangentError(ValueError):
    """The function is not linear in its seeds as a forward-mode derivative is."""


def _literal(value):
    if not math.isfinite(value):
        raise TangentError(f"a tangent operation reads the constant {value}, which C cannot spell")
    text = repr(float(value))
    return text if any(c in text for c in ".eEn") else text + "."


def split(f, seed_inputs, tangent_outputs, nominal_name, tangent_name):
    """Split the one-direction JVP ``f`` into its nominal CasADi function and its tangent C function.

    Parameters
    ----------
    f : casadi.Function (SX)
    seed_inputs : sequence of int
        Indices of the inputs that are seeds (the directions).
    tangent_outputs : sequence of int
        Indices of the outputs that are derivatives (linear in the seeds).
    nominal_name, tangent_name : str
        Names of the nominal CasADi function and of the C function.

    Returns
    -------
    nominal : casadi.Function
        The nominal inputs (in ``f``'s order) -> the other outputs, then ``partials``.
    tangent : dict
        ``name``, ``body`` (C statements; see :func:`c_source`), ``seeds`` (name, length),
        ``outputs`` (name, length), ``partials`` (count) and ``operations`` (vector operations).

    Notes
    -----
    This function is long because it is one pass over the JVP's SX algorithm: each instruction is
    classified (seed-free, or a linear operation on tangents) against the state the pass has built
    so far, and its two local helpers name the operands; apart, the pieces would share that state.
    """
    seed_inputs, tangent_outputs = tuple(seed_inputs), tuple(tangent_outputs)
    check_dense(f, TangentError)
    nominal_inputs = [i for i in range(f.n_in()) if i not in seed_inputs]
    symbols = {i: ca.SX.sym(f.name_in(i), f.numel_in(i)) for i in nominal_inputs}
    work = {}                # slot -> ("n", SX, key) or ("t", C operand)
    partials, partial_of = [], {}
    outputs = {o: [None] * f.numel_out(o) for o in range(f.n_out())}
    lines, used_slots, operations = [], set(), 0

    def scalar(entry):
        """A seed-free value as a C scalar: a literal or a partial."""
        expr = entry[1]
        if expr.is_constant():
            return _literal(float(expr))
        key = entry[2]
        if key not in partial_of:
            partial_of[key] = len(partials)
            partials.append(expr)
        return f"n[{partial_of[key]}]"

    def operand(entry):
        """An operand of a vector operation: a tangent, or a seed-free value broadcast to the lanes
        (explicitly: where double arithmetic is evaluated in long double, C refuses the implicit one)."""
        return entry[1] if entry[0] == "t" else f"AUVSIM_B({scalar(entry)})"

    def is_zero(entry):
        return entry[0] == "n" and entry[1].is_zero()

    for k in range(f.n_instructions()):
        op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_INPUT:
            i, el = ins
            work[outs[0]] = ("t", f"s{seed_inputs.index(i)}[AUVSIM_AT({el})]") if i in seed_inputs else \
                ("n", symbols[i][el], ("in", i, el))
        elif op == ca.OP_OUTPUT:
            o, el = outs
            entry = outputs[o][el] = work[ins[0]]
            if o in tangent_outputs:  # now: the slot may be reused by a later operation
                if entry[0] == "n" and not is_zero(entry):
                    raise TangentError(f"{f.name()}: output {f.name_out(o)}[{el}] is a seed-free nonzero value, "
                                       "which a derivative cannot be")
                value = entry[1] if entry[0] == "t" else "AUVSIM_ZERO"
                lines.append(f"  r{tangent_outputs.index(o)}[AUVSIM_AT({el})] = {value};")
        elif op == ca.OP_CONST:
            work[outs[0]] = ("n", ca.SX(f.instruction_constant(k)), ("const", k))
        else:
            if len(ins) not in (1, 2):
                raise TangentError(f"{f.name()}: operation {op} at instruction {k} has {len(ins)} operands")
            args = [work[i] for i in ins]
            kinds = [a[0] for a in args]
            if "t" not in kinds:
                sx = [a[1] for a in args]
                expr = ca.SX.unary(op, sx[0]) if len(sx) == 1 else ca.SX.binary(op, sx[0], sx[1])
                work[outs[0]] = ("n", expr, ("op", k))
                continue
            # linear in the seeds: sums and differences of tangents (a seed-free term would make the
            # operation affine), products with or quotients by a seed-free value, a seed-free condition
            additive = op in (ca.OP_ADD, ca.OP_SUB) and all(kind == "t" or is_zero(a) for kind, a in zip(kinds, args))
            scaled = (op == ca.OP_MUL and kinds != ["t", "t"]) or (op == ca.OP_DIV and kinds == ["t", "n"])
            if op == ca.OP_IF_ELSE_ZERO and kinds == ["n", "t"]:
                text = f"{scalar(args[0])} != 0 ? {args[1][1]} : AUVSIM_ZERO"
            elif additive or scaled or op in (ca.OP_NEG, ca.OP_TWICE, ca.OP_ASSIGN):
                text = _LINEAR[op].format(*(operand(a) for a in args))
            else:
                raise TangentError(f"{f.name()}: operation {op} at instruction {k} is not linear in the seeds")
            slot = outs[0]
            used_slots.add(slot)
            lines.append(f"  t{slot} = {text};")
            work[slot] = ("t", f"t{slot}")
            operations += 1

    nominal_out = []
    for o in range(f.n_out()):
        if o in tangent_outputs:
            continue
        if any(e[0] == "t" for e in outputs[o]):
            raise TangentError(f"{f.name()}: output {f.name_out(o)} depends on the seeds")
        nominal_out.append(ca.vertcat(*(e[1] for e in outputs[o])))
    names_out = [f.name_out(o) for o in range(f.n_out()) if o not in tangent_outputs] + ["partials"]
    nominal = ca.Function(nominal_name, [symbols[i] for i in nominal_inputs],
                          [*nominal_out, ca.vertcat(*partials) if partials else ca.SX(0, 1)],
                          [f.name_in(i) for i in nominal_inputs], names_out, {"cse": True})
    declarations = ["  AUVSIM_V " + ", ".join(f"t{s}" for s in sorted(used_slots)[i:i + 16]) + ";"
                    for i in range(0, len(used_slots), 16)]
    return nominal, {
        "name": tangent_name,
        "body": "\n".join(declarations + lines),
        "seeds": [(f.name_in(i), f.numel_in(i)) for i in seed_inputs],
        "outputs": [(f.name_out(o), f.numel_out(o)) for o in tangent_outputs],
        "partials": len(partials),
        "operations": operations,
    }


def signature(tangent, suffix):
    """The C prototype of one build of a tangent function: ``(partials, seeds, outputs)``, the seeds and
    outputs as vectors of ``LANES`` doubles."""
    return (f"void {tangent['name']}_{suffix}(const double *restrict n, const {VECTOR_TYPE} *const *restrict s_in, "
            f"{VECTOR_TYPE} *const *restrict r_out)")


#: The builds of every tangent function, with the C vector type of their operations and the number
#: of passes over a vector of LANES: AVX2 (x86-64 with GCC or Clang; chosen at run time by
#: auvsim/tune/_sensitivity.c) on all 4 lanes at once, and the baseline on 2 lanes at a time (SSE2 or
#: NEON registers; GCC splits wider vectors badly: 5.4x slower than AVX2 per call, against 1.9x on
#: halves). The lanes give the same bits in both builds.
BUILDS = {"avx2": (VECTOR_TYPE, 1), "generic": (f"{VECTOR_TYPE}_half", 2)}


def c_source(tangents, base):
    """The C source and header (str) of the tangent functions ``tangents`` (:func:`split`'s dicts),
    for the files ``base``.c and ``base``.h."""
    guard = base.upper() + "_H"
    header = [
        "/* Generated by derivation/tangent_c.py (through derivation/codegen.py): do not edit. */",
        f"#ifndef {guard}", f"#define {guard}",
        f"#define AUVSIM_LANES {LANES}",
        "#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))",
        "#define AUVSIM_HAVE_AVX2 1",
        "#else",
        "#define AUVSIM_HAVE_AVX2 0",
        "#endif",
        "#ifndef AUVSIM_LANES_TYPE_DEFINED", "#define AUVSIM_LANES_TYPE_DEFINED",
        f"typedef double {VECTOR_TYPE} __attribute__((vector_size({8 * LANES}), may_alias));",
        f"typedef double {VECTOR_TYPE}_half __attribute__((vector_size({4 * LANES}), may_alias));",
        "#endif",
    ]
    for t in tangents:
        header.append(f"/* {t['name']}: seeds {', '.join(f'{n} ({k})' for n, k in t['seeds'])}; outputs "
                      f"{', '.join(f'{n} ({k})' for n, k in t['outputs'])}; {t['partials']} partials */")
        header.append(f"#define {t['name']}_partials {t['partials']}")
        header.append(signature(t, "generic") + ";")
        header.append("#if AUVSIM_HAVE_AVX2")
        header.append(signature(t, "avx2") + ";")
        header.append("#endif")
    header += ["#endif", ""]
    source = ["/* Generated by derivation/tangent_c.py (through derivation/codegen.py): do not edit. */",
              f'#include "{base}.h"', ""]
    for build, (vector, passes) in BUILDS.items():
        if build == "avx2":
            source.append("#if AUVSIM_HAVE_AVX2")
        lanes = ", ".join(["(x)"] * (LANES // passes))
        source += [f"#define AUVSIM_V {vector}", f"#define AUVSIM_AT(i) ({passes} * (i))",
                   f"#define AUVSIM_B(x) (({vector}){{{lanes}}})",
                   f"#define AUVSIM_ZERO {vector}_zero", f"static const {vector} {vector}_zero = {{0}};", ""]
        for t in tangents:
            if build == "avx2":
                source.append('__attribute__((target("avx2")))')
            source.append(signature(t, build) + " {")
            indent = "  "
            if passes > 1:
                source.append(f"  for (int pass = 0; pass < {passes}; pass++) {{")
                indent = "    "
            offset = " + pass" if passes > 1 else ""
            source += [f"{indent}const {vector} *restrict s{j} = (const {vector} *)s_in[{j}]{offset};"
                       for j in range(len(t["seeds"]))]
            source += [f"{indent}{vector} *restrict r{j} = ({vector} *)r_out[{j}]{offset};"
                       for j in range(len(t["outputs"]))]
            source += [indent[2:] + line for line in t["body"].splitlines()]
            if passes > 1:
                source.append("  }")
            source += ["}", ""]
        source += ["#undef AUVSIM_V", "#undef AUVSIM_AT", "#undef AUVSIM_B", "#undef AUVSIM_ZERO"]
        if build == "avx2":
            source.append("#endif")
        source.append("")
    return "\n".join(source), "\n".join(header)
