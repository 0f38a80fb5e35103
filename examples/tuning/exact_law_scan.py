#!/usr/bin/env python
"""Random scan of the exact law's gains (docs/tuning.md §5): does any k1..k5, c_u, c_q, c_r within the
tuning bounds (1/4 to 4 times the paper's, log-uniform) take paper_exact with the limits of
examples/tuning/paper_exact_limited.toml through the scenario, with the events on (the faithful run)
and with the decoupling events off (det(I - G) allowed through zero)? Plain compiled runs.

    python examples/tuning/exact_law_scan.py [--samples 200] [--out docs/tuning/q2_scan.json]
"""

import argparse
import collections
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

import auvsim
from auvsim import formatting
from auvsim.core import metrics
from auvsim.tune import optimize as tune

HERE = Path(__file__).resolve().parent
NAMES = ("k1", "k2", "k3", "k4", "k5", "c_u", "c_q", "c_r")
#: What else each run keeps: how close the law came to its singularity, and what it asked for.
DETAILS = ("decoupling_det_min", "decoupling_det_max", "tau_q_peak_commanded", "tau_r_peak_commanded",
           "tau_q_time_beyond_limit_s", "tau_r_time_beyond_limit_s", "theta_max_deg")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1302)
    parser.add_argument("--out", default=str(HERE.parent.parent / "docs" / "tuning" / "q2_scan.json"))
    args = parser.parse_args(argv)
    base = auvsim.load_scenario(str(HERE / "paper_exact_limited.toml"))
    p0 = base.param_vector()
    theta0 = np.array([p0[auvsim.manifest.PARAM.index(n)] for n in NAMES])
    rng = np.random.default_rng(np.random.SeedSequence(args.seed))
    thetas = [theta0] + [theta0 * 4.0 ** rng.uniform(-1, 1, len(NAMES)) for _ in range(args.samples)]
    settings = {"events on (faithful)": {}, "decoupling events off": {"events": {"det_threshold": 0.0,
                                                                                "det_sign_change": False}}}
    out = {"names": NAMES, "seed": args.seed, "samples": args.samples, "settings": {}}
    for label, change in settings.items():
        sc = base.updated(change) if change else base

        def one(theta, sc=sc):
            tuned = sc.updated(tune.scenario_changes(NAMES, theta, sc))
            ds = auvsim.simulate(tuned, record_every=10**9, progress=False)
            flat = metrics.flatten(metrics.compute(ds, tuned))
            return {"theta": theta.tolist(), "t_end": flat["t_end"], "event": flat["event"],
                    "completed": flat["completed"], "worst_corner_b_f": tune._worst_right_angle(flat),
                    **{key: flat[key] for key in DETAILS}}

        with ThreadPoolExecutor(2) as pool:
            rows = list(pool.map(one, thetas))
        t_end = np.array([r["t_end"] for r in rows])
        out["settings"][label] = {
            "paper_gains": rows[0], "runs": rows,
            "events": dict(collections.Counter(r["event"] or "none" for r in rows)),
            "completed": int(sum(r["completed"] for r in rows)), "t_end_median": float(np.median(t_end)),
            "t_end_max": float(np.max(t_end)), "longest": rows[int(np.argmax(t_end))]}
        s = out["settings"][label]
        print(f"{label}: {s['completed']} of {len(rows)} complete; t_end median {s['t_end_median']:.2f} s, "
              f"max {s['t_end_max']:.2f} s; events {s['events']}")
    Path(args.out).write_text(formatting.to_json(out, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
