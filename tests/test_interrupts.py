"""Ctrl-C and SIGTERM never lose a result (auvsim.interrupts; issue 22, items 3-5).

The command-line tests send real signals to real processes at moments spread over a run, its
saving included, and to the whole process group of a campaign (as a terminal's Ctrl-C does), on
threads, processes and a Dask LocalCluster.  A signal that arrives must end the command with
128 + its number, with what finished saved and nothing else printed: no traceback, no "Exception
ignored", never exit 0.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim import interrupts
from auvsim.campaign import execute, spec, store
from auvsim.core import results
from auvsim.core.backend import get_backend
from auvsim.files import STAGING_PREFIX

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"


#: Where the commands run: not the repository, whose source folder ``python -m`` would import instead of the
#: installed package (it has no compiled extensions in a clean checkout: CI).
ELSEWHERE = Path(__import__("tempfile").gettempdir())


def _auvsim(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "auvsim", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ELSEWHERE, **kw)


def _clean(stderr):
    assert "Traceback" not in stderr, stderr
    assert "Exception ignored" not in stderr, stderr
    assert "falling back" not in stderr, stderr  # the compiled package, not a source folder's CasADi fallback


# --- the mechanism, in this process ---------------------------------------------------
@pytest.fixture
def interpreter_signals():
    """SIGINT and SIGTERM handled as in a fresh interpreter (a command's process) for the test, then put back:
    a pytest-xdist worker runs its tests with other handlers (SIGINT ignored)."""
    kept = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for signum, handler in kept.items():
        signal.signal(signum, handler)


def test_a_signal_raises_outside_deferred_blocks_and_only_requests_inside(interpreter_signals):
    with interrupts.handled() as installed:
        assert installed
        with pytest.raises(interrupts.Interrupted) as raised:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler runs here
        assert raised.value.signum == signal.SIGTERM and raised.value.exit_status == 143
        interrupts.clear()
        with interrupts.deferred(raise_at_end=False):
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)  # repeated: changes nothing
            time.sleep(0.05)
            assert interrupts.requested() == signal.SIGINT
        assert interrupts.requested() == signal.SIGINT  # kept for the caller to see
        interrupts.clear()
        with pytest.raises(interrupts.Interrupted), interrupts.deferred():  # a caller not written for partial results
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
    assert interrupts.requested() is None  # the outermost block clears the request
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


class _RequestingBackend:
    """The compiled backend; a stop is requested during the rollout of chunk ``at`` (counted from 1)."""

    name = "requesting"

    def __init__(self, at):
        self.inner, self.at, self.calls = get_backend("compiled"), at, 0
        self.evaluate = self.inner.evaluate

    def rollout(self, **arguments):
        self.calls += 1
        if self.calls == self.at:
            interrupts.request(signal.SIGINT)
        return self.inner.rollout(**arguments)


def test_a_stop_in_the_last_chunk_leaves_the_run_completed(on_spiral):
    sc = on_spiral.updated({"integrator": {"t_final": 5.0}})  # 500 steps: chunks of 250
    last = auvsim.simulate(sc, backend=_RequestingBackend(at=2), chunk_steps=250)
    assert last.attrs["event"] != "interrupted"
    assert last["time"].values[-1] == pytest.approx(5.0)
    middle = auvsim.simulate(sc, backend=_RequestingBackend(at=1), chunk_steps=250)
    assert middle.attrs["event"] == "interrupted"
    assert middle["time"].values[-1] == pytest.approx(2.5)
    assert interrupts.requested() is None  # simulate on its own ends its own request


def test_a_task_told_to_stop_returns_no_finished_run(tmp_path):
    c = spec.load(_long_campaign(tmp_path))
    tasks = execute.tasks_of(__import__("auvsim.campaign.design", fromlist=["plan"]).plan(c), c)
    interrupts.stop("token-a")
    records = execute.run_task(execute._payload(c, tasks[0], "token-a"))
    assert [r["status"] for r in records] == [execute.INTERRUPTED]
    finished = execute.run_task(execute._payload(c, tasks[0], "token-b"))  # another campaign's token
    assert [r["status"] for r in finished] == ["ok"]


# --- auvsim run ------------------------------------------------------------------------
def test_ctrl_c_while_the_command_imports_is_one_line(tmp_path):
    """A Ctrl-C while the command line's modules are imported, before its handlers are installed: one line
    and exit 130 (it was a traceback).  Made to happen at one import, deterministically; a Ctrl-C in the
    interpreter's own first milliseconds (its site module) is CPython's to report."""
    code = ("import runpy, sys\n"
            "class Interrupting:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'auvsim.campaign.design':\n"
            "            raise KeyboardInterrupt\n"
            "sys.meta_path.insert(0, Interrupting())\n"
            f"sys.argv = ['auvsim', 'run', '--out', {str(tmp_path / 'o')!r}]\n"
            "runpy.run_module('auvsim', run_name='__main__')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ELSEWHERE)
    assert done.returncode == 130 and done.stderr == "auvsim: interrupted (Ctrl-C)\n", done.stderr


def _run_with_signals(out, delays, signum=signal.SIGINT):
    """``auvsim run`` of the default scenario, ``signum`` sent ``delays`` seconds after the simulation starts
    (its first line, the law, is printed then).  Returns (status, stderr, seconds from that line to the line
    printed once every output is saved, whether the command had ended before the first signal was due)."""
    proc = _auvsim("run", "--out", out, "--no-progress", env={**os.environ, "PYTHONUNBUFFERED": "1"})
    proc.stdout.readline()
    started = time.perf_counter()
    missed = False
    for i, delay in enumerate(delays):
        time.sleep(max(0.0, started + delay - time.perf_counter()))
        missed = missed or (i == 0 and proc.poll() is not None)
        proc.send_signal(signum)
    saved = None
    for line in proc.stdout:
        if saved is None and line.startswith("simulated "):
            saved = time.perf_counter() - started
    _, stderr = proc.communicate(timeout=300)
    # status 0: the command ended between the check above and the signal, which it then never saw
    missed = missed or (bool(delays) and proc.returncode == 0)
    return proc.returncode, stderr, saved, missed


def _check_saved(out, stderr, status):
    _clean(stderr)
    # 128 + the signal; or killed by a repeated signal after the command returned its status, when Python
    # shuts down (a shell reports both as 130 or 143)
    assert status in (128 + signal.SIGINT, 128 + signal.SIGTERM, -signal.SIGINT, -signal.SIGTERM), stderr
    if status < 0 and not stderr:  # the signal came after the command had written everything and returned
        assert (out / "result.nc").is_file() and (out / "path_3d.png").is_file() and (out / "metrics.json").is_file()
        return None
    assert "auvsim: interrupted" in stderr
    ds = results.load(out / "result.nc")  # complete and readable
    summary = json.loads((out / "metrics.json").read_text())
    assert (summary["event"] or {}).get("name", "") == (ds.attrs["event"] or "")
    assert float(ds["time"].values[-1]) == pytest.approx(summary["t_end"])
    if "the run completed" in stderr:
        assert summary["completed"] and ds.attrs["event"] != "interrupted"
    else:
        assert ds.attrs["event"] == "interrupted" and f"saved up to t = {summary['t_end']:.2f} s" in stderr
    assert not list(out.glob(STAGING_PREFIX + "*"))
    return summary


def test_ctrl_c_at_any_moment_of_a_run_saves_it_and_exits_130(tmp_path):
    """The default run with its figures (about 3 s here from the start of the simulation to the saved
    outputs, most of it saving and drawing), Ctrl-C at fractions of that time, once repeated three times."""
    def measured(name):
        status, stderr, whole, _ = _run_with_signals(tmp_path / name, [])
        assert status == 0, stderr
        return whole

    whole = measured("whole")
    for i, fraction in enumerate((0.02, 0.05, 0.15, 0.3, 0.45, 0.6, 0.7, 0.8)):
        for attempt in range(4):
            at = fraction * whole
            out = tmp_path / f"at{i}_{attempt}"
            status, stderr, _, missed = _run_with_signals(out, [at] + ([at + 0.05, at + 0.1] if i == 4 else []))
            if not missed:
                break
            # the run was over before the signal (the machine less loaded than for `whole`): the same
            # moment of the run again, of its duration measured again, so that the late moments stay late
            whole = measured(f"whole{i}_{attempt}")
        assert not missed, f"every run ended before its signal at {fraction} of {whole:.1f} s"
        _check_saved(out, stderr, status)


def test_sigterm_is_a_ctrl_c_exit_143(tmp_path):
    out = tmp_path / "out"
    status, stderr, _, missed = _run_with_signals(out, [1.0], signum=signal.SIGTERM)
    assert not missed
    assert status == 143, stderr
    _check_saved(out, stderr, status)
    assert "interrupted (SIGTERM)" in stderr


def test_a_run_killed_leaves_staging_that_the_next_run_removes(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    proc = _auvsim("run", "--out", out, "--no-progress")
    deadline = time.monotonic() + 60
    while not list(out.glob(STAGING_PREFIX + "*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    proc.kill()
    proc.communicate(timeout=60)
    stale = list(out.glob(STAGING_PREFIX + "*"))
    assert stale  # what kill -9 leaves
    done = subprocess.run([sys.executable, "-m", "auvsim", "run", "--t-final", "2", "--out", str(out),
                           "--no-figures", "--no-progress"], capture_output=True, text=True, timeout=120, cwd=ELSEWHERE)
    assert done.returncode == 0, done.stderr
    assert not list(out.glob(STAGING_PREFIX + "*"))
    assert f"removed {stale[0]}" in done.stdout and "was killed" in done.stdout


# --- auvsim campaign --------------------------------------------------------------------
LONG = """
[campaign]
name = "long"
base = "{base}"
design = "random"
samples = 2
seed = 7
runs_per_task = 1

[vary."vehicle.m11"]
distribution = "uniform"
scale = "relative"
low = 0.8
high = 1.2

[compare]
"integrator.t_final" = [3.0, 100000.0]
"""


def _long_campaign(tmp_path):
    """Four tasks of one run: runs 0 and 2 take a second, runs 1 and 3 hours."""
    path = tmp_path / "long.toml"
    path.write_text(LONG.format(base=(EXAMPLES / "helix.toml").as_posix()))
    return path


@pytest.mark.parametrize("executor, repeats", [("threads", 3), ("processes", 1), ("dask", 1)])
def test_ctrl_c_stops_a_campaign_at_once_and_keeps_what_finished(tmp_path, executor, repeats):
    path = _long_campaign(tmp_path)
    for attempt in range(repeats):
        out = tmp_path / f"out{attempt}"
        proc = _auvsim("campaign", path, "--out", out, "--workers", 2, "--executor", executor, "--no-progress",
                       start_new_session=True)  # its own process group, signalled whole as by a terminal
        deadline = time.monotonic() + 120
        while len(list((out / "tasks").glob("task-*.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)  # the long runs are in progress
        sent = time.perf_counter()
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
        stopped = time.perf_counter() - sent
        _clean(stderr)
        assert proc.returncode == 130, stderr
        assert stopped < 5.0, f"{executor}: {stopped:.1f} s from Ctrl-C to exit"
        assert "interrupted (Ctrl-C): 2 of 4 tasks are saved" in stderr
        c = spec.load(path)
        with store.Store(out, c, 4, 4, task_runs=[[0], [1], [2], [3]]) as folder:
            assert [folder.check_task(i)[1] is None for i in range(4)] == [True, False, True, False]
            records = [folder.check_task(i)[0] for i in (0, 2)]
        assert all(r[0]["status"] == "ok" and r[0]["metrics"]["completed"] for r in records)
        assert np.isfinite([r[0]["metrics"]["E_max"] for r in records]).all()


# --- auvsim tune -------------------------------------------------------------------------
def test_ctrl_c_during_a_tuning_keeps_its_best_iteration(tmp_path):
    out = tmp_path / "tuned"
    proc = _auvsim("tune", "paper_remedied", "--params", "k1,k2", "--t-final", 1300, "--maxiter", 40, "--out", out,
                   start_new_session=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})  # each line as printed
    seen = []
    for line in proc.stdout:  # Ctrl-C once the second iteration is reported
        seen.append(line)
        if line.startswith("iteration   2"):
            break
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    _clean(stderr)
    assert proc.returncode == 130, stderr
    history = json.loads((out / "history.json").read_text())
    assert history["message"].startswith("interrupted (Ctrl-C) after") and not history["success"]
    values = [h["value"] for h in history["history"]]
    assert len(values) >= 3 and history["theta"] == list(history["history"][int(np.argmin(values))]["theta"].values())
    tuned = auvsim.load_scenario(out / "tuned.toml")
    assert list(tuned.controller.k[:2]) == history["theta"]
    assert (out / "convergence.png").stat().st_size > 0
    assert "tuned.toml holds the best iteration reached" in stderr


def test_workers_start_without_the_sigint_script_where_it_cannot_run(tmp_path, monkeypatch):
    """A temporary folder mounted noexec (or no sh): the probe says so, and the workers start as before
    (a Ctrl-C may then print their tracebacks, but it is never lost)."""
    assert execute._sigint_ignoring_python("/nonexistent/python") is None
    monkeypatch.setattr(execute, "_sigint_ignoring_python", lambda python: None)
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\ndesign = "random"\nsamples = 2\nt_final = 1.0\nruns_per_task = 1\n'
                    '[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\nlow = 0.9\nhigh = 1.1\n')
    ds = execute.run(spec.load(path), tmp_path / "o", executor="processes", workers=2, progress=False,
                     log=lambda line: None)
    assert ds.sizes["run"] == 2 and bool(ds["completed"].values.all())


def test_a_second_ctrl_c_while_the_handlers_are_restored_leaves_nothing_behind(monkeypatch, interpreter_signals):
    """A reviewer's case: the second Ctrl-C lands right after SIGINT's handler is put back.  It used to leave
    the request set and the handlers 'installed', so that every later simulation stopped after one chunk."""
    real = signal.signal
    fired = []

    def restoring_then_interrupted(signum, handler):
        previous = real(signum, handler)
        if signum == signal.SIGINT and handler is not interrupts._handler and not fired:
            fired.append(True)
            os.kill(os.getpid(), signal.SIGINT)  # the default handler raises KeyboardInterrupt at once
        return previous

    monkeypatch.setattr(interrupts.signal, "signal", restoring_then_interrupted)
    with pytest.raises(KeyboardInterrupt), interrupts.deferred(raise_at_end=False):
        interrupts.request(signal.SIGINT)
    monkeypatch.undo()
    assert fired and interrupts.requested() is None and interrupts._previous[0] is None
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    ds = auvsim.simulate(auvsim.load_scenario("on_spiral").updated({"integrator": {"t_final": 5.0}}), chunk_steps=100)
    assert ds.attrs["event"] != "interrupted" and ds["time"].values[-1] == pytest.approx(5.0)


def test_the_continuity_deadline_leaves_a_callers_alarm_alone():
    """A watchdog's SIGALRM timer (pytest-timeout, signal.alarm) was cancelled by the continuity proof."""
    fired = []
    previous = signal.signal(signal.SIGALRM, lambda signum, frame: fired.append(signum))
    try:
        signal.setitimer(signal.ITIMER_REAL, 3.0)
        auvsim.load_scenario(EXAMPLES / "expression.toml")
        assert signal.getitimer(signal.ITIMER_REAL)[0] > 0  # still running
        time.sleep(signal.getitimer(signal.ITIMER_REAL)[0] + 0.2)
        assert fired == [signal.SIGALRM]
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def test_the_continuity_deadline_holds_when_sympy_swallows_one_alarm(monkeypatch):
    """mpmath's from_float has a bare ``except:``: an alarm that landed in it was lost, the one-shot deadline
    never came again, and a CI run hung for minutes in SymPy's continuity proof. The deadline repeats."""
    import sympy as sp
    import sympy.calculus.util as util

    from auvsim.signals import expressions

    swallowed = []

    def slow_proof(expr, symbol, interval):
        stop = time.perf_counter() + 20.0
        while time.perf_counter() < stop:
            try:
                while time.perf_counter() < stop:
                    pass
            except BaseException:  # noqa: BLE001  (what a bare except in a library does)
                swallowed.append(1)
                if len(swallowed) > 1:
                    raise
        return interval  # "continuous": what a lost deadline would end in, 20 s late

    monkeypatch.setattr(util, "continuous_domain", slow_proof)
    started = time.perf_counter()
    t = sp.Symbol("t", real=True)
    assert expressions.discontinuity(t, 0.0, 1.0, deadline_s=0.2) is None
    assert time.perf_counter() - started < 5.0 and len(swallowed) == 2
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_a_lazy_module_whose_first_import_failed_imports_next_time(tmp_path, monkeypatch):
    """importlib's LazyLoader kept a half-loaded module after a Ctrl-C in its first import: every later use
    raised AttributeError.  auvsim.lazy.module imports through importlib each time."""
    from auvsim import lazy

    (tmp_path / "auvsim_lazy_probe.py").write_text("VALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))

    class InterruptOnce:
        done = False

        def find_spec(self, name, path=None, target=None):
            if name == "auvsim_lazy_probe" and not self.done:
                InterruptOnce.done = True
                raise KeyboardInterrupt
            return None

    monkeypatch.setattr(sys, "meta_path", [InterruptOnce(), *sys.meta_path])
    probe = lazy.module("auvsim_lazy_probe")
    with pytest.raises(KeyboardInterrupt):
        probe.VALUE
    assert probe.VALUE == 42
