"""README.md, read by a test: its code blocks run, its command synopses are the parser's, its numbers are checked.

The pages that took README's long sections (issue 27: docs/findings.md, docs/usage.md, docs/architecture.md)
are read with it, as one text: their numbers are checked the same way.

* ``sh`` blocks: the install and test commands, which ``.ci/run`` runs as written.
* ``console`` blocks: every ``$`` command runs (in a temporary folder), and what the prose says they
  write is there, of the sizes it states.
* ``python`` blocks: executed.
* ``text`` blocks: the command synopses; every option and choice they name is the parser's.
* Every number of the prose is either one of :data:`CHECKS` (held against data: a run made here, a
  stored reviewed reference, the benchmarks' records, a constant of the code) or an identifier
  (an equation, section or figure number, a name such as D1-D7 or k4, a date, a timing whose machine
  is named): ``test_every_number_is_checked`` fails on any other.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import auvsim

REPO = Path(__file__).resolve().parent.parent
#: README and the pages read with it (their blocks and prose as one text).
PAGES = ("README.md", "docs/findings.md", "docs/usage.md", "docs/architecture.md")
README = "\n\n".join((REPO / page).read_text() for page in PAGES)
FENCE = re.compile(r"^```(\w+)\n(.*?)^```\n", re.S | re.M)


def blocks(language):
    return [body for lang, body in FENCE.findall(README) if lang == language]


def _spaced(pattern):
    """A pattern whose spaces match any run of white space (the README's lines break anywhere)."""
    return pattern.replace(" ", r"\s+")


def prose():
    """README without its fenced blocks, inline code and link targets (their characters blanked, so that
    positions stay those of README)."""
    text = README
    for pattern in (FENCE, re.compile(r"`[^`\n]*`"), re.compile(r"\]\([^)]*\)")):
        text = pattern.sub(lambda m: " " * len(m.group(0)), text)
    return text


# --- the blocks ----------------------------------------------------------------------------------
def test_the_install_and_test_commands_are_what_ci_runs():
    """.ci/run runs the test command's every step, in order (its venv at a path of its own)."""
    install, tests, docs = blocks("sh")
    assert docs.strip() == 'pip install ".[docs]" && sphinx-build -W -b html docs docs/_build/html'
    assert install.strip() == ("python3 -m venv .venv && . .venv/bin/activate && pip install . && "
                               "auvsim run paper_remedied --out out")
    assert tests.strip() == 'python3 -m venv .venv && . .venv/bin/activate && pip install ".[test]" && pytest'
    ci = (REPO / ".ci" / "run").read_text()
    bare = ci.replace('"', "")  # .ci/run quotes its venv's path: compare without the quotes
    steps = [step.strip().replace(".venv", "$venv").replace('"', "") for step in tests.split("&&")]
    positions = [bare.find(step) for step in steps[:2]] + [bare.find("pip install .[test] && pytest")]
    assert all(p >= 0 for p in positions) and positions == sorted(positions), (steps, positions)
    assert ci.rstrip().endswith('pip install ".[test]" && pytest')
    assert 'auvsim = "auvsim.__main__:run"' in (REPO / "pyproject.toml").read_text()  # the `auvsim` command


def _commands():
    (console,) = blocks("console")
    return [line[2:] for line in console.splitlines() if line.startswith("$ ")]


@pytest.fixture(scope="module")
def quick_start(tmp_path_factory):
    """The Quick start's commands, run in a folder of their own (``auvsim`` is ``python -m auvsim``)."""
    folder = tmp_path_factory.mktemp("readme")
    for command in _commands():
        words = shlex.split(command)
        assert words[0] == "auvsim", command
        done = subprocess.run([sys.executable, "-m", "auvsim", *words[1:], "--no-progress"] if words[1] == "run"
                              else [sys.executable, "-m", "auvsim", *words[1:]], cwd=folder, capture_output=True,
                              text=True, timeout=900)
        assert done.returncode == 0, f"{command}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"
    return folder


def test_the_quick_start_writes_what_the_page_says(quick_start):
    assert _commands() == ["auvsim run paper_remedied --out out", "auvsim report out/result.nc --out out/report.html",
                           "auvsim run remus100_fins --out remus100_fins"]
    named = re.findall(r"`(out/[\w.]+|path_\w+\.png|errors\.png|velocities\.png|inputs\.png|regulation\.png)`",
                       README.split("## Quick start")[1].split("##")[0])
    assert len(named) >= 9
    for name in named:
        assert (quick_start / "out" / Path(name).name).is_file(), name
    assert (quick_start / "remus100_fins" / "actuators.png").is_file()
    assert not (quick_start / "out" / "actuators.png").exists()


def test_the_python_block_runs(tmp_path, monkeypatch, capsys):
    (code,) = blocks("python")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})  # noqa: S102  (the project's own README)
    assert (tmp_path / "result.nc").is_file() and "x" in capsys.readouterr().out


def test_the_command_synopses_are_the_parser_s():
    from auvsim.commands import cli  # noqa: PLC0415

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")  # noqa: SLF001  (argparse has no public view)
    (text,) = blocks("text")
    commands = re.split(r"\n(?=auvsim )", text.strip())
    assert {c.split()[1] for c in commands} == set(sub.choices)  # every command, once
    for command in commands:
        name = command.split()[1]
        options = {o: a for a in sub.choices[name]._actions for o in a.option_strings}  # noqa: SLF001
        named = re.findall(r"(--[\w-]+)(?: ([\w.:/|-]+))?", command)
        for option, choices in named:
            assert option in options, f"auvsim {name}: no option {option}"
            allowed = options[option].choices
            if allowed and "|" in choices:
                assert set(choices.split("|")) == set(allowed), (name, option, choices)
        # and every option of the command is in its synopsis
        missing = sorted(set(options) - {o for o, _ in named} - {"-h", "--help"})
        assert not missing, f"README's synopsis of auvsim {name} lacks {missing}"


# --- the numbers ---------------------------------------------------------------------------------
def _value(text):
    return float(text.replace(" ", "").replace("−", "-"))


def _decimals(text):
    mantissa = text.split("e")[0]
    return len(mantissa.split(".")[1]) if "." in mantissa else 0


def agrees(text, value, slack=1.0):
    """``text`` (a number as the README prints it) is ``value`` rounded to the digits it shows (``slack``
    times half a unit of its last digit)."""
    shown = _value(text)
    unit = 10.0 ** -_decimals(text) * (10.0 ** int(text.split("e")[1]) if "e" in text else 1.0)
    return abs(shown - value) <= slack * 0.5 * unit * (1 + 1e-9)


@dataclass(frozen=True)
class Check:
    """A claim of README: ``pattern`` (its numbers as groups) and what they must be."""

    pattern: str
    expected: object  # callable (data) -> value or tuple of values; True for a statement checked otherwise
    slack: float = 1.0


def _corner_errors(metrics):
    return [metrics["corners"][c]["E_max"] for c in "bcdef"]


def _spiral(disturbed):
    sc = auvsim.load_scenario("on_spiral")
    if not disturbed:
        sc = sc.updated({"disturbance": {"constant": [0.0] * 5}})
    ds = auvsim.simulate(sc, progress=False)
    t, E = ds["time"].values, ds["E"].values
    on = t < sc.trajectory.corners[0][1]  # until corner a
    return float(E[on].max()), float(E[on & (t >= 100.0)].max()), ds.attrs["event"]


class Data:
    """What the checks read, computed once."""

    def __init__(self, folder):
        self.folder = folder
        self.metrics = json.loads((folder / "out" / "metrics.json").read_text())
        from auvsim.core import results  # noqa: PLC0415

        self.result = results.load(folder / "out" / "result.nc")
        exact = auvsim.load_scenario("paper_exact")
        self.start = auvsim.evaluate(exact, 0.0, exact.initial_state())
        free = auvsim.simulate(exact.updated({"events": {"det_threshold": 0.0, "det_sign_change": False}}),
                               progress=False)
        self.diverged = free.attrs["event"], json.loads(free.attrs["event_json"])
        self.exact_event = json.loads(auvsim.simulate(exact, progress=False).attrs["event_json"])
        self.spiral = {False: _spiral(False), True: _spiral(True)}
        on = auvsim.load_scenario("on_spiral")
        track = auvsim.simulate(on.updated({"disturbance": {"constant": [0.0] * 5},
                                            "integrator": {"t_final": 900.0}}), record_every=100, progress=False)
        self.det_track = float(np.median(track["decoupling_det"].values))
        x0 = list(on.initial.position)
        self.offset = auvsim.simulate(on.updated({"initial": {"position": [x0[0] + 0.5, *x0[1:]]}}),
                                      progress=False).attrs["event"]
        self.remus = json.loads((REPO / "tests" / "reference" / "remus100_study.json").read_text())["rows"]
        self.pairs = json.loads((REPO / "docs" / "tuning" / "validation_pairs.json").read_text())
        self.scan = json.loads((REPO / "docs" / "tuning" / "q2_scan.json").read_text())
        self.campaign_bench = json.loads((REPO / "docs" / "campaign_performance.json").read_text())
        self.tuning_doc = (REPO / "docs" / "tuning_performance.md").read_text()
        from auvsim.campaign import outcomes  # noqa: PLC0415
        from auvsim.commands import cli  # noqa: PLC0415

        self.threshold = outcomes.THRESHOLD_M  # the project's "within 2 m at the corners"
        bad = folder / "bad.toml"
        bad.write_text("[vehicle]\nm11 = -1\n")
        self.bad_file_status = cli.main(["run", str(bad), "--out", str(folder / "bad_out")])

    def remus_worst(self, row, corners="bcdef"):
        c = self.remus[row]["corner_E_max_m"]
        return max(c[k] for k in corners if c[k] is not None)

    def rudder_moment(self):
        """The REMUS's yaw moment from its rudder at 20 deg, straight ahead at 1 m/s (N m)."""
        from remus100_functions import P0, functions  # noqa: PLC0415

        N = functions()["act"]([0.0, math.radians(20.0), 0.0], [1.0, 0, 0, 0, 0, 0], P0)
        return abs(float(N[5]))

    def tuning_ratio(self, label):
        row = next(line for line in self.tuning_doc.splitlines() if line.startswith(f"| {label}"))
        return float(row.rstrip(" |").split("|")[-1])


def _tuned_gain():
    def run(d):
        runs = d.pairs["runs"]
        mean = {k: np.mean([r["corner_E_max_b_f"] for r in v]) for k, v in runs.items()}
        return (100 * (1 - mean["bio, k A B tuned (q3_bio)"] / mean["bio, paper's gains"]), d.pairs["samples"],
                100 * (1 - mean["bio, k A B tuned (q3_bio)"] / mean["linear, k A B tuned (q3_linear)"]))
    return run


def _bio_pairs(d):
    pair = d.pairs["pairs"]["bio, k A B tuned (q3_bio) - linear, k A B tuned (q3_linear)"]["corner_E_max_b_f"]
    return pair["a_smaller"], pair["runs"]


def _scan(d):
    faithful = d.scan["settings"]["events on (faithful)"]
    t_end = max(r["t_end"] for r in faithful["runs"])
    assert not any(r["completed"] for r in faithful["runs"])
    return len(faithful["runs"]), math.ceil(t_end * 10) / 10  # the paper's gains and 200 draws; "past 2.6 s"


def _remus_tuned_claim():
    """README's REMUS sentence: the paper's law and the best LOS baseline at their REMUS tunings (question 4)."""
    tuned = _baselines()["remus100_tuned_campaigns"]
    best = min(("los_pid", "ilos_pid", "alos_smc", "pvs_autopilots"), key=lambda f: tuned[f]["worst_corner_E_median"])
    horizon = auvsim.load_scenario("remus100_fins_rounded").integrator.t_final
    if any(tuned[f]["worst_corner_E_minus_paper"]["smaller_than_paper"] > 0 for f in tuned if f != "paper"):
        return None  # "holds them closer" must hold in every start
    return (tuned["paper"]["worst_corner_E_median"], tuned[best]["worst_corner_E_median"],
            100 * tuned["paper"]["delta_r_time_saturated_median"] / horizon,
            100 * tuned[best]["delta_r_time_saturated_median"] / horizon)


def _baselines():
    """docs/baselines/summary.json: the numbers of docs/baselines.md §7 (examples/baselines_summary.py)."""
    return json.loads((REPO / "docs" / "baselines" / "summary.json").read_text())


def _build_minutes(d):
    return True  # a timing, its machine and date named (README: "measured on ..."); not asserted


CHECKS = (
    Check(r"the generated C \(about (\d+ \d{3}) lines\)",
          lambda d: sum(len(p.read_text().splitlines()) for p in (REPO / "generated").glob("*.c")), slack=20000),
    Check(r"about (3) minutes on two cores \((170) s, measured on a (2)-core AMD EPYC VM, 2026-12-24,",
          _build_minutes),
    Check(r"compressed NetCDF, ([\d.]+) MB for the default run recorded\s+every step, (\d+ \d{3}) samples",
          lambda d: ((d.folder / "out" / "result.nc").stat().st_size / 1e6, d.result.sizes["time"])),
    Check(r"one interactive HTML page of it \(([\d.]+) MB",
          lambda d: (d.folder / "out" / "report.html").stat().st_size / 1e6),
    Check(r"q_d and r_d of about (10) rad/s and tau_u of about\s+(-\d+) N",
          lambda d: (round((d.start["q_d"] + d.start["r_d"]) / 2), d.start["tau"][0])),
    Check(r"changes sign after ([\d.]+) s", lambda d: d.exact_event["time"]),
    Check(r"the step from t = ([\d.]+) s \(pitch (\d+) deg, q = (\d+) rad/s\) throws the pitch past\s+(90) deg",
          lambda d: (d.diverged[1]["time"], math.degrees(d.diverged[1]["state"]["theta"]),
                     d.diverged[1]["state"]["q"], 90.0) if d.diverged[0] == "diverged" else None),
    Check(r"to corner b\s+within (2) m", lambda d: d.threshold),
    Check(r"a (60) s shaped start of the\s+reference, and input limits of (500) N / (100) N m / (200) N m",
          lambda d: (auvsim.load_scenario("paper_remedied").reference.initial_blend_time,
                     *auvsim.load_scenario("paper_remedied").limits.tau_max)),
    Check(r"completes all (1600) s with \|theta\| <= ([\d.]+) deg and a position error of ([\d.]+) m at each",
          lambda d: (d.metrics["t_end"] if d.metrics["completed"] else None, d.metrics["theta_max_deg"],
                     max(_corner_errors(d.metrics)) if np.ptp(_corner_errors(d.metrics)) < 0.01 else None)),
    Check(r"The paper claims within (2) m", lambda d: d.threshold if "within 2 m at the corners" in
          (REPO / "docs" / "claims.md").read_text() else None),
    Check(r"without the disturbance to ([\d.e-]+) m, and below ([\d.e-]+) m after (100) s; with the paper's\s+"
          r"disturbance to ([\d.e-]+) m \(([\d.e-]+) m after (100) s\)",
          lambda d: (*d.spiral[False][:2], 100.0, *d.spiral[True][:2], 100.0)
          if d.spiral[True][2] == "decoupling_singularity" else None),
    Check(r"It is only about ([\d.]+) on the track at (1) m/s, so even a ([\d.]+) m start",
          lambda d: (d.det_track, 1.0, 0.5) if d.offset == "decoupling_singularity" else None),
    Check(r"derived from the six-DOF one\s+at (1) m/s", lambda d: auvsim.load_scenario("remus100").plant.model_speed),
    Check(r"corners rounded to (25) m, k4 = (2)", lambda d: (
        auvsim.load_scenario("remus100_fins_rounded").reference.corner_radius,
        auvsim.load_scenario("remus100_fins_rounded").controller.k[3])),
    Check(r"At (1) m/s the rudder gives at most ([\d.]+) N m and the\s+tightest turn has a radius of ([\d.]+) m",
          lambda d: (1.0, d.rudder_moment(),
                     18.9 if "approx(18.9, abs=0.05)" in (REPO / "tests" / "test_remus100_open_loop.py").read_text()
                     else None)),
    Check(r"The law misses the corners by (\d+) m with the fins", lambda d: d.remus_worst("remedied, fins")),
    Check(r"meet the\s+paper's (2) m \(([\d.]+) m at the corners\), but only by asking for (\d+) N m of yaw moment",
          lambda d: (d.threshold, d.remus_worst("remedied, forces, paper's limits"),
                     d.remus["remedied, forces, paper's limits"]["peak_demand"]["tau_r"])),
    Check(r"With the corners rounded to (25) m the paper's gains track every corner\s+within (2) m",
          lambda d: (25.0, d.threshold) if d.remus_worst("remedied, fins, corners 25 m", "abcdef") < d.threshold
          and auvsim.load_scenario("remus100_fins_rounded").reference.corner_radius == 25.0 else None),
    Check(r"k4 = (2) brings corners b-f to ([\d.]+) m",
          lambda d: (2.0, d.remus_worst("remedied, fins, corners 25 m, k4 = 2"))),
    Check(r"equal to the compiled loop to a\s+relative (1e-12)",
          lambda d: 1e-12 if "rtol=1e-12" in (REPO / "tests" / "test_backend.py").read_text() else None),
    Check(r"Ctrl-C: exit status (130)", lambda d: __import__("auvsim.commands.cli").commands.cli.EXIT_INTERRUPTED),
    Check(r"exits with status (130) \(Ctrl-C\) or (143)\s+\(SIGTERM\)", lambda d: tuple(
        __import__("auvsim.interrupts").interrupts.exit_status(s) for s in (signal.SIGINT, signal.SIGTERM))),
    Check(r"and exit\s+status (2)\.", lambda d: d.bad_file_status),
    Check(r" \((\d+) MB\) of memory is refused before the run", lambda d: auvsim.scenario.Output().max_record_mb),
    Check(r"Playback is (100)x real time, slowed to (5)x around each corner. The default run gives (\d+) frames at\s+"
          r"(10) fps", lambda d: _animation(d)),
    Check(r"any run's page stays under (8) MB",
          lambda d: __import__("auvsim.outputs.html_page").outputs.html_page.PAGE_LIMIT_BYTES / 1e6),
    Check(r"the (2) m-at-the-corners rate", lambda d: d.threshold),
    Check(r"cuts its corner errors by (\d+) % on an independent\s+validation sample of (\d+) conditions, and, tuned, "
          r"the bio-inspired regulator beats tuned linear\s+regulation at the corners by ([\d.]+) %, in (\d+) of (\d+)"
          r" paired conditions; none of (\d+) gain sets takes\s+the faithful exact law past ([\d.]+) s",
          lambda d: (*_tuned_gain()(d), *_bio_pairs(d), *_scan(d))),
    Check(r"t, the (\d+) states of the paper's\s+vehicle", lambda d: len(auvsim.STATE_NAMES)),
    Check(r"holds corners b-f within 2 m in ([\d.]+) % of the conditions",
          lambda d: 100 * _baselines()["paired"]["paper"]["within_2m_at_b_f"]),
    Check(r"tuned alike and flown over (\d+) other conditions, in\s+([\d.]+) % against at most ([\d.]+) %",
          lambda d: (_baselines()["tuned_campaigns"]["paper"]["runs"],
                     100 * _baselines()["tuned_campaigns"]["paper"]["within_2m_at_b_f"],
                     100 * max(_baselines()["tuned_campaigns"][f]["within_2m_at_b_f"]
                               for f in ("los_pid", "ilos_pid", "alos_smc")))),
    Check(r"They complete (100) % \(the paper's law ([\d.]+) %\)",
          lambda d: tuple(100 * _baselines()["paired"][f]["completed"] for f in ("los_pid", "paper"))),
    Check(r"peak commanded surge force of (\d+) N against (\d+) N and no time beyond the input limits \(([\d.]+) s\)",
          lambda d: (_baselines()["paired"]["los_pid"]["tau_u_peak_commanded_median"],
                     _baselines()["paired"]["paper"]["tau_u_peak_commanded_median"],
                     _baselines()["paired"]["paper"]["time_beyond_limits_median"])),
    Check(r"at the corners\*\* \(([\d.]+) m\s+against ([\d.]+) m and ([\d.]+) m at (0.5) m/s, where it completes in (\d) of "
          r"(\d) directions\)",
          lambda d: (*(_baselines()["currents"]["constant"][f]["0.5"]["worst_corner_E_median"]
                       for f in ("paper", "ilos_pid", "alos_smc")), 0.5,
                     round(_baselines()["currents"]["constant"]["paper"]["0.5"]["completed"] * 8),
                     _baselines()["currents"]["constant"]["paper"]["0.5"]["runs"])),
    Check(r"no navigation filter the paper's law loses (\d+) of (\d+) runs, they none",
          lambda d: (sum(round(v["paper"]["runs"] * (1 - v["paper"]["completed"])) for v in _baselines()["sensors"].values()),
                     sum(v["paper"]["runs"] for v in _baselines()["sensors"].values()))
          if all(v[f]["completed"] == 1 for v in _baselines()["sensors"].values() for f in ("los_pid", "ilos_pid", "alos_smc"))
          else None),
    Check(r"every family tuned alike, it holds them at ([\d.]+) m against ([\d.]+) m for the best\s+baseline, with its "
          r"rudder saturated (\d+) % of the run against (\d+) %",
          lambda d: _remus_tuned_claim()),
    Check(r"Paired over (\d+) conditions, and with every family tuned alike",
          lambda d: _baselines()["paired"]["los_pid"]["runs"]),
    Check(r"In currents up to ([\d.]+) m/s the paper's law beats",
          lambda d: max(float(s) for s in _baselines()["currents"]["constant"]["paper"])),
    Check(r"the baseline controllers' (\d+) states", lambda d: len(auvsim.manifest.STATE.group_names("baseline"))),
    Check(r"\(-O2, hidden symbol visibility", lambda d: True if "'optimization=2'" in (REPO / "meson.build").read_text()
          else None),
    Check(r"is pinned \((3\.8\.2)\)", lambda d: True if 'casadi==3.8.2' in (REPO / "pyproject.toml").read_text()
          else None),
    Check(r"classical RK4 \(default h = ([\d.]+) s\)", lambda d: auvsim.scenario.Integrator().h),
    Check(r"on a (2)-core Intel Xeon VM at (2\.0) GHz, a (1000)-run robustness campaign took (\d+) s on (2) threads, and\s+"
          r"the exact gradient with respect to (10) parameters cost ([\d.]+) plain runs in forward mode and ([\d.]+) "
          r"by the\s+adjoint sweep",
          lambda d: (d.campaign_bench["machine"]["cpus"], 2.0, d.campaign_bench["large_campaign"]["runs"],
                     d.campaign_bench["large_campaign"]["seconds"], 2.0, 10.0,
                     d.tuning_ratio("objective and gradient, 10 directions, 1 thread"),
                     d.tuning_ratio("the same gradient by the adjoint sweep"))),
)


def _animation(d):
    from auvsim.outputs import animate  # noqa: PLC0415

    t = d.result["time"].values
    corners = [c for _, c in auvsim.load_scenario("paper_remedied").trajectory.corners]
    line = animate.timeline(float(t[0]), float(t[-1]), [("", c) for c in corners])
    return animate.SPEED, animate.CORNER_SPEED, line.frames, animate.FPS


#: Numbers that are names, not quantities: equation, section and figure numbers, D1-D7, k4, 3-D, 5-DOF,
#: x86-64, AVX-512 and AVX2, REMUS 100, dates, IP addresses, plotly.js's name, the commands' list.
IDENTIFIERS = (r"Eqs?\. \d+(-\d+)?", r"§\d+", r"Figs?\. \d+(-\d+)?", r"Section \d+", r"D\d(-D\d)?", r"\bk\d\b",
               r"\b\d-D\b", r"\d-DOF", r"x86-64", r"AVX-512", r"AVX2", r"REMUS 100", r"\d{4}-\d{2}-\d{2}",
               r"127\.0\.0\.1", r"Figs\. 3-17", r"SHA-256", r"Fletcher-32")
NUMBER = re.compile(r"(?<![\w.])-?\d{1,3}(?: \d{3})+(?![\d.])|(?<![\w.])-?\d+(?:\.\d+)?(?:e-?\d+)?(?![\w])")


@pytest.fixture(scope="module")
def data(quick_start):
    return Data(quick_start)


@pytest.mark.parametrize("check", CHECKS, ids=lambda c: c.pattern[:40])
def test_a_claim_of_the_page_holds(check, data):
    text = prose()
    match = re.search(_spaced(check.pattern), text)
    assert match, f"README no longer says {check.pattern!r}: change the check with the text"
    expected = check.expected(data)
    assert expected is not None, f"the data do not support {match.group(0)!r}"
    if expected is True:
        return
    values = expected if isinstance(expected, tuple) else (expected,)
    shown = match.groups()
    assert len(shown) == len(values), (shown, values)
    for text_value, value in zip(shown, values):
        assert agrees(text_value, float(value), check.slack), f"README says {text_value}, the data give {value}"


def test_every_number_is_checked():
    text = prose()
    covered = np.zeros(len(text), dtype=bool)
    for pattern in (*(c.pattern for c in CHECKS), *IDENTIFIERS):
        for m in re.finditer(_spaced(pattern), text):
            covered[m.start():m.end()] = True
    loose = [(m.group(0), text[max(0, m.start() - 40):m.end() + 20].replace("\n", " "))
             for m in NUMBER.finditer(text) if not covered[m.start():m.end()].all()]
    assert not loose, "numbers of README that no check holds (add a check, or drop the number):\n" + "\n".join(
        f"  {n!r} in ...{context}..." for n, context in loose)


def test_the_checker_can_fail():
    assert agrees("1.84", 1.8449) and not agrees("1.84", 1.8451)
    assert agrees("3.4e-3", 0.003412) and not agrees("3.4e-3", 0.00346)
    assert agrees("160 001", 160001) and not agrees("-2134", -2134.6)
    assert NUMBER.findall("a 49.4 MB file of 160 001 rows, 3.5e-3 m") == ["49.4", "160 001", "3.5e-3"]
    assert os.path.isfile(REPO / "README.md")
