"""``auvsim export --reference`` (auvsim/export/reference.py, docs/export.md §2): the scenario's reference as
C, built with the export's strict flags, gives the jet of the simulation's exogenous rows bit for bit at every
row of the horizon (t0 + k h / 2), and at random times and times next to every switch, for each built-in
type; two generators stepped interleaved agree (tests/c/export_reference.c)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from export_harness import host_compiler
from test_export import HARNESS_DIR

import auvsim
from auvsim.core.exogenous import ExoRows
from auvsim.export import write_library
from auvsim.signals.references import JET_SIZE

REPO = Path(__file__).resolve().parent.parent
#: random times per reference, besides the rows of the horizon and the neighbours of the switches
RANDOM_TIMES = 4000

#: (scenario, changes): every node type of the generator, with and without the shaped start.
CASES = {
    "section5_shaped": ("paper_remedied", {}),
    "section5_rounded_blended_shaped": ("remus100_fins_rounded", {}),
    "section5_steps": ("paper_exact", {}),
    "helix_shaped": ("paper_remedied", {"reference": {"type": "helix", "center": [3.0, -7.5], "radius": 40.0,
                                                      "omega": -0.013, "climb": 0.07, "z0": 2.0, "phase": 0.4}}),
    "waypoints": ("paper_exact", {"reference": {"type": "waypoints", "speed": 1.3, "t_start": -20.0,
                                                "points": [[0, 0, 0], [60, 10, 5], [70, 80, 5], [0, 90, 30]]}}),
    "waypoints_rounded_shaped": ("paper_remedied", {"reference": {
        "type": "waypoints", "speed": 0.9, "corner_radius": 12.0,
        "points": [[0, 0, 0], [60, 10, 5], [70, 80, 5], [0, 90, 30], [-40, 20, 30]]}}),
}


def _scenario(name, changes):
    sc = auvsim.load_scenario(name)
    return sc.updated(changes) if changes else sc


def _build(sc, folder):
    write_library(sc, folder, reference=True)
    cc = host_compiler()
    done = subprocess.run(["make", f"CC={cc}", "libauvsim_reference.a"], cwd=folder, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr  # -std=c99 -Wall -Wextra -Werror -pedantic
    binary = folder / "reference"
    done = subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-I", str(folder / "include"),
                           str(HARNESS_DIR / "export_reference.c"), "-L", str(folder), "-lauvsim_reference", "-lm",
                           "-o", str(binary)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return binary


def _jets(binary, times, tmp_path):
    inputs, outputs = tmp_path / "times.bin", tmp_path / "jets.bin"
    with open(inputs, "wb") as f:
        np.array([len(times)], dtype=np.int64).tofile(f)
        np.ascontiguousarray(times, dtype=float).tofile(f)
    done = subprocess.run([str(binary), str(inputs), str(outputs)], capture_output=True, timeout=300)
    assert done.returncode == 0, f"the harness returned {done.returncode} (3: two generators disagree)"
    return np.fromfile(outputs).reshape(len(times), JET_SIZE)


def _differing(a, b):
    return int(np.count_nonzero(np.asarray(a).view(np.int64) != np.asarray(b).view(np.int64)))


def _probe_times(sc, rng):
    """Random times over the horizon and beyond, and the neighbours of every switch (corners, blends)."""
    t0, end = sc.integrator.t_start, sc.integrator.t_start + sc.integrator.h * sc.integrator.steps
    marks = [t for _, t in sc.trajectory.corners] + [1000.0, t0, end]
    shaped = getattr(sc.trajectory, "duration", None)
    if shaped:
        marks.append(sc.trajectory.t0 + shaped)
    near = [np.nextafter(t, t + d) for t in marks for d in (-np.inf, np.inf)] + marks
    return np.concatenate([rng.uniform(t0 - 50, end + 50, RANDOM_TIMES), near])


@pytest.mark.parametrize("case", CASES)
def test_the_generator_gives_the_simulation_s_jet_bit_for_bit(tmp_path, case):
    if host_compiler() is None:
        pytest.skip("no C compiler")
    sc = _scenario(*CASES[case])
    binary = _build(sc, tmp_path / "export")
    n = sc.integrator.steps
    rows = ExoRows(sc, n)
    times = rows.times(0, 2 * n + 1)
    expected = rows.rows(0, n)[:, sc.layouts.exo.slice("jet")]
    got = _jets(binary, times, tmp_path)
    assert np.all(np.isfinite(got)) and np.ptp(got[:, 0]) > 1.0  # a moving reference, every row compared
    assert _differing(got, expected) == 0, f"rows differ from {np.argmax(np.any(got != expected, axis=1))}"
    probes = _probe_times(sc, np.random.default_rng(np.random.SeedSequence(26)))
    assert _differing(_jets(binary, probes, tmp_path), sc.trajectory.jet(probes)) == 0


def test_the_comparison_sees_a_changed_reference(tmp_path):
    """The check above can fail: a generator of a helix with another phase gives other bits."""
    name, changes = CASES["helix_shaped"]
    sc = _scenario(name, changes)
    other = _scenario(name, {"reference": {**changes["reference"], "phase": 0.4 + 1e-12}})
    binary = _build(other, tmp_path / "export")
    times = np.linspace(0.0, 500.0, 1001)
    assert _differing(_jets(binary, times, tmp_path), sc.trajectory.jet(times)) > 1000


@pytest.mark.parametrize("reference, args, message", [
    ('[reference]\ntype = "expression"\nx = "t"\ny = "sin(t / 50)"\nz = "0.1 * t"\n', (),
     "--reference: an expression reference has no C generator"),
    ("", ("--fmu",), "--reference: the FMUs take the reference's jet as inputs"),
])
def test_a_reference_without_a_generator_is_one_line(tmp_path, reference, args, message):
    scenario = tmp_path / "mine.toml"
    scenario.write_text(reference)
    done = subprocess.run([sys.executable, "-m", "auvsim", "export", str(scenario), "--reference", *args,
                           "--out", "new"], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert not (tmp_path / "new").exists()


def test_the_page_says_what_is_compared():
    page = " ".join((REPO / "docs" / "export.md").read_text().split())
    words = {6: "six"}
    assert f"at {RANDOM_TIMES:,} random times".replace(",", " ") in page
    assert f"bit for bit, for {words[len(CASES)]} references" in page
