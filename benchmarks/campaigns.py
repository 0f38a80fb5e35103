#!/usr/bin/env python
"""Campaign benchmarks: throughput on threads, processes and Dask, per-run overhead, a 1000-run
campaign, memory. Every ratio is measured in this run, side by side; nothing here is a test.

    python benchmarks/campaigns.py            # about 15 minutes on 2 cores
    python benchmarks/campaigns.py --report-only

Writes docs/campaign_performance.json (the measurements, the settings and the targets) and renders
docs/campaign_performance.md from that file alone.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from concurrent.futures import Executor, Future
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

import common  # noqa: E402
import numpy as np  # noqa: E402

import auvsim  # noqa: E402
from auvsim import campaign  # noqa: E402

SETTINGS = {
    "runs": 200,                 # runs of the 1600-s paper_remedied scenario per throughput measurement
    "rounds": 3,                 # each configuration once per round, the order rotating, each parallel one
                                 # next to a serial campaign of its own
    "workers": 2,
    "runs_per_task": 10,
    "bare_runs": 10,             # bare rollouts per thread count for the machine's ceiling, per round
    "large_campaign": "examples/campaigns/robustness.toml",
    "memory_runs": (100, 1000),
    "projection": {"runs": 100_000, "workers": 100},
}
TARGETS = {
    "threads_speedup": {"at_least": 1.85, "text": "2 local workers (threads) >= 1.85x one worker"},
    "dask_speedup": {"at_least": 1.7, "text": "Dask LocalCluster, 2 worker processes >= 1.7x one serial process"},
    "overhead": {"at_most": 1.05, "text": "campaign time per run <= 1.05x the bare rollout of the base scenario"},
    "overhead_per_run": {"at_most": 1.05, "text": "the same, less what the campaign costs once (the plan, reading "
                                                  "the tasks back, the consolidation into campaign.nc)"},
    "large_campaign_s": {"at_most": 120.0, "text": "1000-run robustness campaign, metrics only, 2 cores < 2 minutes"},
    "memory_growth": {"at_most": 1.2, "text": "peak memory of 1000 runs <= 1.2x that of 100 runs (metrics only)"},
}
OUT = REPO / "docs"


def log(*a):
    print(f"[{time.strftime('%H:%M:%S')}]", *a, flush=True)


def campaign_file(folder, runs, seed=1):
    """A campaign of ``runs`` runs of paper_remedied (small mass and start variations, seeded)."""
    path = Path(folder) / f"bench-{runs}-{seed}.toml"
    path.write_text(f"""[campaign]
name = "bench"
base = "paper_remedied"
samples = {runs}
seed = {seed}
runs_per_task = {SETTINGS['runs_per_task']}
[vary."vehicle.m11"]
distribution = "uniform"
scale = "relative"
low = 0.9
high = 1.1
[vary."initial.position"]
distribution = "normal"
scale = "offset"
mean = 0.0
std = 1.0
""")
    return path


def timed_campaign(path, executor, workers):
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        campaign.run(campaign.load(path), out, executor=executor, workers=workers, progress=False)
        return time.perf_counter() - started


class _TasksThenBareRollouts(Executor):
    """Runs each campaign task when it is submitted, in the calling thread, then as many bare rollouts of
    the base scenario as the task had runs: the campaign and the bare rollouts alternate task by task,
    so that a machine whose speed drifts slows both alike (a shared VM's speed drifts by tens of percent
    within a minute)."""

    def __init__(self, bare):
        self.bare, self.bare_s, self.bare_runs = bare, 0.0, 0

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        future.set_result(fn(*args, **kwargs))
        self.bare_s += sum(self.bare() for _ in future.result())
        self.bare_runs += len(future.result())
        return future


def timed_overhead(path, bare):
    """(campaign seconds, bare rollout seconds, runs, seconds of the same command again into the finished
    folder): one worker, the campaign's tasks alternating with bare rollouts of as many runs."""
    with tempfile.TemporaryDirectory() as out:
        executor = _TasksThenBareRollouts(bare)
        started = time.perf_counter()
        campaign.run(campaign.load(path), out, executor=executor, progress=False)
        wall = time.perf_counter() - started
        started = time.perf_counter()
        campaign.run(campaign.load(path), out, executor="threads", workers=1, progress=False)  # nothing left to run
        fixed = time.perf_counter() - started
    return wall - executor.bare_s, executor.bare_s, executor.bare_runs, fixed


def timed_dask(path, workers):
    """Dask LocalCluster of ``workers`` processes, as ``auvsim campaign --executor dask`` starts it
    (auvsim.campaign.execute.local_cluster): (total seconds, seconds after the cluster is up)."""
    from auvsim.campaign import execute  # noqa: PLC0415

    started = time.perf_counter()
    with execute.local_cluster(workers) as client:
        client.run(lambda: __import__("auvsim"))  # workers import the package (as a long campaign amortises)
        ready = time.perf_counter()
        with tempfile.TemporaryDirectory() as out:
            campaign.run(campaign.load(path), out, executor=client.get_executor(pure=False), progress=False)
        done = time.perf_counter()
    return done - started, done - ready


def peak_memory(path):
    """Peak RSS (MB) of a fresh process running the campaign with one thread."""
    code = ("import sys, tempfile, resource\nfrom auvsim import campaign\n"
            "with tempfile.TemporaryDirectory() as out:\n"
            f"    campaign.run(campaign.load({str(path)!r}), out, workers=1, progress=False)\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1]) / 1024


def measure():
    R = {"settings": SETTINGS, "targets": TARGETS, "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0],
         "load_average_start": os.getloadavg()}, "rounds": []}
    with tempfile.TemporaryDirectory() as tmp:
        path = campaign_file(tmp, SETTINGS["runs"])
        timed_campaign(campaign_file(tmp, 4, seed=2), "threads", 1)  # warm-up (imports, first builds)
        base = auvsim.load_scenario("paper_remedied")
        bare = common.prepared_rollout(base)
        ceiling = common.machine_ceiling_tasks(base, 2 * SETTINGS["bare_runs"])
        serial = lambda: timed_campaign(path, "threads", 1)  # noqa: E731
        # every parallel configuration is timed next to a serial campaign of its own (the machine's speed
        # drifts within a round), the serial one first in even rounds and second in odd ones
        parallel = [("threads", lambda: timed_campaign(path, "threads", SETTINGS["workers"])),
                    ("processes", lambda: timed_campaign(path, "processes", SETTINGS["workers"])),
                    ("dask", lambda: timed_dask(path, SETTINGS["workers"]))]
        for r in range(SETTINGS["rounds"]):
            row = {}
            for name, task in parallel[r % len(parallel):] + parallel[:r % len(parallel)]:
                first, second = (serial, task) if r % 2 == 0 else (task, serial)
                a, b = first(), second()
                row[f"serial_for_{name}"], row[name] = (a, b) if r % 2 == 0 else (b, a)
                log(f"round {r}: {name} {row[name]}, serial beside it {row[f'serial_for_{name}']}")
            row["overhead"] = timed_overhead(path, bare)
            log(f"round {r}: overhead {row['overhead']}")
            # the machine's ceiling: bare rollouts (no GIL, nothing shared) on 1 and on 2 threads
            row["bare_1_thread"] = common.on_threads(ceiling, 1)
            row["bare_2_threads"] = common.on_threads(ceiling, 2)
            log(f"round {r}: bare rollouts {row['bare_1_thread']} on 1 thread, {row['bare_2_threads']} on 2")
            R["rounds"].append(row)
        R["memory_mb"] = {str(n): peak_memory(campaign_file(tmp, n, seed=3)) for n in SETTINGS["memory_runs"]}
        log("memory", R["memory_mb"])
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        ds = campaign.run(campaign.load(REPO / SETTINGS["large_campaign"]), out, workers=SETTINGS["workers"],
                          progress=False)
    R["large_campaign"] = {"seconds": time.perf_counter() - started, "runs": int(ds.sizes["run"]),
                           "completed": float(ds["completed"].mean())}
    log("large campaign", R["large_campaign"])
    R["machine"]["load_average_end"] = os.getloadavg()
    R["rusage_self_maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return R


def summary(R):
    """Derived numbers, from the record alone (medians over rounds)."""
    med = lambda name: float(np.median([r[name] if not isinstance(r[name], list) else r[name][0]  # noqa: E731
                                        for r in R["rounds"]]))
    n = R["settings"]["runs"]
    # the serial campaign timed next to each parallel configuration (records before 2026-12-16 16:10 hold one)
    beside = lambda r, name: r.get(f"serial_for_{name}", r.get("serial"))  # noqa: E731
    serial = float(np.median([beside(r, name) for r in R["rounds"] for name in ("threads", "processes", "dask")]))
    threads, processes = med("threads"), med("processes")
    dask_total = float(np.median([r["dask"][0] for r in R["rounds"]]))
    dask_after = float(np.median([r["dask"][1] for r in R["rounds"]]))
    # (campaign s, bare s, runs, once s) per round; records before 2026-12-16 15:38 timed 10 bare rollouts
    # apart from the serial campaign, and had nothing that the campaign costs once
    overhead = [r["overhead"] if "overhead" in r else (r["serial"], r["bare"] * n, n, 0.0) for r in R["rounds"]]
    per_run = float(np.median([o[0] / o[2] for o in overhead]))
    bare = float(np.median([o[1] / o[2] for o in overhead]))
    # speed-ups and the overhead: medians of the per-round ratios (both sides timed in the same round)
    per_round = lambda f: float(np.median([f(r) for r in R["rounds"]]))  # noqa: E731
    efficiency = per_round(lambda r: beside(r, "threads") / r["threads"]) / R["settings"]["workers"]
    proj = R["settings"]["projection"]
    return {
        "serial_s": serial, "threads_s": threads, "processes_s": processes, "dask_s": dask_total,
        "dask_after_start_s": dask_after, "bare_per_run_s": bare, "campaign_per_run_s": per_run,
        "threads_speedup": per_round(lambda r: beside(r, "threads") / r["threads"]),
        "processes_speedup": per_round(lambda r: beside(r, "processes") / r["processes"]),
        "dask_speedup": per_round(lambda r: beside(r, "dask") / r["dask"][0]),
        "dask_speedup_after_start": per_round(lambda r: beside(r, "dask") / r["dask"][1]),
        # the campaign's seconds over the bare rollouts' seconds of as many runs, alternating task by task
        "overhead": float(np.median([o[0] / o[1] for o in overhead])),
        "fixed_s": float(np.median([o[3] for o in overhead])),
        "overhead_per_run": float(np.median([(o[0] - o[3]) / o[1] for o in overhead])),
        "large_campaign_s": R["large_campaign"]["seconds"],
        "memory_growth": R["memory_mb"][str(R["settings"]["memory_runs"][1])] / R["memory_mb"][
            str(R["settings"]["memory_runs"][0])],
        "projection_s": proj["runs"] * serial / n / (proj["workers"] * efficiency),
        "efficiency": efficiency,
        "machine_ceiling": per_round(lambda r: r["bare_1_thread"] / r["bare_2_threads"]),
    }


def render(R):
    S = summary(R)
    lines = ["<!-- Generated by benchmarks/campaigns.py from docs/campaign_performance.json; do not edit. -->", "",
             "# Campaign performance", "",
             f"{R['settings']['runs']} runs of the 1600-s `paper_remedied` scenario (metrics only, "
             f"{R['settings']['runs_per_task']} runs per task), each configuration timed once per round in "
             f"{R['settings']['rounds']} rounds (order rotating), every parallel one next to a serial campaign of its "
             "own (speed-ups are medians of those pairs' ratios), medians; "
             f"{R['machine']['cpus']} cores, load average "
             f"{R['machine']['load_average_start'][0]:.2f} at the start and {R['machine']['load_average_end'][0]:.2f} "
             "at the end (a shared machine).", "",
             "| configuration | wall time [s] | speed-up over one worker |", "|---|---|---|",
             f"| 1 worker (thread) | {S['serial_s']:.2f} | 1 |",
             f"| 2 threads | {S['threads_s']:.2f} | {S['threads_speedup']:.2f} |",
             f"| 2 processes | {S['processes_s']:.2f} | {S['processes_speedup']:.2f} |",
             f"| Dask LocalCluster, 2 worker processes (with its start) | {S['dask_s']:.2f} | {S['dask_speedup']:.2f} |",
             f"| the same, after the cluster is up | {S['dask_after_start_s']:.2f} | "
             f"{S['dask_speedup_after_start']:.2f} |",
             f"| the machine: bare compiled rollouts (no GIL, nothing shared) on 2 threads against 1 | | "
             f"{S['machine_ceiling']:.2f} |", "",
             "The last row is what two bare compiled rollouts (separate inputs, no Python) gained on 2 threads in "
             "the same rounds: context for the speed-ups, not a bound. On this shared machine it is itself noisy "
             "(1.4x to 2.2x in the runs of 2026-12-16, above 2 where the one-thread runs were slowed).", "",
             f"Per run: the campaign takes {1e3 * S['campaign_per_run_s']:.1f} ms on one worker (building the "
             "scenario, the jet, the rollout, the metrics from the monitor, the store, and its share of the "
             "consolidation), the bare rollout of the base scenario with prepared inputs "
             f"{1e3 * S['bare_per_run_s']:.1f} ms (medians over rounds); the median of the per-round ratios is "
             f"{S['overhead']:.3f}. Each task of the campaign is followed by as many bare rollouts, in the same "
             "thread, so that the two are timed over the same minutes. Of the campaign's time, "
             f"{S['fixed_s']:.2f} s are what it costs once: the same command again into the finished folder runs "
             "nothing, and plans the design, reads the tasks back and consolidates them into campaign.nc (reading and "
             "writing the runs grows with them, the rest does not). Without them the ratio per run "
             f"is {S['overhead_per_run']:.3f}.", "",
             f"A 1000-run robustness campaign (`{R['settings']['large_campaign']}`) took "
             f"{R['large_campaign']['seconds']:.1f} s on 2 threads ({100 * R['large_campaign']['completed']:.1f} % "
             "of its runs complete).", "",
             f"Peak memory of a campaign process (one thread): {', '.join(f'{v:.0f} MB for {k} runs' for k, v in R['memory_mb'].items())}.",
             "", f"Projection: {R['settings']['projection']['runs']:,} runs on {R['settings']['projection']['workers']} "
             f"workers at the measured per-run cost and 2-worker efficiency ({100 * S['efficiency']:.0f} %) take "
             f"about {S['projection_s'] / 60:.1f} minutes, if the scheduler keeps up (about "
             f"{R['settings']['projection']['runs'] / R['settings']['runs_per_task']:,.0f} tasks; Dask's per-task "
             "overhead is of the order of a millisecond, against tasks of seconds here).", "",
             # targets added after a record was measured are evaluated on it too
             *common.targets_table({**R["targets"], **{k: v for k, v in TARGETS.items() if k not in R["targets"]}},
                                   S)]
    return "\n".join(lines) + "\n"


def main(argv=None):
    return common.standalone_main(argv, __doc__, OUT, "campaign_performance", measure, render)


if __name__ == "__main__":
    sys.exit(main())
