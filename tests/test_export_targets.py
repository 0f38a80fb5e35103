"""The exported controller of paper_remedied on embedded targets (docs/export.md §4), with Debian's cross
toolchains (``.ci/run`` installs them; without them these tests skip, naming what is missing):

* it compiles with the strict flags for a Cortex-M4F and a Cortex-M7, and its flash, RAM and stack are the
  numbers docs/export.md gives (held exactly where the compiler is the version the page names);
* the closed-loop harness built for aarch64 and run under qemu-user gives the x86-64 harness's bits, which are
  ``auvsim.simulate``'s (tests/test_export.py), for the default scenario and sampled control with sensors;
* one controller step is the number of aarch64 instructions the page gives, within 2 % (the math library's
  paths depend on the data).
"""

import re
from pathlib import Path

import export_targets as targets
import numpy as np
import pytest
from export_harness import SAMPLED, export_and_build, run, same_bits, simulated, write_inputs

import auvsim
from auvsim.export import write_library

PAGE = " ".join((Path(__file__).resolve().parent.parent / "docs" / "export.md").read_text().split())


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export") / "paper_remedied"
    write_library(auvsim.load_scenario("paper_remedied"), folder)
    return folder


@pytest.fixture(scope="module")
def navigated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export") / "paper_remedied_navigated"
    write_library(auvsim.load_scenario("paper_remedied_navigated"), folder)
    return folder


def _skip_without(*tools):
    absent = targets.missing(*tools)
    if absent:
        pytest.skip(f"{', '.join(absent)} not installed (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi "
                    "gcc-aarch64-linux-gnu qemu-user; .ci/run does)")


def _number(n):
    return f"{n:,}".replace(",", " ")


@pytest.mark.parametrize("which, flash, ram", [("plain", 64 * 1024, 4096), ("navigated", 1024 * 1024, 64 * 1024)])
def test_the_controller_fits_a_cortex_m4f_and_a_cortex_m7(exported, navigated, tmp_path, which, flash, ram):
    _skip_without(targets.ARM_GCC, "arm-none-eabi-size")
    version = targets.compiler_version(targets.ARM_GCC)
    rows = PAGE.split("| core, with the navigation filter |")
    page = rows[0] if which == "plain" else rows[1]  # the page's first table, or its second
    for core in targets.CORES:
        size = targets.cortex_m_footprint(exported if which == "plain" else navigated, core, tmp_path / core)
        assert 0 < size["flash"] < flash and 0 < size["ram"] < ram and 0 < size["stack"] < 8192, (core, size)
        row = f"| {core} | {_number(size['flash'])} | {_number(size['ram'])} | {_number(size['stack'])} |"
        if f"arm-none-eabi-gcc {version}" in PAGE:
            assert row in page, row


@pytest.mark.slow
@pytest.mark.parametrize("changes, mode", [({}, 0), (SAMPLED, 1)], ids=["default", "sampled_with_sensors"])
def test_the_harness_gives_the_same_bits_on_aarch64_under_qemu(tmp_path, changes, mode):
    _skip_without(targets.AARCH64_GCC, targets.QEMU)
    sc = auvsim.load_scenario("paper_remedied")
    if changes:
        sc = sc.updated(changes)
    info, host = export_and_build(sc, tmp_path / "export")
    cross = targets.build_aarch64(tmp_path / "export", targets.C_DIR / "export_harness.c", tmp_path / "aarch64")
    inputs = write_inputs(sc, info, tmp_path / "inputs.bin", mode, sc.integrator.steps)
    nx = len(sc.layouts.state)
    on_host = run([host], inputs, tmp_path / "host.bin", nx)
    on_aarch64 = run([targets.QEMU, cross], inputs, tmp_path / "aarch64.bin", nx)
    assert not np.array_equal(on_host[-1], on_host[0])
    assert same_bits(on_aarch64, on_host)
    assert same_bits(on_host, simulated(sc)[1])


@pytest.mark.slow
@pytest.mark.parametrize("which, sentence", [
    ("plain", r"one controller step is (\d[\d ]*) aarch64 instructions"),
    ("navigated", r"the filter every 5 steps, a step costs (\d[\d ]*) instructions on average"),
])
def test_the_instructions_of_one_step_on_aarch64(exported, navigated, tmp_path, which, sentence):
    _skip_without(targets.AARCH64_GCC, targets.QEMU)
    per_step = targets.aarch64_instructions(exported if which == "plain" else navigated, tmp_path,
                                            steps=(50, 150) if which == "plain" else (100, 300))
    stated = [int(s.replace(" ", "")) for s in re.findall(sentence, PAGE)]
    assert len(stated) == 1
    assert abs(per_step - stated[0]) <= 0.02 * stated[0], (per_step, stated)
