"""docs/performance.md's sections on the runs in lanes and on the build and the test suite say what their
measurement files hold (benchmarks/lanes_report.py renders the first from docs/lanes_performance.json,
benchmarks/build_report.py the second from docs/compile_performance.json, docs/step_build_performance.json and
docs/test_durations.json)."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"


def _module(name):
    if str(REPO / "benchmarks") not in sys.path:  # the renderers import each other, as report.py runs them
        sys.path.insert(0, str(REPO / "benchmarks"))
    spec = importlib.util.spec_from_file_location(name, REPO / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _build_report():
    return _module("build_report")


@pytest.mark.parametrize("name, heading", [("build_report", "## The build and the test suite"),
                                           ("lanes_report", "## Runs in SIMD lanes")])
def test_the_sections_are_rendered_from_their_files(name, heading):
    section = "\n".join(_module(name).section(DOCS))
    assert heading in section
    assert section in (DOCS / "performance.md").read_text(), (
        f"docs/performance.md's section {heading!r} is stale: run `python benchmarks/run.py --report-only`")


@pytest.mark.parametrize("name", ["compile_performance.json", "test_durations.json", "lanes_performance.json",
                                  "step_build_performance.json"])
def test_every_measurement_names_its_machine(name):
    data = json.loads((DOCS / name).read_text())
    runs = [data] if "machine" in data else list(data.values())
    assert runs
    for run in runs:
        assert run["machine"]["cpu"] and run["machine"]["date"], run["machine"]


def test_a_changed_number_makes_the_section_differ(tmp_path):
    """The check above can fail: one changed timing changes the rendered text."""
    module = _build_report()
    data = json.loads((DOCS / "compile_performance.json").read_text())
    (tmp_path / "compile_performance.json").write_text(json.dumps(data))
    before = module.section(tmp_path)
    data["files"][0]["median_s"] += 1.0
    (tmp_path / "compile_performance.json").write_text(json.dumps(data))
    assert module.section(tmp_path) != before
