"""docs/getting_started.md, run as a user would follow it.

In one temporary folder, in page order: a ``toml`` block whose first line is ``# NAME`` is written to NAME;
a ``console`` block's ``$`` commands run (``auvsim`` as ``python -m auvsim``), and the lines shown under a
command are what it prints (a shown ``error:`` line: the command fails with status 2, else it succeeds);
``python`` blocks run in one namespace. The ``sh`` install block is README's.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PAGE = REPO / "docs" / "getting_started.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```\n", re.S | re.M)
pytestmark = pytest.mark.slow


def blocks():
    return FENCE.findall(PAGE.read_text())


def commands(body):
    """(command, the lines shown under it) of a console block."""
    out = []
    for line in body.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        elif line.strip():
            out[-1][1].append(line)
    return out


def run_command(command, folder):
    argv = shlex.split(command)
    assert argv[0] == "auvsim", command
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "auvsim", *argv[1:], "--no-progress"], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_page_runs_as_shown(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace, ran = {}, {"toml": 0, "console": 0, "python": 0}
    for language, body in blocks():
        if language == "toml":
            first, _, rest = body.partition("\n")
            name = first.removeprefix("# ").strip()
            assert re.fullmatch(r"[\w.]+\.toml", name), f"a toml block starts with '# NAME.toml', not {first!r}"
            (tmp_path / name).write_text(rest)
        elif language == "console":
            for command, shown in commands(body):
                proc = run_command(command, tmp_path)
                printed = " ".join((proc.stdout + proc.stderr).split())
                failing = any("error:" in line for line in shown)
                assert proc.returncode == (2 if failing else 0), (command, proc.returncode, proc.stderr[-2000:])
                for line in shown:
                    assert " ".join(line.split()) in printed, f"{command!r} did not print {line!r}:\n{printed}"
        elif language == "python":
            exec(compile(body, str(PAGE), "exec"), namespace)  # noqa: S102  (the page's own code)
        else:
            assert language == "sh", language
            continue
        ran[language] += 1
    assert ran == {"toml": 2, "console": 3, "python": 2}, ran
    assert (tmp_path / "out" / "path_xy.png").exists() and (tmp_path / "mine" / "result.nc").exists()
    assert not (tmp_path / "bad").exists()
    assert namespace["sc"].vehicle.m11 == 240.0 and namespace["ds"].attrs["event"] == "theta_limit"


def test_the_install_command_is_readmes():
    (install,) = [body for language, body in blocks() if language == "sh"]
    readme = (REPO / "README.md").read_text()
    assert install.strip() + " && auvsim run paper_remedied --out out" in readme
