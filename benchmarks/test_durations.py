"""How long the test suite takes, and where (issue 26: README's test command in at most 150 s of pytest).

    python benchmarks/test_durations.py --label serial -- -n 0
    python benchmarks/test_durations.py --label two_workers -- -n 2
    [--out docs/test_durations.json]

Runs the installed auvsim's test suite (this checkout's ``tests/``) in a subprocess, from a temporary
folder (the tests import the installed package, not the source tree), with the pytest arguments after
``--`` and a JUnit XML report, and records under ``label``: the wall time of the whole command, pytest's
count of passed, skipped, failed tests, each test file's summed duration (setup, call and teardown, as the
report gives them) and the 30 slowest tests. Other labels already in the output file are kept, so that a
measurement before a change and one after it sit side by side. A measurement, not a test; the machine and
its load are recorded with the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import common

from auvsim import files

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
#: Slowest tests kept per label.
SLOWEST = 30


def _junit(path):
    """(per-test seconds by node id, counts, the failed tests) from pytest's JUnit XML report."""
    root = ET.parse(path).getroot()
    suites = [root] if root.tag == "testsuite" else list(root)
    tests, counts, failed = {}, {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}, []
    for suite in suites:
        for key in counts:
            counts[key] += int(suite.get(key, 0))
        for case in suite.iter("testcase"):
            node = f"{case.get('classname', '')}::{case.get('name', '')}"
            tests[node] = tests.get(node, 0.0) + float(case.get("time", 0.0))
            for bad in (case.find("failure"), case.find("error")):
                if bad is not None:
                    failed.append([node, (bad.get("message") or "")[:400]])
    return tests, counts, failed


def _file_of(node):
    """``tests/test_x.py`` from a JUnit class name (``test_x`` or ``tests.test_x.Class``)."""
    parts = node.split("::")[0].split(".")
    names = [p for p in parts if p.startswith("test_")]
    return f"tests/{names[0]}.py" if names else parts[0]


def measure(pytest_args):
    with tempfile.TemporaryDirectory() as work:
        report = Path(work) / "junit.xml"
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={report}",
                   *pytest_args, str(REPO / "tests")]
        load = os.getloadavg()[0]
        started = time.perf_counter()
        done = subprocess.run(command, cwd=work, capture_output=True, text=True)
        wall = time.perf_counter() - started
        if not report.exists():
            raise SystemExit(f"pytest wrote no report (exit {done.returncode}):\n{done.stdout[-2000:]}")
        tests, counts, failed = _junit(report)
    per_file = {}
    for node, seconds in tests.items():
        per_file[_file_of(node)] = per_file.get(_file_of(node), 0.0) + seconds
    slowest = sorted(tests.items(), key=lambda kv: -kv[1])[:SLOWEST]
    return {"machine": common.machine(), "load_average_at_start": load, "load_average_at_end": os.getloadavg()[0],
            "command": ["python", "-m", "pytest", *command[3:-1], "tests"], "exit_status": done.returncode,
            "wall_s": wall, "summed_test_s": sum(tests.values()), **counts, "failed": failed,
            "per_file_s": dict(sorted(per_file.items(), key=lambda kv: -kv[1])),
            "slowest": [[node, seconds] for node, seconds in slowest],
            "summary_line": done.stdout.strip().splitlines()[-1] if done.stdout.strip() else ""}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--label", required=True, help="the key of this measurement in the output file")
    parser.add_argument("--out", default=str(REPO / "docs" / "test_durations.json"))
    parser.add_argument("pytest_args", nargs="*", help="arguments for pytest, after --")
    args = parser.parse_args(argv)
    out = Path(args.out)
    if not out.parent.is_dir():
        parser.error(f"--out {out}: no folder {out.parent}")
    result = measure(args.pytest_args)
    stored = json.loads(out.read_text()) if out.exists() else {}
    stored[args.label] = result
    files.write_text_atomic(out, json.dumps(stored, indent=1) + "\n")
    print(f"{args.label}: {result['wall_s']:.0f} s wall, {result['summed_test_s']:.0f} s summed over "
          f"{result['tests']} tests ({result['summary_line']}); exit {result['exit_status']}")
    for node, message in result["failed"]:
        print(f"  failed: {node}: {message}")
    for node, seconds in result["slowest"][:10]:
        print(f"  {seconds:7.1f} s  {node}")


if __name__ == "__main__":
    main()
