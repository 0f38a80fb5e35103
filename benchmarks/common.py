"""What every benchmark script shares: the workload (the benchmark scenario and its variations),
the median, the log line and the interleaved rounds."""

from __future__ import annotations

import contextlib
import gc
import os
import platform
import statistics
import time
from pathlib import Path

import auvsim

#: The built-in scenario the workload starts from: the paper's exact law started on the spiral at
#: its design speed (auvsim/scenario/builtin/on_spiral.toml, the one definition of that start).
BASE = "on_spiral"

#: Singularity events off: this start passes close to det(I - G) = 0 without ending the run.
EVENTS_OFF = {"events": {"det_threshold": 0.0, "det_sign_change": False}}

#: The benchmark scenario: `on_spiral` (vehicle, exact corrected law, bio regulator, gains,
#: disturbance, no limits, h, 1600 s) with the reference the paper's spiral dive itself (helix
#: R = 100 m, omega = 0.01 rad/s, climb 0.1 m/s) over the whole horizon: with the paper's corners
#: the vehicle pitches past 85 deg at a corner for every input-limit setting tried (the attempts
#: are recorded in docs/performance.json).
SCENARIO_CHANGES = {**EVENTS_OFF, "reference": {"type": "helix"}}

#: Settings tried with the paper's own reference (spiral, then corners a-f).
CORNER_ATTEMPTS = {
    "no limits": {},
    "tau_max 500/100/100": {"limits": {"tau_max": [500.0, 100.0, 100.0]}},
    "tau_max 200/50/50": {"limits": {"tau_max": [200.0, 50.0, 50.0]}},
    "tau_max 1000/200/200": {"limits": {"tau_max": [1000.0, 200.0, 200.0]}},
    "tau_max 500/100/100, linear regulator": {"limits": {"tau_max": [500.0, 100.0, 100.0]},
                                              "controller": {"regulator": "linear"}},
}


def scenario(extra=None):
    sc = auvsim.load_scenario(BASE).updated(SCENARIO_CHANGES)
    return sc.updated(extra) if extra else sc


def corner_scenario(extra=None):
    """The benchmark's start with the paper's own reference (spiral, then the corners)."""
    sc = auvsim.load_scenario(BASE).updated(EVENTS_OFF)
    return sc.updated(extra) if extra else sc


def default_scenario():
    """The default built-in scenario exactly as shipped (``auvsim.load_scenario()``, whatever law it uses)."""
    return auvsim.load_scenario()


def batch_scenarios(n, t_final=None):
    """n scenarios with different parameters (gains, disturbance, vehicle mass) on the same track."""
    out = []
    for i in range(n):
        changes = {
            "controller": {"k": [2.0 * (1 + 0.05 * i), 0.5 * (1 + 0.03 * i), 1.0, 0.5, 0.5]},
            "disturbance": {"constant": [0.5 * (1 + 0.1 * i), 0.0, 0.0, 0.1, 0.1 * (1 - 0.05 * i)]},
            "vehicle": {"m11": 215.0 * (1 + 0.01 * i)},
        }
        if t_final is not None:
            changes["integrator"] = {"t_final": t_final}
        out.append(scenario(changes))
    return out


def cpu_model():
    """The CPU's model name (``/proc/cpuinfo``; ``platform.processor()`` where there is none): the machine a
    timing names."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor()


def machine():
    """The machine, Python, date, code (:func:`revision`) and load (the 1-, 5- and 15-minute averages as the
    measurement starts) a timing is measured on."""
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version(),
            "date": time.strftime("%Y-%m-%d %H:%M"), "revision": revision(),
            "load": [round(v, 2) for v in os.getloadavg()]}


def revision():
    """The repository's commit, with ``+changes`` where files differ from it; None outside a git checkout."""
    import subprocess  # noqa: PLC0415

    repo = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=repo, capture_output=True, text=True,
                              timeout=30)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                               capture_output=True, text=True, timeout=30)
    except OSError:
        return None
    if head.returncode != 0:
        return None
    return head.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def median(values):
    """The median as a float (every median of the benchmarks and the report)."""
    return float(statistics.median(values))


def log(*args):
    print(f"[{time.strftime('%H:%M:%S')}]", *args, flush=True)


def run_rounds(name, tasks, rounds, store):
    """Run every (key, fn) task once per round, rotating the order from round to round (so that
    the machine's load hits all alike); store[key] gets fn()'s value of every round."""
    log(f"{name}: {len(tasks)} tasks x {rounds} rounds")
    for r in range(rounds):
        order = tasks[r % len(tasks):] + tasks[:r % len(tasks)]
        t_round = time.perf_counter()
        for key, fn in order:
            gc.collect()
            store[key].append(fn())
        log(f"  {name} round {r + 1}/{rounds}: {time.perf_counter() - t_round:.1f} s")


# --- the stand-alone benchmark scripts (campaigns.py, tuning.py) ----------------------------------
def verdict(target, value):
    """Whether ``value`` meets ``target`` ({"at_least": x} or {"at_most": x})."""
    return value >= target["at_least"] if "at_least" in target else value <= target["at_most"]


def targets_table(targets, summary):
    """The Markdown rows "target | measured | met" of ``targets`` against the values in ``summary``."""
    lines = ["| target | measured | met |", "|---|---|---|"]
    for key, target in targets.items():
        value = summary[key]
        met = verdict(target, value)
        shown = f"{value:.4g}"
        limit = target.get("at_most", target.get("at_least"))
        if float(shown) == limit and not met:  # a ratio of 1.0504 must not read as the limit 1.05
            shown = f"{value:.6g}"
        lines.append(f"| {target['text']} | {shown} | {'yes' if met else '**no**'} |")
    return lines


def standalone_main(argv, doc, out_default, stem, measure, render):
    """The command line of a stand-alone benchmark: measure into ``OUT/stem.json`` (or only render it
    with ``--report-only``), then render ``OUT/stem.md`` from that file alone and print it."""
    import argparse  # noqa: PLC0415
    import json  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from auvsim import formatting  # noqa: PLC0415

    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--out", default=str(out_default))
    args = parser.parse_args(argv)
    out = Path(args.out)
    path = out / f"{stem}.json"
    if not args.report_only:
        path.write_text(formatting.to_json(measure()))
    text = render(json.loads(path.read_text()))
    (out / f"{stem}.md").write_text(text)
    print(text)
    return 0


def prepared_rollout(sc):
    """A function that runs one bare compiled rollout of ``sc``'s whole horizon and returns its seconds.

    The inputs (exogenous rows, parameters, checks) are prepared here, once; the timed call is the
    C loop alone, recording nothing (the reference of the stand-alone benchmarks' overhead and
    thread ratios)."""
    import numpy as np  # noqa: PLC0415

    from auvsim.core import _core  # noqa: PLC0415

    run_inputs = sc.run_inputs
    h, steps = sc.integrator.h, sc.integrator.steps
    exo = sc.exo(sc.integrator.t_start + np.arange(2 * steps + 1) * (h / 2))

    def run():
        x, hold, det_prev = run_inputs.initial_state.copy(), run_inputs.initial_hold.copy(), np.zeros(1)
        started = time.perf_counter()
        done, code, _ = _core.rollout(**run_inputs.loop_arguments(), p=run_inputs.parameters, x=x, hold=hold,
                                      det_prev=det_prev, n_steps=steps, step0=0, rows=exo)
        elapsed = time.perf_counter() - started
        if done != steps or code != 0:
            raise RuntimeError(f"the bare rollout of {sc.name} stopped at step {done} (event code {code})")
        return elapsed

    return run


def on_threads(tasks, threads):
    """Wall time of one call of each of ``tasks`` (functions), shared among ``threads`` threads."""
    from concurrent.futures import ThreadPoolExecutor  # noqa: PLC0415

    started = time.perf_counter()
    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(lambda task: task(), tasks))
    return time.perf_counter() - started


def machine_ceiling_tasks(sc, n):
    """``n`` bare rollouts of ``sc`` for :func:`on_threads`, alternating between two independently
    prepared copies of the inputs: two threads then stream their own inputs, as two runs of a campaign
    do (one shared input array would be read once for both from memory, a speed-up above 2)."""
    copies = (prepared_rollout(sc), prepared_rollout(sc))
    for run in copies:  # the first touch of a fresh copy's memory is not the machine's speed
        run()
    return [copies[i % 2] for i in range(n)]
