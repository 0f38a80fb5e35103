"""What the batch path (runs in SIMD lanes, auvsim.core.lanes) gives a campaign (issue 26).

    python benchmarks/lanes_runs.py [--runs 40] [--repeats 3] [--campaign-repeats 1]
                                    [--out docs/lanes_runs_performance.json]

Side by side in one process, on the robustness campaign (examples/campaigns/robustness.toml: paper_remedied,
1000 conditions, metrics only):

- one plain metrics-only run of the campaign's base scenario (simulate_metrics; the median of 5, its caches
  warm, as in a campaign's task): the unit the issue's per-run target is stated in;
- on one core, the campaign's first ``runs`` runs one after the other (simulate_metrics each) and the same runs
  in lanes (simulate_metrics_lanes), in turn, ``repeats`` times: the ratio of the two per repeat, and the per-run
  cost in lanes over one plain run;
- the whole campaign on two worker threads with its runs in lanes (the default) and one after the other
  (``lanes=False``), in turn, ``campaign-repeats`` times: its wall time, and the per-run cost it gives (wall
  time x workers / runs) over one plain run.

The runs' metrics in lanes equal the runs' alone bit for bit (tests/test_lanes_runs.py); here they are
compared too, and a difference stops the benchmark.  A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import common

from auvsim import campaign, files
from auvsim.campaign import design, spec
from auvsim.core import lanes, metrics, simulation

HERE = Path(__file__).resolve().parent
CAMPAIGN = HERE.parent / "examples" / "campaigns" / "robustness.toml"
WORKERS = 2


def _spread(values):
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "all": values}


def _same(a, b):
    fa, fb = metrics.flatten(a), metrics.flatten(b)
    fa.pop("wall_time_s", None)
    fb.pop("wall_time_s", None)
    return json.dumps(fa, sort_keys=True, default=repr) == json.dumps(fb, sort_keys=True, default=repr)


def measure(runs, repeats, campaign_repeats):
    import auvsim  # noqa: PLC0415

    c = spec.load(CAMPAIGN)
    plan = design.plan(c)
    scenarios = [auvsim.scenario.from_dict(design.scenario_table(c, r)) for r in plan.runs[:runs]]
    base = c.base_scenario()
    out = {"machine": common.machine(), "campaign": str(CAMPAIGN.relative_to(HERE.parent)),
           "campaign_runs": len(plan.runs), "runs_per_task": c.runs_per_task, "workers": WORKERS,
           "lanes": lanes.LANES, "lanes_build": lanes._core().lanes_build(), "runs": runs, "repeats": repeats}
    simulation.simulate_metrics(base)  # caches warm
    single = []
    for _ in range(5):
        started = time.perf_counter()
        simulation.simulate_metrics(base)
        single.append(time.perf_counter() - started)
    out["single_run_s"] = _spread(single)
    alone_s, lanes_s, ratio = [], [], []
    for repeat in range(repeats):
        started = time.perf_counter()
        alone = [simulation.simulate_metrics(sc) for sc in scenarios]
        alone_s.append(time.perf_counter() - started)
        started = time.perf_counter()
        batch = lanes.simulate_metrics_lanes(scenarios)
        lanes_s.append(time.perf_counter() - started)
        ratio.append(lanes_s[-1] / alone_s[-1])
        if not all(o.metrics is not None and _same(o.metrics, a) for o, a in zip(batch, alone)):
            sys.exit("a run's metrics in lanes differ from the run's alone: see tests/test_lanes_runs.py")
        common.log(f"repeat {repeat + 1}: {runs} runs alone {alone_s[-1]:.2f} s, in lanes {lanes_s[-1]:.2f} s "
                   f"({ratio[-1]:.2f})")
    per_run_lanes = [t / runs / statistics.median(single) for t in lanes_s]
    out["one_core"] = {"alone_s": _spread(alone_s), "lanes_s": _spread(lanes_s), "ratio": _spread(ratio),
                       "per_run_over_single": _spread(per_run_lanes)}
    walls = {"lanes": [], "alone": []}
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(campaign_repeats):
            for mode in ("lanes", "alone"):
                folder = Path(tmp) / f"{mode}-{repeat}"
                started = time.perf_counter()
                campaign.run(c, folder, executor="threads", workers=WORKERS, progress=False, log=lambda line: None,
                             lanes=mode == "lanes")
                walls[mode].append(time.perf_counter() - started)
                common.log(f"campaign {mode}: {walls[mode][-1]:.1f} s")
    if not campaign_repeats:
        return out
    out["load_at_end"] = [round(v, 2) for v in os.getloadavg()]
    out["campaign_s"] = {mode: _spread(v) for mode, v in walls.items()}
    out["campaign_ratio"] = _spread([a / b for a, b in zip(walls["lanes"], walls["alone"])])
    out["campaign_per_run_over_single"] = {
        mode: statistics.median(v) * WORKERS / len(plan.runs) / statistics.median(single) for mode, v in walls.items()}
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--campaign-repeats", type=int, default=1)
    parser.add_argument("--out", default=str(HERE.parent / "docs" / "lanes_runs_performance.json"))
    args = parser.parse_args(argv)
    if not lanes.lanes_variants():
        sys.exit("the compiled extension has no lanes steps")
    result = measure(args.runs, args.repeats, args.campaign_repeats)
    files.write_text_atomic(args.out, json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result.get(k) for k in ("single_run_s", "one_core", "campaign_s", "campaign_ratio",
                                                  "campaign_per_run_over_single")}, indent=1))


if __name__ == "__main__":
    main()
