#!/usr/bin/env python
"""Paired comparison on the validation sample of docs/tuning.md §4 and §6: every tuned setting run on
the same 12 validation conditions (examples/campaigns/tuning_conditions.toml, seed 1314 = the
campaign's seed + 1, as `auvsim tune` draws them), run by run. Plain compiled runs, about a minute.

    python examples/tuning/validation_pairs.py [--out docs/tuning/validation_pairs.json]

Prints, per setting, the worst error at the right-angle corners b-f of every run, and the paired
differences against the paper's gains (and between the tuned bio-inspired and linear laws).
"""

import argparse
from pathlib import Path

import numpy as np

import auvsim
from auvsim import formatting
from auvsim.tune import optimize as tune

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
CONDITIONS = REPO / "examples" / "campaigns" / "tuning_conditions.toml"
VALIDATION_SEED = 1314
#: label -> scenario (built-in name or file).
SETTINGS = {
    "bio, paper's gains": "paper_remedied",
    "bio, k tuned (q1_remedied)": str(REPO / "docs" / "tuning" / "q1_remedied" / "tuned.toml"),
    "bio, k A B tuned (q3_bio)": str(REPO / "docs" / "tuning" / "q3_bio" / "tuned.toml"),
    "linear, paper's gains": str(HERE / "paper_remedied_linear.toml"),
    "linear, k A B tuned (q3_linear)": str(REPO / "docs" / "tuning" / "q3_linear" / "tuned.toml"),
}
PAIRS = (("bio, k tuned (q1_remedied)", "bio, paper's gains"),
         ("bio, k A B tuned (q3_bio)", "bio, paper's gains"),
         ("linear, k A B tuned (q3_linear)", "linear, paper's gains"),
         ("bio, k A B tuned (q3_bio)", "linear, k A B tuned (q3_linear)"),
         ("linear, paper's gains", "bio, paper's gains"))
KEYS = ("corner_E_max_b_f", "E_rms", "tau_u_peak_commanded", "tau_r_peak_commanded", "time_beyond_limits")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(REPO / "docs" / "tuning" / "validation_pairs.json"))
    parser.add_argument("--samples", type=int, default=12)
    args = parser.parse_args(argv)
    rows = {}
    for label, source in SETTINGS.items():
        sc = auvsim.load_scenario(source)
        scenarios = tune.conditions(sc, CONDITIONS, seed=VALIDATION_SEED, samples=args.samples)
        rows[label] = tune.run_metrics(scenarios, (), np.zeros(0), threads=2)
        worst = [r["corner_E_max_b_f"] for r in rows[label]]
        print(f"{label}: worst E at b-f {np.mean(worst):.4g} m mean; per run " + " ".join(f"{w:.3f}" for w in worst))
    pairs = {}
    for a, b in PAIRS:
        entry = {}
        for key in KEYS:
            d = np.array([ra[key] - rb[key] for ra, rb in zip(rows[a], rows[b])])
            entry[key] = {"mean": float(np.mean(d)), "min": float(np.min(d)), "max": float(np.max(d)),
                          "a_smaller": int(np.sum(d < 0)), "runs": int(d.size)}
        pairs[f"{a} - {b}"] = entry
        c = entry["corner_E_max_b_f"]
        print(f"{a} - {b}: worst E at b-f {c['mean']:+.4f} m mean [{c['min']:+.4f}, {c['max']:+.4f}], "
              f"smaller in {c['a_smaller']} of {c['runs']}")
    Path(args.out).write_text(formatting.to_json({"seed": VALIDATION_SEED, "samples": args.samples,
                                                  "runs": rows, "pairs": pairs}, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
