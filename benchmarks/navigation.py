"""What the navigation filter in the loop costs (docs/navigation.md §6).

    python benchmarks/navigation.py [--rounds 7] [--out docs/navigation_performance.json]

Each round runs, in an order that rotates from round to round, metrics-only runs
(``auvsim.core.simulation.simulate_metrics``, what a campaign run costs) of the 1600 s horizon of
``paper_remedied_navigated`` (the typical sensors and the filter), of the same with the model-aided process,
and of the same scenario with the filter off
(the same sensors at the same rates: the controller reads the raw samples, as a run with perfect navigation
at those rates does); the ratios to the last are taken within each round.  A measurement, not a test: the median, min and
max over the rounds are printed and written with the machine they were measured on.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import common

import auvsim
from auvsim import files
from auvsim.core import simulation


def measure(rounds):
    navigated = auvsim.load_scenario("paper_remedied_navigated")
    scenarios = {"navigated": navigated, "model_aided": navigated.updated({"navigation": {"filter": "model_aided"}}),
                 "raw": navigated.updated({"navigation": {"enabled": False}})}
    for sc in scenarios.values():  # warm: the extension loaded, the reference jets cached
        simulation.simulate_metrics(sc)
    times = {n: [] for n in scenarios}
    names = list(scenarios)
    for k in range(rounds):
        for n in names[k % len(names):] + names[:k % len(names)]:  # the order rotates from round to round
            started = time.perf_counter()
            simulation.simulate_metrics(scenarios[n])
            times[n].append(time.perf_counter() - started)

    def ratio(name):
        r = [a / b for a, b in zip(times[name], times["raw"])]
        return {"median": common.median(r), "min": min(r), "max": max(r)}

    return {
        "machine": common.machine(),
        "rounds": rounds,
        "scenario": "paper_remedied_navigated",
        "seconds": times,
        "ratio_navigated_to_raw": ratio("navigated"),
        "ratio_model_aided_to_raw": ratio("model_aided"),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" /
                                             "navigation_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():  # checked before the work, not after it
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    result = measure(args.rounds)
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    for name in ("navigated", "model_aided"):
        r = result[f"ratio_{name}_to_raw"]
        print(f"{name} / raw samples: median {r['median']:.3f} (min {r['min']:.3f}, max {r['max']:.3f}) over "
              f"{args.rounds} rounds; median {common.median(result['seconds'][name]):.3f} s against "
              f"{common.median(result['seconds']['raw']):.3f} s")
    print(f"measured on {result['machine']['cpu']}, {result['machine']['cores']} cores, {result['machine']['date']}")


if __name__ == "__main__":
    main()
