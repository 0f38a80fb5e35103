"""The navigation study: the typical sensor set with and without the filter, against perfect navigation
(docs/navigation.md §6-7), into docs/navigation/study.json.

    python examples/navigation_study.py --out navigation_study [--workers 2]   # 1144 runs in five campaigns

Runs (or resumes) ``examples/campaigns/navigation_sensors.toml`` (twenty noise seeds, the filter on and off,
the position fix with and without its bias, the paper's remedied law and the three baselines, paired) and
``navigation_perfect.toml`` (each family with perfect navigation) into ``OUT/<name>``, then writes, per family,
sensor set and navigation: the fraction of runs that complete, the median and 95 % quantile of the worst corner
error at b-f over the completed runs, the fraction of all runs that complete within 2 m, and the
perfect-navigation run's corner error; then the sweep of the fix's rate, noise and bias
(``navigation_sweep.toml``), the DVL lost (``navigation_dvl_loss.toml``) and lost for a stretch of 30, 100 or
300 s from 950 s (``navigation_dvl_outage.toml``), each cell's completion, median corner error and fraction within
2 m.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from auvsim import files

HERE = Path(__file__).resolve().parent
FAMILIES = ("paper", "los_pid", "ilos_pid", "alos_smc")
CAMPAIGNS = ("navigation_sensors", "navigation_perfect", "navigation_sweep", "navigation_dvl_loss",
             "navigation_dvl_outage")


def run_all(out, workers):
    from auvsim import campaign  # noqa: PLC0415

    return campaign.run_files(HERE / "campaigns", CAMPAIGNS, out, workers=workers)


#: The position fix's bias std of the study's two sensor sets (navigation_sensors.toml), as the store keeps it.
BIASES = {"typical": "0.5/0.5", "unbiased_fix": "0/0"}


def summary(data):
    """The study's numbers (module docstring) from the two campaigns' datasets."""
    from auvsim.campaign import analysis  # noqa: PLC0415

    sensors, perfect = data["navigation_sensors"], data["navigation_perfect"]
    worst = analysis.worst_corner_error(sensors)
    # the store keeps a compared setting's values as text
    family_of = sensors["controller.family"].values
    navigation_of = sensors["navigation.enabled"].values.astype(str)
    bias_of = sensors["sensors.position_bias_std"].values.astype(str)
    out = {}
    for family in FAMILIES:
        ref = perfect["controller.family"].values == family
        entry = {"perfect_corner_error": float(analysis.worst_corner_error(perfect)[ref][0]),
                 "perfect_completed": bool(perfect["completed"].values[ref][0])}
        for sensor_set, bias in BIASES.items():
            for navigated in (True, False):
                mask = (family_of == family) & (navigation_of == str(navigated)) & (bias_of == bias)
                completed = sensors["completed"].values[mask].astype(bool)
                done = worst[mask][completed & np.isfinite(worst[mask])]
                entry[f"{sensor_set}_{'filter' if navigated else 'raw'}"] = {
                    "runs": int(mask.sum()), "completed": float(completed.mean()),
                    "corner_median": float(np.median(done)) if done.size else None,
                    "corner_q95": float(np.quantile(done, 0.95)) if done.size else None,
                    "within_2m": float(np.mean(completed & (worst[mask] <= 2.0))),
                }
        out[family] = entry
    return out


ROWS = (("typical_filter", "typical", "filter"), ("typical_raw", "typical", "raw samples"),
        ("unbiased_fix_filter", "fix without bias", "filter"), ("unbiased_fix_raw", "fix without bias", "raw samples"))


def table(result):
    """The table of docs/navigation.md §6 (tests/test_navigation_study.py holds the page to it)."""
    def corner(v):
        return "-" if v is None else f"{v:.2f} m"

    lines = ["| family | perfect navigation: corner error | sensors | navigation | completed | corner error, median "
             "(95 %) | within 2 m |", "|---|---|---|---|---|---|---|"]
    for family, e in result.items():
        for key, sensors, label in ROWS:
            v = e[key]
            lines.append(f"| {family} | {corner(e['perfect_corner_error'])} | {sensors} | {label} | "
                         f"{100 * v['completed']:.0f} % | {corner(v['corner_median'])} ({corner(v['corner_q95'])}) | "
                         f"{100 * v['within_2m']:.0f} % |")
    return "\n".join(lines)


def _runs(ds, mask):
    """Completion, the median worst corner error of the completed runs and the fraction within 2 m, of ``mask``."""
    from auvsim.campaign import analysis  # noqa: PLC0415

    worst = analysis.worst_corner_error(ds)[mask]
    completed = ds["completed"].values[mask].astype(bool)
    done = worst[completed & np.isfinite(worst)]
    return {"runs": int(mask.sum()), "completed": float(completed.mean()),
            "corner_median": float(np.median(done)) if done.size else None,
            "within_2m": float(np.mean(completed & (worst <= 2.0)))}


def sweep_summary(ds):
    """Per fix bias, noise and rate (navigation_sweep.toml): :func:`_runs` of the ten seeds."""
    rate = ds["sensors.position_rate_hz"].values.astype(float)
    noise = ds["sensors.position_std"].values.astype(str)
    bias = ds["sensors.position_bias_std"].values.astype(str)
    out = {}
    for b in sorted(set(bias), reverse=True):
        out[b] = {n: {f"{r:g}": _runs(ds, (bias == b) & (noise == n) & (rate == r)) for r in sorted(set(rate))}
                  for n in sorted(set(noise), key=lambda v: float(v.split("/")[0]))}
    return out


def sweep_table(sweep, bias):
    """One table of docs/navigation.md §7: rows the fix's noise, columns its rate; completed, median corner error,
    within 2 m."""
    rows = sweep[bias]
    rates = list(next(iter(rows.values())))
    lines = ["| fix noise \\ rate | " + " | ".join(f"{r} Hz" for r in rates) + " |",
             "|---|" + "---|" * len(rates)]
    for noise, cells in rows.items():
        def cell(v):
            corner = "-" if v["corner_median"] is None else f"{v['corner_median']:.2f} m"
            return f"{100 * v['completed']:.0f} %, {corner}, {100 * v['within_2m']:.0f} %"
        lines.append(f"| {noise.split('/')[0]} m | " + " | ".join(cell(cells[r]) for r in rates) + " |")
    return "\n".join(lines)


#: The process models the DVL-loss campaign compares (navigation_dvl_loss.toml).
PROCESSES = ("kinematic", "model_aided")


def dvl_loss_summary(ds):
    """Per process model and family (navigation_dvl_loss.toml): :func:`_runs` of the ten seeds."""
    family, process = ds["controller.family"].values, ds["navigation.filter"].values.astype(str)
    return {p: {f: _runs(ds, (family == f) & (process == p)) for f in FAMILIES} for p in PROCESSES}


def dvl_loss_table(result):
    lines = ["| family | filter | completed | corner error, median | within 2 m |", "|---|---|---|---|---|"]
    for f in FAMILIES:
        for p in PROCESSES:
            v = result[p][f]
            corner = "-" if v["corner_median"] is None else f"{v['corner_median']:.2f} m"
            lines.append(f"| {f} | {p} | {100 * v['completed']:.0f} % | {corner} | {100 * v['within_2m']:.0f} % |")
    return "\n".join(lines)


#: The outages of navigation_dvl_outage.toml: from 950 s (50 s before corner a), their length in seconds.
OUTAGE_START_S = 950.0


def dvl_outage_summary(ds):
    """Per outage length, process model and family (navigation_dvl_outage.toml): :func:`_runs` of the ten seeds."""
    family, process = ds["controller.family"].values, ds["navigation.filter"].values.astype(str)
    outage = ds["sensors.velocity_outages"].values.astype(str)
    def pair(value):  # the store keeps the pairs as text, "((950.0, 980.0),)"
        start, stop = (float(v) for v in re.findall(r"[-+0-9.eE]+", value))
        if start != OUTAGE_START_S:
            raise ValueError(f"navigation_dvl_outage.toml: an outage from {start:g} s, not {OUTAGE_START_S:g} s")
        return start, stop

    out = {}
    for value in sorted(set(outage), key=lambda v: pair(v)[1]):
        start, stop = pair(value)
        out[f"{stop - start:g}"] = {p: {f: _runs(ds, (outage == value) & (family == f) & (process == p))
                                                 for f in FAMILIES} for p in PROCESSES}
    return out


def dvl_outage_table(result):
    """The table of docs/navigation.md §7.3: rows family and process, columns the outage's length; completed,
    median corner error, within 2 m."""
    lengths = list(result)
    lines = ["| family | filter | " + " | ".join(f"lost {n} s" for n in lengths) + " |",
             "|---|---|" + "---|" * len(lengths)]
    for f in FAMILIES:
        for p in PROCESSES:
            cells = []
            for n in lengths:
                v = result[n][p][f]
                corner = "-" if v["corner_median"] is None else f"{v['corner_median']:.2f} m"
                cells.append(f"{100 * v['completed']:.0f} %, {corner}, {100 * v['within_2m']:.0f} %")
            lines.append(f"| {f} | {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder of the campaigns (created)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", default=str(HERE.parent / "docs" / "navigation" / "study.json"))
    args = parser.parse_args(argv)
    if not Path(args.json).parent.is_dir():
        parser.error(f"--json {args.json}: no folder {Path(args.json).parent}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    data = run_all(out, args.workers)
    result = {"typical": summary(data), "sweep": sweep_summary(data["navigation_sweep"]),
              "dvl_loss": dvl_loss_summary(data["navigation_dvl_loss"]),
              "dvl_outage": dvl_outage_summary(data["navigation_dvl_outage"])}
    files.write_text_atomic(Path(args.json), json.dumps(result, indent=1) + "\n")
    print(table(result["typical"]))
    for bias in result["sweep"]:
        print(f"fix bias {bias}")
        print(sweep_table(result["sweep"], bias))
    print(dvl_loss_table(result["dvl_loss"]))
    print(dvl_outage_table(result["dvl_outage"]))


if __name__ == "__main__":
    main()
