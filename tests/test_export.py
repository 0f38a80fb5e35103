"""``auvsim export`` (docs/export.md): the exported controller and plant, built with the strict flags of their
Makefile, driven in a C harness (tests/c/export_harness.c) by the exogenous rows of a run, give
``auvsim.simulate``'s trajectory bit for bit: the default scenario, the REMUS 100 with forces, and sampled
control with sensors, where the discrete controller a vehicle runs (``<prefix>_controller_step``) is the loop's.
"""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from export_harness import (
    RECORD_EVERY,
    SAMPLED,
    export_and_build,
    host_compiler,
    run,
    same_bits,
    simulated,
    write_inputs,
)

import auvsim
from auvsim.export import ExportError, write_library

HARNESS_DIR = Path(__file__).resolve().parent / "c"


@pytest.mark.slow
@pytest.mark.parametrize("name, changes, modes", [
    ("paper_remedied", {}, (0,)),
    ("remus100", {}, (0,)),
    ("paper_remedied", SAMPLED, (0, 1)),
    ("paper_remedied_navigated", {"integrator": {"sample_period": 0.1}}, (1,)),
    ("paper_remedied_navigated", {"integrator": {"sample_period": 0.1}, "navigation": {"filter": "model_aided"}},
     (1,)),
    ("remus100", {"sensors": {"enabled": True}, "navigation": {"enabled": True},
                  "integrator": {"sample_period": 0.1}}, (1,)),
    ("remus100_fins", {}, (0,)),
    ("remus100_fins", {"current": {"type": "constant", "speed": 0.2, "direction_deg": 60.0}}, (0,)),
    ("remus100_fins_ilos_pid", {}, (0,)),
    ("remus100_fins_pvs_autopilots", {}, (0,)),
], ids=["default", "remus100", "sampled_with_sensors", "sampled_with_the_navigation_filter",
        "sampled_with_the_model_aided_filter", "remus100_sampled_with_the_navigation_filter", "remus100_fins",
        "remus100_fins_in_a_current", "remus100_fins_ilos_pid", "remus100_fins_pvs_autopilots"])
def test_the_exported_controller_and_plant_give_the_simulation_bit_for_bit(tmp_path, name, changes, modes):
    if host_compiler() is None:
        pytest.skip("no C compiler")
    sc = auvsim.load_scenario(name)
    if changes:
        sc = sc.updated(changes)
    info, harness = export_and_build(sc, tmp_path / "export")
    ds, expected = simulated(sc)
    n_steps = sc.integrator.steps
    assert len(expected) == n_steps // RECORD_EVERY + 1  # the run completed: every row is compared
    for mode in modes:
        inputs = write_inputs(sc, info, tmp_path / "inputs.bin", mode, n_steps)
        states = run([harness], inputs, tmp_path / "states.bin", len(sc.layouts.state))
        assert not np.array_equal(states[-1], states[0])  # the harness moved
        assert same_bits(states, expected), (
            f"mode {mode}: first differing row {np.argmax(np.any(states != expected, axis=1))} of {len(states)}")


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
                                                                    "export.json", "fmi3"]
    assert sorted(p.name for p in (tmp_path / "fmu" / "fmi3").iterdir()) == ["auvsim_controller.fmu",
                                                                             "auvsim_plant.fmu"]


@pytest.mark.parametrize("args, message", [
    (("paper_remedied", "--out", "."), "exists and holds other files (mine.txt)"),
    (("paper_remedied", "--out", "new", "--prefix", "Bad-Name"), "--prefix 'Bad-Name': a C identifier prefix"),
    (("paper_remedied_navigated", "--fmu", "--out", "new"), "the FMUs do not carry the navigation filter"),
])
def test_bad_input_is_one_line(tmp_path, args, message):
    (tmp_path / "mine.txt").write_text("keep me")
    done = _auvsim("export", *args, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert not (tmp_path / "new").exists()


def _symbols(library):
    out = subprocess.run(["nm", "-P", str(library)], capture_output=True, text=True, check=True).stdout
    return [line.split()[:2] for line in out.splitlines() if len(line.split()) >= 2 and not line.endswith(":")]


def test_no_globals_no_allocation_every_symbol_prefixed_and_reentrant(tmp_path):
    """What docs/export.md §2 says of the library, checked on the objects: its only data are read-only, it calls
    no allocator, every symbol it defines carries its prefix (two exports link into one program), and two
    controllers stepped interleaved each give the bits they give alone (tests/c/export_two_controllers.c)."""
    cc = host_compiler()
    if cc is None or shutil.which("nm") is None:
        pytest.skip("no C compiler or nm")
    for prefix, name in (("one", "paper_remedied"), ("two", "remus100")):
        folder = tmp_path / prefix
        write_library(auvsim.load_scenario(name), folder, prefix=prefix)
        subprocess.run(["make", f"CC={cc}"], cwd=folder, check=True, capture_output=True)
        symbols = _symbols(folder / f"lib{prefix}_controller.a") + _symbols(folder / f"lib{prefix}_plant.a")
        kinds = {kind for _, kind in symbols}
        assert kinds <= {"T", "t", "R", "r", "U"}, kinds  # code, read-only data, undefined: no .data, no .bss
        undefined = {s for s, kind in symbols if kind == "U"}
        assert not undefined & {"malloc", "calloc", "realloc", "free"}, undefined
        assert all(s.startswith(f"{prefix}_") for s, kind in symbols if kind in ("T", "R")), \
            [s for s, kind in symbols if kind in ("T", "R") and not s.startswith(f"{prefix}_")]
    program = tmp_path / "two_in_one"
    subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-Wall", "-Wextra", "-Werror", "-pedantic",
                    "-I", str(tmp_path / "one" / "include"), "-I", str(tmp_path / "two" / "include"),
                    str(HARNESS_DIR / "export_two_controllers.c"), "-L", str(tmp_path / "one"), "-L",
                    str(tmp_path / "two"), "-lone_controller", "-ltwo_controller", "-lm", "-o", str(program)],
                   check=True)
    done = subprocess.run([str(program)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stdout


def test_the_page_gives_the_benchmark_as_measured():
    """docs/export.md §7 quotes docs/export_performance.json (python benchmarks/export.py), with its machine."""
    import json  # noqa: PLC0415

    docs = Path(__file__).resolve().parent.parent / "docs"
    page = " ".join((docs / "export.md").read_text().split())
    bench = json.loads((docs / "export_performance.json").read_text())
    median = lambda key: bench[key]["median"]  # noqa: E731
    assert f"measured on an {bench['machine']['cpu']} with two cores on {bench['machine']['date'][:10]}" in page
    assert f"({bench['rounds']} rounds)" in page
    assert f"takes {median('ns_per_controller_step'):.0f} ns per call" in page
    assert f"({bench['ns_per_controller_step']['min']:.0f}-{bench['ns_per_controller_step']['max']:.0f})" in page
    assert f"together {median('ns_per_exported_closed_loop_step'):.0f} ns per step" in page
    assert f"simulation's loop {median('ns_per_simulation_loop_step'):.0f} ns per step" in page
    r = bench["ratio_controller_step_to_loop_step"]
    assert f"is {r['median']:.2f} times the loop's step" in page and f"{r['min']:.2f}-{r['max']:.2f}" in page
