"""What a baseline run costs against the paper's remedied law's run (docs/baselines.md §8).

    python benchmarks/baselines.py [--rounds 7] [--out docs/baselines_performance.json]

Each round runs every scenario once, in an order that rotates from round to round, as a metrics-only
run (``auvsim.core.simulation.simulate_metrics``: the compiled loop and its monitor, what a campaign
run costs) of the whole 1600 s horizon; the ratio of each baseline to the paper's law of the same
plant is taken within each round, and the median, min and max over the rounds are printed and
written with the machine they were measured on.  A measurement, not a test.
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

#: (the paper's law, the baselines) per plant: built-in scenarios in the same setting.
PAIRS = {
    "paper": ("paper_remedied", ("paper_los_pid", "paper_ilos_pid", "paper_alos_smc")),
    "remus100_fins": ("remus100_fins_rounded", ("remus100_fins_los_pid", "remus100_fins_pvs_autopilots")),
}


def measure(rounds):
    names = [n for law, baselines in PAIRS.values() for n in (law, *baselines)]
    scenarios = {n: auvsim.load_scenario(n) for n in names}
    for sc in scenarios.values():  # warm: the extension loaded, the reference jets cached
        simulation.simulate_metrics(sc)
    times = {n: [] for n in names}
    for k in range(rounds):
        order = names[k % len(names):] + names[:k % len(names)]
        for n in order:
            started = time.perf_counter()
            simulation.simulate_metrics(scenarios[n])
            times[n].append(time.perf_counter() - started)
    ratios = {b: [tb / tl for tb, tl in zip(times[b], times[law])]
              for law, baselines in PAIRS.values() for b in baselines}
    return {
        "machine": common.machine(),
        "rounds": rounds,
        "pairs": {plant: {"law": law, "baselines": list(baselines)} for plant, (law, baselines) in PAIRS.items()},
        "seconds": times,
        "ratio_to_the_paper_law": {b: {"median": common.median(r), "min": min(r), "max": max(r)}
                                   for b, r in ratios.items()},
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "baselines_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():  # checked before the work, not after it
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    result = measure(args.rounds)
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    for b, r in result["ratio_to_the_paper_law"].items():
        law = next(p["law"] for p in result["pairs"].values() if b in p["baselines"])
        print(f"{b} / {law}: median {r['median']:.3f} (min {r['min']:.3f}, max {r['max']:.3f}) over {args.rounds} rounds")
    print(f"measured on {result['machine']['cpu']}, {result['machine']['cores']} cores, {result['machine']['date']}")


if __name__ == "__main__":
    main()
