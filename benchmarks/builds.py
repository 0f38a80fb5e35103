"""Two installs of auvsim side by side: is one slower than the other? (e.g. before and after a refactoring)

    python benchmarks/builds.py --before /path/to/venv_a/bin/python --after .venv/bin/python [--rounds 5]
        [--out docs/builds_performance.json]

Each workload runs in a fresh process of each install, the two alternating in every round (the order
swapped from round to round), so that both are timed over the same minutes on a machine whose speed
drifts; each process times its workload after a warm-up of the same call.  Printed: the median over
the rounds of each install's seconds and of the per-round ratio after / before.  The workloads use only
what both installs have (public functions, found under their old or new module names):

- ``simulate``: the default scenario over 1600 s, recorded every step, no progress bar;
- ``metrics``: the same, metrics only (what a campaign's run does);
- ``batch``: 20 metrics-only runs of perturbed gains in one process (a campaign's task);
- ``gradient``: the objective and its exact gradient wrt 10 parameters, forward mode, over 1100 s;
- ``adjoint``: the same gradient by the adjoint sweep;
- ``import``: ``import auvsim`` and loading the default scenario.

Timings are never asserted in tests; this prints measurements (docs/builds_performance.json keeps
the last run, with the machine).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

import common

WORKLOADS = ("import", "simulate", "metrics", "batch", "gradient", "adjoint")

CHILD = r'''
import sys, time
t0 = time.perf_counter()
import auvsim
sc = auvsim.load_scenario("paper_remedied")
t_import = time.perf_counter() - t0
what = sys.argv[1]
try:
    from auvsim.core.simulation import simulate_metrics
except ImportError:
    from auvsim.simulation import simulate_metrics
try:
    from auvsim.tune import objectives
except ImportError:
    from auvsim import objectives

PARAMS = ("k1", "k2", "k3", "k4", "k5", "A_u", "A_q", "A_r", "B_u", "B_q")

def work():
    if what == "simulate":
        auvsim.simulate(sc, record_every=1, progress=False)
    elif what == "metrics":
        simulate_metrics(sc)
    elif what == "batch":
        for i in range(20):
            k = [g * (1.0 + 0.01 * ((i * 7 + j) % 11 - 5)) for j, g in enumerate(sc.controller.k)]
            simulate_metrics(sc.updated({"controller": {"k": k}}))
    elif what in ("gradient", "adjoint"):
        short = sc.updated({"integrator": {"t_final": 1100.0}})  # to past corner a (the corner terms need one)
        objectives.value_and_gradient(objectives.parse("corner_pnorm=1,input_energy=1"), short, PARAMS,
                                      mode="forward" if what == "gradient" else "adjoint")

if what == "import":
    print(t_import)
else:
    work()  # warm-up: caches, the first touch of memory
    t0 = time.perf_counter()
    work()
    print(time.perf_counter() - t0)
'''


def run(python, what):
    done = subprocess.run([python, "-c", CHILD, what], capture_output=True, text=True, timeout=1200,
                          cwd="/tmp")
    if done.returncode:
        raise RuntimeError(f"{python} {what}:\n{done.stderr[-3000:]}")
    return float(done.stdout.split()[-1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", required=True, help="the Python of the first install")
    parser.add_argument("--after", default=sys.executable, help="the Python of the second install (default: this one)")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", default=None, help="write the record as JSON here")
    args = parser.parse_args(argv)
    seconds = {w: {"before": [], "after": []} for w in WORKLOADS}
    for r in range(args.rounds):
        for what in WORKLOADS:
            order = ("before", "after") if r % 2 == 0 else ("after", "before")
            for side in order:
                seconds[what][side].append(run(getattr(args, side), what))
        print(f"round {r + 1}/{args.rounds} done", file=sys.stderr)
    record = {"machine": common.machine(), "rounds": args.rounds, "before": args.before, "after": args.after, "workloads": {}}
    print(f"{'workload':10s} {'before [s]':>11s} {'after [s]':>10s} {'after / before':>15s}  (medians; ratio per round)")
    for what in WORKLOADS:
        b, a = seconds[what]["before"], seconds[what]["after"]
        ratios = [x / y for x, y in zip(a, b)]
        record["workloads"][what] = {"before_s": b, "after_s": a, "ratio_median": statistics.median(ratios),
                                     "ratio_min": min(ratios), "ratio_max": max(ratios)}
        print(f"{what:10s} {statistics.median(b):11.3f} {statistics.median(a):10.3f} {statistics.median(ratios):15.3f}"
              f"  [{min(ratios):.3f}, {max(ratios):.3f}]")
    if args.out:
        Path(args.out).write_text(json.dumps(record, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
