"""The numbers of docs/baselines.md §7 from the campaigns and tunings it names, into docs/baselines/summary.json.

    auvsim campaign examples/campaigns/baselines_paired.toml --out baselines_paired
    auvsim campaign examples/campaigns/baselines_currents.toml --out baselines_currents
    python examples/baselines_summary.py --paired baselines_paired --currents baselines_currents

Per family: completion, the worst corner error at b-f (median, 95 % quantile, the share of the runs
that complete with it within 2 m), the cross-track RMS, the peak commands and the time beyond the
limits (medians); in currents, the medians per current type and speed.  The tuned families' validation
numbers are read from the tuning folders (``docs/tuning/q1_remedied``, ``docs/baselines/tuned_*``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import xarray as xr

from auvsim import files
from auvsim.campaign import analysis

FAMILIES = ("paper", "los_pid", "ilos_pid", "alos_smc")
REPO = Path(__file__).resolve().parent.parent
TUNINGS = {"paper": REPO / "docs" / "tuning" / "q1_remedied",
           **{f: REPO / "docs" / "baselines" / f"tuned_{f}" for f in FAMILIES[1:]}}


def _median(values):
    values = values[np.isfinite(values)]
    return float(np.median(values)) if values.size else None


def family_summary(ds, mask):
    """The numbers of one family over the runs ``mask``."""
    completed = ds["completed"].values[mask].astype(bool)
    worst = analysis.worst_corner_error(ds)[mask]
    finite = worst[np.isfinite(worst)]
    beyond = sum(analysis.metric(ds, f"tau_{a}_time_beyond_limit_s")[mask] for a in "uqr")
    return {
        "runs": int(mask.sum()),
        "completed": float(completed.mean()),
        "within_2m_at_b_f": float(np.mean(completed & (np.nan_to_num(worst, nan=np.inf) <= 2.0))),
        "worst_corner_E_median": _median(worst),
        "worst_corner_E_q95": float(np.quantile(finite, 0.95)) if finite.size else None,
        "cross_track_rms_median": _median(analysis.metric(ds, "cross_track_rms")[mask]),
        "vertical_track_rms_median": _median(analysis.metric(ds, "vertical_track_rms")[mask]),
        **{f"tau_{a}_peak_commanded_median": _median(analysis.metric(ds, f"tau_{a}_peak_commanded")[mask])
           for a in "uqr"},
        "time_beyond_limits_median": _median(beyond),
    }


def paired_summary(folder):
    ds = xr.open_dataset(Path(folder) / "campaign.nc")
    family = ds["controller.family"].values
    return {f: family_summary(ds, family == f) for f in FAMILIES}


def currents_summary(folder):
    ds = xr.open_dataset(Path(folder) / "campaign.nc")
    family, kind, speed = (ds[k].values for k in ("controller.family", "current.type", "current.speed"))
    return {t: {f: {f"{s:g}": family_summary(ds, (family == f) & (kind == t) & np.isclose(speed, s))
                    for s in np.unique(speed)} for f in FAMILIES} for t in np.unique(kind).tolist()}


def tuned_summary():
    out = {}
    for family, folder in TUNINGS.items():
        validation = json.loads((folder / "metrics.json").read_text())["validation"]
        out[family] = {when: {k: {"mean": v["mean"], "worst": v["worst"]} for k, v in validation[when]["metrics"].items()}
                       | {"objective": validation[when]["objective"]} for when in ("before", "after")}
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paired", required=True, help="folder of the baselines_paired campaign")
    parser.add_argument("--currents", required=True, help="folder of the baselines_currents campaign")
    parser.add_argument("--out", default=str(REPO / "docs" / "baselines" / "summary.json"))
    args = parser.parse_args(argv)
    summary = {"paired": paired_summary(args.paired), "currents": currents_summary(args.currents),
               "tuned": tuned_summary()}
    files.write_text_atomic(Path(args.out), json.dumps(summary, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
