"""``auvsim export`` (docs/export.md): the exported controller and plant, built with the strict flags of their
Makefile, driven in a C harness (tests/c/export_harness.c) by the exogenous rows of a run, give
``auvsim.simulate``'s trajectory bit for bit: the default scenario, the REMUS 100 with forces, and sampled
control with sensors, where the discrete controller a vehicle runs (``<prefix>_controller_step``) is the loop's.
"""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.core.exogenous import ExoRows
from auvsim.export import ExportError, write_library
from auvsim.scenario import run_inputs

HARNESS = Path(__file__).resolve().parent / "c" / "export_harness.c"
RECORD_EVERY = 100
SAMPLED = {"sensors": {"enabled": True}, "integrator": {"sample_period": 0.1}}


def _cc():
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler")
    return compiler


def _export(sc, folder):
    write_library(sc, folder)
    build = subprocess.run(["make", f"CC={_cc()}"], cwd=folder, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout + build.stderr
    harness = folder / "harness"
    link = subprocess.run([_cc(), "-O2", "-std=c99", "-ffp-contract=off", "-I", str(folder / "include"), str(HARNESS),
                           "-L", str(folder), "-lauvsim_controller", "-lauvsim_plant", "-lm", "-o", str(harness)],
                          capture_output=True, text=True, timeout=600)
    assert link.returncode == 0, link.stderr
    return json.loads((folder / "export.json").read_text()), harness


def _harness_run(sc, info, harness, folder, mode, n_steps):
    L = sc.layouts
    ctl, pla = info["controller"], info["plant"]
    positions = lambda entries: [e["position"] for e in entries]  # noqa: E731
    seen = positions(ctl["measurement"])
    noise = [L.exo.index(f"noise_{L.state.names[j]}") for j in seen] if sc.sensors.enabled else [0] * len(seen)
    settings = run_inputs.loop_settings(sc)
    periods = [int(settings[L.loop.index(f"period_{L.state.names[j]}")]) for j in seen]
    rows = ExoRows(sc, n_steps).rows(0, n_steps)
    with open(folder / "inputs.bin", "wb") as f:
        np.array([mode, n_steps, RECORD_EVERY, len(L.state), len(L.exo), sc.integrator.hold_every,
                  int(sc.sensors.enabled)], dtype=np.int64).tofile(f)
        for block in (positions(ctl["state"]), positions(pla["state"]), seen, positions(pla["environment"]),
                      positions(ctl["jet"]), noise, periods):
            np.array(block, dtype=np.int64).tofile(f)
        np.concatenate([sc.initial_state(), [sc.integrator.h], rows.ravel()]).astype(np.float64).tofile(f)
    subprocess.run([str(harness), str(folder / "inputs.bin"), str(folder / "states.bin")], check=True, timeout=600)
    return np.fromfile(folder / "states.bin", dtype=np.float64).reshape(-1, len(L.state))


def _simulated(sc):
    ds = auvsim.simulate(sc, record_every=RECORD_EVERY, progress=False)
    return ds, np.column_stack([ds[n].values for n in sc.layouts.state.names])


def _same_bits(a, b):
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.slow
@pytest.mark.parametrize("name, changes, modes", [
    ("paper_remedied", {}, (0,)),
    ("remus100", {}, (0,)),
    ("paper_remedied", SAMPLED, (0, 1)),
], ids=["default", "remus100", "sampled_with_sensors"])
def test_the_exported_controller_and_plant_give_the_simulation_bit_for_bit(tmp_path, name, changes, modes):
    sc = auvsim.load_scenario(name)
    if changes:
        sc = sc.updated(changes)
    info, harness = _export(sc, tmp_path / "export")
    ds, simulated = _simulated(sc)
    n_steps = sc.integrator.steps
    assert len(simulated) == n_steps // RECORD_EVERY + 1  # the run completed: every row is compared
    for mode in modes:
        states = _harness_run(sc, info, harness, tmp_path, mode, n_steps)
        assert not np.array_equal(states[-1], states[0])  # the harness moved
        assert _same_bits(states, simulated), (
            f"mode {mode}: first differing row {np.argmax(np.any(states != simulated, axis=1))} of {len(states)}")


def test_a_law_that_cannot_be_exported_says_which_and_why(tmp_path):
    sc = auvsim.load_scenario("remus100_fins")
    with pytest.raises(ExportError, match="remus100_fins.*fins and propeller"):
        write_library(sc, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_an_output_folder_with_other_files_is_refused(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    with pytest.raises(ExportError, match="exists and holds other files \\(mine.txt\\)"):
        write_library(auvsim.load_scenario("paper_remedied"), tmp_path)
    assert (tmp_path / "mine.txt").read_text() == "keep me"


def _auvsim(*args, cwd):
    import sys  # noqa: PLC0415

    return subprocess.run([sys.executable, "-m", "auvsim", *args], capture_output=True, text=True, timeout=300,
                          cwd=cwd)


def test_the_command_writes_the_library_and_the_fmus(tmp_path):
    done = _auvsim("export", "paper_remedied", "--out", "ctrl", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    for rel in ("include/auvsim_controller.h", "src/auvsim_controller.c", "Makefile", "README.md", "export.json"):
        assert (tmp_path / "ctrl" / rel).is_file(), rel
    again = _auvsim("export", "paper_remedied", "--out", "ctrl", "--prefix", "vehicle", cwd=tmp_path)
    assert again.returncode == 0, again.stderr  # an earlier export's folder is replaced whole
    assert sorted(p.name for p in (tmp_path / "ctrl" / "include").iterdir()) == ["vehicle_controller.h",
                                                                                 "vehicle_plant.h"]
    done = _auvsim("export", "paper_remedied", "--fmu", "--out", "fmu", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "fmu").iterdir()) == ["auvsim_controller.fmu", "auvsim_plant.fmu",
                                                                    "export.json"]


@pytest.mark.parametrize("args, message", [
    (("remus100_fins", "--out", "new"), "variant 'remus100_fins_remedy_bio' cannot be exported: its command is "
                                        "allocated to the REMUS 100's fins"),
    (("paper_remedied", "--out", "."), "exists and holds other files (mine.txt)"),
    (("paper_remedied", "--out", "new", "--prefix", "Bad-Name"), "--prefix 'Bad-Name': a C identifier prefix"),
    (("paper_remedied_navigated", "--out", "new"), "has [navigation] on"),
])
def test_bad_input_is_one_line(tmp_path, args, message):
    (tmp_path / "mine.txt").write_text("keep me")
    done = _auvsim("export", *args, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert not (tmp_path / "new").exists()
