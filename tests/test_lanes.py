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


def _kernels(variant, folder):
    step = closed_loop.build_functions(variant, LawOptions(**layout.GENERATED_VARIANTS[variant]))["step"]
    scalar_c, scalar_h = c_source.generate("lanes_scalar", [step])
    (folder / "lanes_scalar.c").write_bytes(scalar_c)
    (folder / "lanes_scalar.h").write_bytes(scalar_h)
    source, header = lanes_c.lane_source({f"{step.name()}_lanes": step}, "lanes_vector")
    (folder / "lanes_vector.c").write_text(source)
    (folder / "lanes_vector.h").write_text(header)
    return step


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
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    sc = auvsim.load_scenario(scenario).updated(changes) if changes else auvsim.load_scenario(scenario)
    step = _kernels(sc.variant, tmp_path)
    sets, sizes = _input_sets(scenario, changes, step, np.random.default_rng(7))
    with open(tmp_path / "inputs.bin", "wb") as f:
        np.array([len(sets), *sizes], dtype=np.int64).tofile(f)
        sets.astype(np.float64).tofile(f)
    binary = tmp_path / "harness"
    subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-I", str(tmp_path), "-I", str(HARNESS.parent),
                    str(HARNESS), str(tmp_path / "lanes_scalar.c"), str(tmp_path / "lanes_vector.c"), "-lm",
                    f"-DSTEP={step.name()}", "-o", str(binary)], check=True, capture_output=True)
    outs = [tmp_path / n for n in ("scalar.out", "avx2.out", "generic.out")]
    subprocess.run([str(binary), str(tmp_path / "inputs.bin"), *map(str, outs)], check=True, timeout=300)
    scalar, avx2, generic = (np.fromfile(o, dtype=np.uint64) for o in outs)
    assert len(scalar) == len(sets) * (step.numel_out(0) + step.numel_out(1))
    assert np.array_equal(scalar, generic)
    assert np.array_equal(scalar, avx2)
    assert len(np.unique(scalar.reshape(len(sets), -1)[:, 0])) == len(sets)  # the sets differ
