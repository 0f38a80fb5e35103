"""The numbers of docs/baselines.md §7 from the campaigns and tunings it names, into docs/baselines/summary.json.

    auvsim campaign examples/campaigns/baselines_paired.toml --out baselines_paired
    auvsim campaign examples/campaigns/baselines_currents.toml --out baselines_currents
    auvsim campaign examples/campaigns/baselines_remus100.toml --out baselines_remus100
    auvsim campaign examples/campaigns/baselines_sensors.toml --out baselines_sensors
    for f in paper los_pid ilos_pid alos_smc; do
        auvsim campaign examples/campaigns/baselines_tuned_$f.toml --out baselines_tuned_$f; done
    for f in paper los_pid ilos_pid alos_smc pvs_autopilots; do
        auvsim campaign examples/campaigns/baselines_remus100_tuned_$f.toml --out baselines_remus100_tuned_$f; done
    python examples/baselines_summary.py --paired baselines_paired --currents baselines_currents \
        --tuned baselines_tuned_paper baselines_tuned_los_pid baselines_tuned_ilos_pid baselines_tuned_alos_smc \
        --remus baselines_remus100 --sensors baselines_sensors --remus-tuned baselines_remus100_tuned_paper \
        baselines_remus100_tuned_los_pid baselines_remus100_tuned_ilos_pid baselines_remus100_tuned_alos_smc \
        baselines_remus100_tuned_pvs_autopilots

Per family: completion, the worst corner error at b-f (median, 95 % quantile, the share of the runs
that complete with it within 2 m), the cross-track RMS, the peak commands and the time beyond the
limits (medians); in currents, the medians per current type and speed.  The tuned families' validation
numbers are read from the tuning folders (``docs/tuning/q1_remedied``, ``docs/baselines/tuned_*``), and,
from the four ``baselines_tuned_*`` campaigns (the same 500 conditions at each family's tuned gains), the
same numbers and the paired differences of the worst corner error from the paper's law (median, 95 %
bootstrap interval), after checking that the campaigns drew the same conditions; the same for the five
families tuned on the REMUS 100 (``docs/baselines/tuned_remus100_*``, ``baselines_remus100_tuned_*``).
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
#: The families of question 4: PythonVehicleSimulator's REMUS 100 autopilots fly the REMUS only.
REMUS_FAMILIES = FAMILIES + ("pvs_autopilots",)
REPO = Path(__file__).resolve().parent.parent
TUNINGS = {"paper": REPO / "docs" / "tuning" / "q1_remedied",
           **{f: REPO / "docs" / "baselines" / f"tuned_{f}" for f in FAMILIES[1:]}}
#: Every family tuned on the REMUS 100 with its fins (docs/baselines.md §7.4): by `auvsim tune` (L-BFGS-B) and by
#: the coordinate search of examples/remus100_scan.py, on the same objective and training conditions.
REMUS_TUNINGS = {f: REPO / "docs" / "baselines" / f"tuned_remus100_{f}" for f in REMUS_FAMILIES}
REMUS_SCANS = {f: REPO / "docs" / "baselines" / f"scanned_remus100_{f}" for f in REMUS_FAMILIES}
FINS = ("n", "delta_s", "delta_r")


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


def tuned_summary(tunings=TUNINGS):
    """The validation numbers of each family's tuning folder, before and after."""
    out = {}
    for family, folder in tunings.items():
        validation = json.loads((folder / "metrics.json").read_text())["validation"]
        out[family] = {when: {k: {"mean": v["mean"], "worst": v["worst"], "runs": v["runs"]}
                              for k, v in validation[when]["metrics"].items()}
                       | {"objective": validation[when]["objective"]} for when in ("before", "after")}
    return out


def _fins(ds, mask):
    """The fins' and the propeller's time in saturation (medians)."""
    return {f"{a}_time_saturated_median": _median(ds[f"{a}_time_saturated_s"].values[mask].astype(float)) for a in FINS}


def remus_tunings_summary():
    """Per family on the REMUS: the training objective before and after each of its two tunings, their
    parameters and evaluations, and the one its baselines_remus100_tuned_* campaign flies (the lower)."""
    out = {}
    for family in REMUS_FAMILIES:
        lbfgsb = json.loads((REMUS_TUNINGS[family] / "history.json").read_text())
        scan = json.loads((REMUS_SCANS[family] / "scan.json").read_text())
        entry = {"params": lbfgsb["params"], "start_objective": lbfgsb["history"][0]["value"],
                 "lbfgsb": {"objective": lbfgsb["history"][-1]["value"], "theta": lbfgsb["theta"],
                            "evaluations": lbfgsb["evaluations"], "message": lbfgsb["message"]},
                 "scan": {"objective": scan["best_objective"], "theta": scan["best"],
                          "evaluations": len(scan["evaluations"])}}
        if scan["params"] != lbfgsb["params"] or scan["start_objective"] != entry["start_objective"]:
            raise SystemExit(f"{family}: the scan and the tuning started from other points or parameters")
        entry["flown"] = "lbfgsb" if entry["lbfgsb"]["objective"] <= entry["scan"]["objective"] else "scan"
        out[family] = entry
    return out


def tuned_campaigns_summary(folders, families=FAMILIES, fins=False):
    """The families at their tuned gains over the same conditions (one campaign each, ``families`` order, the
    paper's law first), paired by condition; with ``fins``, the fins' time in saturation too."""
    sets = [xr.open_dataset(Path(f) / "campaign.nc") for f in folders]
    varied = [k for k in sets[0].coords if "." in k]
    for ds in sets[1:]:
        for k in varied:
            if not np.array_equal(ds[k].values, sets[0][k].values):
                raise SystemExit(f"the campaigns drew other conditions ({k}): give campaigns of the same design and seed")
    out = {}
    paper = analysis.worst_corner_error(sets[0])
    for family, ds in zip(families, sets):
        every = np.ones(ds.sizes["run"], dtype=bool)
        out[family] = family_summary(ds, every) | (_fins(ds, every) if fins else {})
        if family != "paper":
            diff = analysis.worst_corner_error(ds) - paper
            finite = diff[np.isfinite(diff)]
            out[family]["worst_corner_E_minus_paper"] = {
                "median": float(np.median(finite)), "interval": analysis.bootstrap_interval(finite, np.median),
                "pairs": int(finite.size), "smaller_than_paper": float(np.mean(finite < 0))}
    return out


def remus_summary(folder):
    """Question 4: per family, with the fins' time in saturation (medians)."""
    ds = xr.open_dataset(Path(folder) / "campaign.nc")
    family = ds["controller.family"].values
    return {f: family_summary(ds, family == f) | _fins(ds, family == f) for f in REMUS_FAMILIES}


def sensors_summary(folder):
    """Question 5: per position-fix noise and family, with the events that ended runs."""
    ds = xr.open_dataset(Path(folder) / "campaign.nc")
    family, noise = ds["controller.family"].values, ds["sensors.position_std"].values
    out = {}
    for level in np.unique(noise).tolist():
        out[level] = {}
        for f in FAMILIES:
            mask = (family == f) & (noise == level)
            events = [e for e in ds["event"].values[mask].tolist() if e]
            out[level][f] = family_summary(ds, mask) | {
                "E_rms_median": _median(ds["E_rms"].values[mask].astype(float)), "events": sorted(set(events)),
                "event_times": sorted(float(t) for t in ds["event_time"].values[mask] if np.isfinite(t))}
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paired", required=True, help="folder of the baselines_paired campaign")
    parser.add_argument("--currents", required=True, help="folder of the baselines_currents campaign")
    parser.add_argument("--tuned", nargs=4, metavar="FOLDER",
                        help="the baselines_tuned_{paper,los_pid,ilos_pid,alos_smc} campaign folders, in that order")
    parser.add_argument("--remus", metavar="FOLDER", help="the baselines_remus100 campaign folder")
    parser.add_argument("--remus-tuned", nargs=5, metavar="FOLDER",
                        help="the baselines_remus100_tuned_{paper,los_pid,ilos_pid,alos_smc,pvs_autopilots} campaign "
                             "folders, in that order")
    parser.add_argument("--sensors", metavar="FOLDER", help="the baselines_sensors campaign folder")
    parser.add_argument("--out", default=str(REPO / "docs" / "baselines" / "summary.json"))
    args = parser.parse_args(argv)
    summary = {"paired": paired_summary(args.paired), "currents": currents_summary(args.currents),
               "tuned": tuned_summary()}
    if args.tuned:
        summary["tuned_campaigns"] = tuned_campaigns_summary(args.tuned)
    if args.remus:
        summary["remus100"] = remus_summary(args.remus)
    if args.remus_tuned:
        summary["remus100_tuned"] = tuned_summary(REMUS_TUNINGS)
        summary["remus100_tunings"] = tunings = remus_tunings_summary()
        for family, folder in zip(REMUS_FAMILIES, args.remus_tuned):  # each campaign flies its family's better tuning
            base = json.loads((Path(folder) / "campaign.json").read_text())["campaign"]["campaign"]["base"]
            flown = (REMUS_TUNINGS if tunings[family]["flown"] == "lbfgsb" else REMUS_SCANS)[family]
            if Path(base).parent.name != flown.name:
                raise SystemExit(f"{folder} flies {base}, not {family}'s better tuning {flown.name}")
        summary["remus100_tuned_campaigns"] = tuned_campaigns_summary(args.remus_tuned, REMUS_FAMILIES, fins=True)
    if args.sensors:
        summary["sensors"] = sensors_summary(args.sensors)
    files.write_text_atomic(Path(args.out), json.dumps(summary, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
