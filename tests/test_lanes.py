"""Runs in SIMD lanes (derivation/lanes_c.py, issue 26): the lane version of a generated closed-loop step, 4 runs
per call (AVX2, and the baseline build in two passes of 2), gives every lane the bits of CasADi's scalar C of
the same step on that lane's inputs: states recorded along a run, with the parameters, the holds and the
exogenous rows differing from lane to lane.
"""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import auvsim
from derivation import c_source, closed_loop, lanes_c, layout
from derivation.controller import LawOptions

HARNESS = Path(__file__).resolve().parent / "c" / "lanes_harness.c"
#: The extension's flags for its kernels (meson.build): no fused multiply-adds, fmax and fmin called as written.
EXTENSION_FLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin"]


def _write_kernels(f, folder):
    """CasADi's scalar C of ``f`` (lanes_scalar.c/.h) and its lane version (lanes_vector.c/.h) into ``folder``;
    returns the lane version's source."""
    scalar_c, scalar_h = c_source.generate("lanes_scalar", [f])
    (folder / "lanes_scalar.c").write_bytes(scalar_c)
    (folder / "lanes_scalar.h").write_bytes(scalar_h)
    source, header = lanes_c.lane_source({f"{f.name()}_lanes": f}, "lanes_vector")
    (folder / "lanes_vector.c").write_text(source)
    (folder / "lanes_vector.h").write_text(header)
    return source


def _kernels(variant, folder):
    step = closed_loop.build_functions(variant, LawOptions(**layout.GENERATED_VARIANTS[variant]))["step"]
    _write_kernels(step, folder)
    return step


def write_inputs(path, sets, sizes):
    """The input sets in the harnesses' file format (tests/c/lanes_sets.h)."""
    with open(path, "wb") as f:
        np.array([len(sets), *sizes], dtype=np.int64).tofile(f)
        sets.astype(np.float64).tofile(f)


def _outputs_of_the_three(folder, sets, sizes, step_name, timeout):
    """The harness over the kernels in ``folder``: every set's outputs (as bits) of the scalar kernel, the AVX2
    lanes and the baseline lanes, one row per set."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    write_inputs(folder / "inputs.bin", sets, sizes)
    binary = folder / "harness"
    subprocess.run([cc, *EXTENSION_FLAGS, "-I", str(folder), "-I", str(HARNESS.parent),
                    str(HARNESS), str(folder / "lanes_scalar.c"), str(folder / "lanes_vector.c"), "-lm",
                    f"-DSTEP={step_name}", "-o", str(binary)], check=True, capture_output=True)
    outs = [folder / n for n in ("scalar.out", "avx2.out", "generic.out")]
    subprocess.run([str(binary), str(folder / "inputs.bin"), *map(str, outs)], check=True, timeout=timeout)
    return tuple(np.fromfile(o, dtype=np.uint64).reshape(len(sets), -1) for o in outs)


def _input_sets(scenario, changes, step, rng):
    """Input sets of the step: the states of a run every 10 s with their exogenous rows, each set's parameters
    (gains and the vehicle's model) scaled by up to 10 %, and the hold's command held in every other set."""
    sc = auvsim.load_scenario(scenario)
    if changes:
        sc = sc.updated(changes)
    assert sc.variant == step.name().removeprefix("auvsim_").removesuffix("_step")
    ds = auvsim.simulate(sc, record_every=1000, progress=False)
    L, h = sc.layouts, sc.integrator.h
    t = ds["time"].values
    x = np.column_stack([ds[n].values for n in L.state.names])
    exo = [sc.exo(t), sc.exo(t + h / 2), sc.exo(t + h)]
    p0 = sc.param_vector()
    scaled = [j for j, n in enumerate(L.param.names) if n.startswith(("k", "c_", "model_", "A_", "B_"))]
    sets = []
    for i in range(len(t) - len(t) % 4):
        p = p0.copy()
        p[scaled] *= 1 + 0.1 * rng.uniform(-1, 1, len(scaled))
        hold = np.zeros(len(L.hold))
        if i % 2:
            hold[L.hold.index("hold")] = 1.0
            hold[L.hold.slice("tau")] = rng.uniform(-50, 50, 3)
        if "measuring" in L.hold.names and sc.sensors.enabled:
            hold[L.hold.index("measuring")] = 1.0
            hold[L.hold.slice("measured")] = x[i, L.state.slice("plant")] + rng.normal(0, 0.01, len(
                L.hold.group_names("measured")))
        sets.append(np.concatenate([x[i], exo[0][i], exo[1][i], exo[2][i], p, hold, [h]]))
    sizes = [step.numel_in(k) for k in range(step.n_in())]
    assert sum(sizes) == len(sets[0])
    return np.array(sets), sizes


@pytest.mark.parametrize("scenario, changes", [
    ("paper_remedied", {}),
    ("remus100_fins", {}),
    ("paper_remedied", {"sensors": {"enabled": True}, "current": {"type": "constant", "speed": 0.2},
                        "actuators": {"enabled": True}}),
], ids=["paper_remedied", "remus100_fins", "ocean"])
def test_every_lane_gives_the_scalar_kernel_s_bits(tmp_path, scenario, changes):
    sc = auvsim.load_scenario(scenario).updated(changes) if changes else auvsim.load_scenario(scenario)
    step = _kernels(sc.variant, tmp_path)
    sets, sizes = _input_sets(scenario, changes, step, np.random.default_rng(7))
    scalar, avx2, generic = _outputs_of_the_three(tmp_path, sets, sizes, step.name(), 300)
    assert scalar.size == len(sets) * (step.numel_out(0) + step.numel_out(1))
    assert np.array_equal(scalar, generic)
    assert np.array_equal(scalar, avx2)
    assert len(np.unique(scalar[:, 0])) == len(sets)  # the sets differ


#: Signed zeros, ones, infinities, a subnormal, two NaNs with distinct payloads and signs (bit patterns).
SPECIAL = np.array([0x0000000000000000, 0x8000000000000000, 0x3FF0000000000000, 0xBFF0000000000000,
                    0x7FF0000000000000, 0xFFF0000000000000, 0x0000000000000001, 0x7FF8000000000001,
                    0xFFF8000000000002, 0x400C000000000000], dtype=np.uint64).view(np.float64)


def test_sqrt_fmax_and_fmin_in_lanes_give_the_c_library_s_bits(tmp_path):
    """The lanes' sqrt (a vector instruction in the AVX2 build) and fmax/fmin (glibc's selections written on
    vectors, derivation/lanes_c.py) against the scalar code's calls of the C library, on every pair of special
    values: signed zeros (fmax(+0, -0) = -0), infinities, a subnormal, NaNs of two payloads (which one comes
    out), negative square roots.  With GCC's builtins (without -fno-builtin-fmax/-fmin) the scalar code itself
    swaps or merges fmax(a, b) and fmax(b, a) and this test fails on the zeros and the pairs of NaNs."""
    import casadi as ca

    a, b, c, d, e, g, h = (ca.SX.sym(n) for n in "abcdegh")
    out0 = ca.vertcat(ca.fmax(a, b), ca.fmin(a, b), ca.sqrt(a), ca.fmax(b, a), ca.fmin(b, a), ca.sqrt(b))
    out1 = ca.vertcat(ca.fmax(c + d, e), ca.fmin(g, h * d))
    f = ca.Function("auvsim_special_step", [a, b, c, d, e, g, h], [out0, out1])
    source = _write_kernels(f, tmp_path)
    assert "fmax(" not in source and "fmin(" not in source  # on vectors, not lane by lane
    pairs = [(x, y) for x in SPECIAL for y in SPECIAL]
    rng = np.random.default_rng(3)
    sets = np.array([[x, y, *rng.choice(SPECIAL, 5)] for x, y in pairs])
    scalar, avx2, generic = _outputs_of_the_three(tmp_path, sets, [1] * 7, f.name(), 60)
    for build, got in (("generic", generic), ("avx2", avx2)):
        bad = np.argwhere(got != scalar)
        assert not len(bad), [(build, [f"{v:016x}" for v in sets[r].view(np.uint64)], k, f"{scalar[r, k]:016x}",
                               f"{got[r, k]:016x}") for r, k in bad[:3]]
    # the scalar code is the C library's: fmax(+0, -0) = -0, and of two NaNs the first
    zero, negzero, nan_a, nan_b = SPECIAL.view(np.uint64)[[0, 1, 7, 8]]
    row = 1  # the pair (+0, -0)
    assert scalar[row, 0] == negzero and scalar[row, 3] == zero
    nan_row = 7 * len(SPECIAL) + 8  # (NaN A, NaN B)
    assert scalar[nan_row, 0] == nan_a and scalar[nan_row, 3] == nan_b
