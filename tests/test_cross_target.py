"""The generated C gives the same bits on another instruction set: the closed-loop step of ``remedy_bio``
(generated/auvsim_generated.c), compiled for this x86-64 host and, with Debian's ``gcc-aarch64-linux-gnu``, for
aarch64, run there under ``qemu-user``, from 201 recorded states of ``paper_remedied`` (100 steps from each).

The step is compiled from a file of its own that CasADi's generator writes for that function alone
(``derivation.c_source.generate``, as derivation/codegen.py writes generated/), after the test has found its
code, character for character, as the code of ``auvsim_remedy_bio_step`` in generated/auvsim_generated.c (the
name of CasADi's internal function aside): the same C, without the 180 000 lines of the other variants, which
took a minute per compiler (issue 26). The host's bits are also those of the extension's own step.

Both builds use ``-O2 -std=c99``: GCC's ISO modes do not contract ``a * b + c`` into a fused multiply-add (its GNU
modes do, and aarch64 has one: the last bits then differ). The C library's ``sin``, ``cos``, ``atan2`` and ``sqrt``
are glibc's on both. ``.ci/run`` installs the cross compiler and qemu; without them this test skips, saying so.
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim import manifest
from auvsim.core import backend
from derivation import c_source, closed_loop, layout
from derivation.controller import LawOptions

REPO = Path(__file__).resolve().parent.parent
GENERATED = REPO / "generated"
HARNESS = Path(__file__).resolve().parent / "c" / "step_harness.c"
FLAGS = ["-O2", "-std=c99"]
CROSS, QEMU = "aarch64-linux-gnu-gcc", "qemu-aarch64"
VARIANT = "remedy_bio"
#: CasADi's internal function of a generated kernel, from its signature to its closing brace.
WORK_FUNCTION = re.compile(r"^static int (casadi_f\d+)\(const casadi_real\*\* arg.*?^}\n", re.S | re.M)


def _work_function(text, name):
    """The internal function that the exported function ``name`` of a CasADi file calls, as text, named
    ``casadi_f`` (CasADi numbers its internal functions by their place in the file)."""
    called = re.search(rf"int {name}\(const casadi_real\*\* arg[^{{]*\{{\n  return (casadi_f\d+)\(", text)
    if called is None:
        return None
    start = re.search(rf"^static int {called.group(1)}\(const casadi_real\*\* arg", text, re.M)
    body = WORK_FUNCTION.match(text, start.start()).group(0)
    return body.replace(called.group(1) + "(", "casadi_f(", 1)


def _in_generated(source_text, name=f"auvsim_{VARIANT}_step"):
    """Whether the code of ``name`` in a CasADi file is, character for character, the code of ``name`` in
    generated/auvsim_generated.c."""
    ours = _work_function(source_text, name)
    assert ours is not None, f"{name} is not in the file"
    return ours == _work_function((GENERATED / "auvsim_generated.c").read_text(), name)


def _step_source(folder):
    """The variant's step alone as auvsim_generated.c / .h in ``folder``, its code found in generated/."""
    step = closed_loop.build_functions(VARIANT, LawOptions(**layout.GENERATED_VARIANTS[VARIANT]))["step"]
    source, header = c_source.generate("auvsim_generated", [step])
    assert _in_generated(source.decode()), (
        f"{step.name()}'s code is not generated/auvsim_generated.c's (python -m derivation.codegen)")
    (folder / "auvsim_generated.c").write_bytes(source)
    (folder / "auvsim_generated.h").write_bytes(header)
    return folder / "auvsim_generated.c"


def test_the_step_compiled_alone_is_the_generated_files_code(tmp_path):
    """The check above finds the step's code in generated/ and can fail: one sum made a difference is not found."""
    text = _step_source(tmp_path).read_text()
    body = WORK_FUNCTION.search(text).group(0)
    changed = body.replace("+", "-", 1)
    # and it compares the function of that name: this step's code is not another variant's step
    assert not _in_generated(text.replace(f"auvsim_{VARIANT}_step(", "auvsim_remedy_linear_step("),
                             "auvsim_remedy_linear_step")
    assert changed != body and not _in_generated(text.replace(body, changed))


def _inputs(path):
    """The harness's input file: the states of a run every 8 s, with their exogenous rows, parameters and hold."""
    sc = auvsim.load_scenario("paper_remedied")
    assert sc.variant == "remedy_bio"
    ds = auvsim.simulate(sc, record_every=800, progress=False)
    L, h = sc.layouts, sc.integrator.h
    x = np.column_stack([ds[n].values for n in L.state.names])
    t = ds["time"].values
    exo = [sc.exo(t), sc.exo(t + h / 2), sc.exo(t + h)]
    p, hold = sc.param_vector(), np.zeros(len(L.hold))
    sets = [[x[i], exo[0][i], exo[1][i], exo[2][i], p, hold, np.array([h])] for i in range(len(t))]
    with open(path, "wb") as f:
        np.array([len(t), x.shape[1], exo[0].shape[1], len(p), len(hold)], dtype=np.int64).tofile(f)
        for inputs in sets:
            for a in inputs:
                np.asarray(a, dtype=np.float64).tofile(f)
    return sets


def _extension_steps(sets, steps=100):
    """What the harness prints, from the extension's own step (the build auvsim runs): each set stepped
    ``steps`` times, the state's bits in hex."""
    be = backend.get_backend("compiled")
    vi, kind = manifest.variant_index(VARIANT), manifest.KIND_INDEX["step"]
    aux = np.empty(len(manifest.variant_layouts(VARIANT).step_aux))
    lines = []
    for x, *rest in sets:
        x = np.array(x, dtype=float)
        for _ in range(steps):
            x_next = np.empty_like(x)
            be.evaluate(vi, kind, [x, *rest], [x_next, aux])
            x = x_next
        lines.append(" ".join(f"{b:016x}" for b in x.view(np.uint64)))
    return lines


def _compile(compiler, source, out, extra=()):
    return subprocess.Popen([compiler, *FLAGS, "-I", str(source.parent), *extra, str(HARNESS), str(source), "-lm",
                             "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.mark.slow
def test_the_generated_step_gives_the_same_bits_on_aarch64(tmp_path):
    missing = [tool for tool in (CROSS, QEMU) if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed (apt-get install gcc-aarch64-linux-gnu qemu-user; "
                    ".ci/run does)")
    host_cc = shutil.which("cc") or shutil.which("gcc")
    source = _step_source(tmp_path)
    builds = {"host": _compile(host_cc, source, tmp_path / "host"),
              "aarch64": _compile(CROSS, source, tmp_path / "aarch64", ["-static"])}
    for name, build in builds.items():
        log, _ = build.communicate(timeout=1200)
        assert build.returncode == 0, f"{name} build failed:\n{log[-3000:]}"
    sets = _inputs(tmp_path / "inputs.bin")
    start = np.array([inputs[0] for inputs in sets])
    run = {name: subprocess.run(command + [str(tmp_path / "inputs.bin")], capture_output=True, text=True, timeout=600,
                                check=True).stdout
           for name, command in (("host", [str(tmp_path / "host")]), ("aarch64", [QEMU, str(tmp_path / "aarch64")]))}
    lines = run["host"].splitlines()
    assert len(lines) == len(start) == 201
    # the harness stepped: its states are not the recorded ones they started from
    bits = np.array([[int(v, 16) for v in line.split()] for line in lines], dtype=np.uint64)
    assert not np.array_equal(bits.view(np.float64), start)
    assert run["aarch64"] == run["host"]
    # and the file compiled alone is the extension's step: the host's bits are those auvsim computes
    assert lines == _extension_steps(sets)
