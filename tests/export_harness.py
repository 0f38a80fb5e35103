"""The C harness of an exported controller and plant (tests/c/export_harness.c), shared by tests/test_export.py
and tests/test_export_targets.py: export a scenario, build the library with its Makefile and the harness with
it, write the harness's input file from a run's exogenous rows, and read what it gives."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np

import auvsim
from auvsim.core.exogenous import ExoRows
from auvsim.export import write_library
from auvsim.scenario import run_inputs

SOURCE = Path(__file__).resolve().parent / "c" / "export_harness.c"
RECORD_EVERY = 100
#: paper_remedied with the typical sensors and the command sampled every 0.1 s (10 steps).
SAMPLED = {"sensors": {"enabled": True}, "integrator": {"sample_period": 0.1}}


def host_compiler():
    return shutil.which("cc") or shutil.which("gcc")


def export_and_build(sc, folder):
    """Export ``sc`` into ``folder``, build its libraries with the Makefile and the harness on them; returns
    (export.json's content, the harness binary)."""
    write_library(sc, folder)
    cc = host_compiler()
    build = subprocess.run(["make", f"CC={cc}"], cwd=folder, capture_output=True, text=True, timeout=600)
    if build.returncode != 0:
        raise AssertionError(build.stdout + build.stderr)
    harness = Path(folder) / "harness"
    link = subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-I", str(Path(folder) / "include"),
                           str(SOURCE), "-L", str(folder), "-lauvsim_controller", "-lauvsim_plant", "-lm", "-o",
                           str(harness)], capture_output=True, text=True, timeout=600)
    if link.returncode != 0:
        raise AssertionError(link.stderr)
    return json.loads((Path(folder) / "export.json").read_text()), harness


def write_inputs(sc, info, path, mode, n_steps):
    """The harness's input file (the layout is in tests/c/export_harness.c's header comment)."""
    L = sc.layouts
    ctl, pla = info["controller"], info["plant"]
    positions = lambda entries: [e["position"] for e in entries]  # noqa: E731
    seen = positions(ctl["measurement"])
    noise = [L.exo.index(f"noise_{L.state.names[j]}") for j in seen] if sc.sensors.enabled else [0] * len(seen)
    settings = run_inputs.loop_settings(sc)
    periods = [int(settings[L.loop.index(f"period_{L.state.names[j]}")]) for j in seen]
    rows = ExoRows(sc, n_steps).rows(0, n_steps)
    with open(path, "wb") as f:
        np.array([mode, n_steps, RECORD_EVERY, len(L.state), len(L.exo), sc.integrator.hold_every,
                  int(sc.sensors.enabled), int(sc.navigation.enabled)], dtype=np.int64).tofile(f)
        for block in (positions(ctl["state"]), positions(pla["state"]), seen, positions(pla["environment"]),
                      positions(ctl["jet"]), noise, periods, list(range(*L.exo.groups["current"]))):
            np.array(block, dtype=np.int64).tofile(f)
        np.concatenate([sc.initial_state(), [sc.integrator.h], rows.ravel()]).astype(np.float64).tofile(f)
    return path


def run(command, inputs, out, nx):
    """Run the harness (``command``: its binary, or an emulator and it) on ``inputs``; the states it recorded."""
    subprocess.run([*map(str, command), str(inputs), str(out)], check=True, timeout=900)
    return np.fromfile(out, dtype=np.float64).reshape(-1, nx)


def simulated(sc):
    """``auvsim.simulate``'s dataset and its state every RECORD_EVERY steps."""
    ds = auvsim.simulate(sc, record_every=RECORD_EVERY, progress=False)
    return ds, np.column_stack([ds[n].values for n in sc.layouts.state.names])


def same_bits(a, b):
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))
