"""derivation/tangent_c.py: the split of a one-direction JVP into its nominal CasADi function and
its tangent C (the compiled kernels are held against CasADi in tests/test_sensitivity.py)."""

import casadi as ca
import numpy as np
import pytest

from derivation import tangent_c


def _jvp():
    x = ca.SX.sym("x", 3)
    s = ca.SX.sym("s", 3)
    y = ca.vertcat(ca.sin(x[0]) * x[1] ** 2, ca.fmax(x[2], 0.5) / x[1], ca.if_else(x[0] > 0, ca.exp(x[2]), x[0]), 2.0)
    return ca.Function("f", [x, s], [y, ca.densify(ca.jtimes(y, x, s))], ["x", "s"], ["y", "dy"])


def test_split_gives_the_nominal_outputs_and_linear_tangent_operations():
    f = _jvp()
    nominal, tangent = tangent_c.split(f, (1,), (1,), "f_nominal", "f_tangent")
    assert nominal.name_in() == ["x"] and nominal.name_out() == ["y", "partials"]
    x = np.array([0.3, -1.7, 0.2])
    y, partials = nominal(x)
    np.testing.assert_array_equal(np.asarray(y).ravel(), np.asarray(f(x, np.zeros(3))[0]).ravel())
    assert partials.numel() == tangent["partials"] > 0
    assert tangent["seeds"] == [("s", 3)] and tangent["outputs"] == [("dy", 4)]
    body = tangent["body"]
    # every tangent output is written; the structurally zero one (of the constant) as a broadcast 0
    for el in range(4):
        assert f"r0[AUVSIM_AT({el})] = " in body
    assert "r0[AUVSIM_AT(3)] = AUVSIM_ZERO;" in body
    # only linear operations reach the lanes: no call of a math function
    for name in ("sin", "cos", "exp", "fmax", "sqrt"):
        assert f"{name}(" not in body
    assert tangent_c.split(f, (1,), (1,), "f_nominal", "f_tangent")[1] == tangent  # deterministic


def test_split_refuses_what_is_not_a_forward_derivative():
    x, s = ca.SX.sym("x"), ca.SX.sym("s")
    quadratic = ca.Function("q", [x, s], [x, s * s])
    with pytest.raises(tangent_c.TangentError, match="not linear in the seeds"):
        tangent_c.split(quadratic, (1,), (1,), "n", "t")
    nonlinear = ca.Function("g", [x, s], [x, ca.sin(s)])
    with pytest.raises(tangent_c.TangentError, match="not linear in the seeds"):
        tangent_c.split(nonlinear, (1,), (1,), "n", "t")
    leaking = ca.Function("h", [x, s], [x * s, 2 * s])
    with pytest.raises(tangent_c.TangentError, match="depends on the seeds"):
        tangent_c.split(leaking, (1,), (1,), "n", "t")
    infinite = ca.Function("i", [x, s], [x, s * np.inf])
    with pytest.raises(tangent_c.TangentError, match="cannot spell"):
        tangent_c.split(infinite, (1,), (1,), "n", "t")
    affine = ca.Function("a", [x, s], [x, s + x])  # a seed-free term added to a tangent
    with pytest.raises(tangent_c.TangentError, match="not linear in the seeds"):
        tangent_c.split(affine, (1,), (1,), "n", "t")
    offset = ca.Function("o", [x, s], [x, x * x])  # a "derivative" that is a seed-free nonzero value
    with pytest.raises(tangent_c.TangentError, match="seed-free nonzero"):
        tangent_c.split(offset, (1,), (1,), "n", "t")
    y = ca.SX.sym("y", ca.Sparsity.diag(2))
    sparse = ca.Function("p", [y, s], [y[0, 0], s * y[1, 1]])
    with pytest.raises(tangent_c.TangentError, match="not dense"):
        tangent_c.split(sparse, (1,), (1,), "n", "t")


def test_c_source_declares_both_builds():
    _, tangent = tangent_c.split(_jvp(), (1,), (1,), "f_nominal", "f_tangent")
    source, header = tangent_c.c_source([tangent], "f_tangent_file")
    assert '#include "f_tangent_file.h"' in source
    assert source.count("void f_tangent_generic(") == 1 and source.count("void f_tangent_avx2(") == 1
    assert '__attribute__((target("avx2")))' in source
    assert f"#define f_tangent_partials {tangent['partials']}" in header
    assert "vector_size(32)" in header and "vector_size(16)" in header and tangent_c.LANES == 4
    assert "for (int pass = 0; pass < 2; pass++)" in source  # the baseline build: two passes over halves
    # seed-free operands are broadcast explicitly (C refuses the implicit one where double is long double)
    assert "#define AUVSIM_B(x) ((auvsim_lanes){(x), (x), (x), (x)})" in source
    assert "#define AUVSIM_B(x) ((auvsim_lanes_half){(x), (x)})" in source
