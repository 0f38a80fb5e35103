"""The navigation filter's consistency over Monte Carlo runs (docs/navigation.md §5), into docs/navigation/.

    python examples/navigation_consistency.py [--runs 100] [--out docs/navigation]   # ~5 min on 2 cores

Runs ``paper_remedied_navigated`` (the typical sensors of docs/environment.md §3 and the filter in the loop)
for ``--runs`` noise seeds over the whole 1600 s, with each process model (``navigation.filter``: kinematic and
model-aided), recording every filter instant, and computes the checks of
Bar-Shalom, Li and Kirubarajan (2001, Estimation with Applications to Tracking and Navigation, §5.4):

- the NEES of the measured states (8 dof) averaged over the runs at each filter instant, against the
  two-sided 95 % band of that average, chi2(N n) / N; and its mean over the instants;
- each sensor group's NIS averaged over all its updates of all runs, against the band of that average;
- dead reckoning (``navigation.fuse`` without position): the fraction of runs whose horizontal position error
  at the end lies inside the filter's 2-sigma ellipse (86.5 % for a consistent filter).

Writes ``consistency.json`` (per process model every number and the bands; the machine) and ``consistency.png``;
the page's
numbers are read from the JSON by tests/test_navigation_consistency.py, which also reruns a few runs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2

import auvsim
from auvsim import files

GROUPS = {"position": 2, "depth": 1, "attitude": 2, "velocity": 3}
#: The measured states the NEES is over (derivation.layout.NAV_MEASURED).
STATES = ("x", "y", "z", "theta", "psi", "u", "v", "w")
NEES_DOF = 8
SCENARIO = "paper_remedied_navigated"


def machine():
    """Where it ran (the wall time in the JSON is of this machine)."""
    import os  # noqa: PLC0415
    import platform  # noqa: PLC0415

    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}


def runs(n, t_final=None, seed0=0, **navigation):
    """Yield the datasets of ``n`` seeded runs of the navigated scenario (with ``navigation``'s changes, such as
    ``filter="model_aided"``), recorded at the filter's instants."""
    base = auvsim.load_scenario(SCENARIO)
    change = {"navigation": navigation} if navigation else {}
    if t_final is not None:
        change["integrator"] = {"t_final": t_final}
    base = base.updated(change)
    every = int(base.run_inputs.setting("navigation_every"))
    for seed in range(seed0, seed0 + n):
        yield auvsim.simulate(base.updated({"scenario": {"seed": seed}}), record_every=every)


def band(count, dof, probability=0.95):
    """The two-sided band of the average of ``count`` chi-square variables of ``dof`` degrees of freedom."""
    tail = (1 - probability) / 2
    return [float(chi2.ppf(tail, count * dof) / count), float(chi2.ppf(1 - tail, count * dof) / count)]


def run_summary(seed, ds):
    """One run's numbers (stored, and recomputed bit for bit by tests/test_navigation_consistency.py)."""
    nis = {g: ds[f"nis_{g}"].values for g in GROUPS}
    return {"seed": seed, "completed": int(ds.attrs["completed"]), "E_max": float(ds["E"].max()),
            "nees_mean": float(np.nanmean(ds["nees"].values)),
            "nis_mean": {g: float(np.nanmean(v)) for g, v in nis.items()}}


#: The process models compared (``navigation.filter``).
FILTERS = ("kinematic", "model_aided")


def consistency(n, t_final=None, process="kinematic"):
    """NEES and NIS of ``n`` runs (module docstring) with the ``process`` model, and what else the runs say
    (completion, tracking)."""
    nees, nis, per_run = [], {g: [] for g in GROUPS}, []
    normalised = {n: [] for n in STATES}  # e_i^2 / P_ii per state: which states the filter is sure or unsure of
    completed, e_max, time_axis = 0, [], None
    for seed, ds in enumerate(runs(n, t_final, filter=process)):
        completed += int(ds.attrs["completed"])
        e_max.append(float(ds["E"].max()))
        value = ds["nees"].values
        nees.append(value)
        if time_axis is None or len(ds["time"]) < len(time_axis):
            time_axis = ds["time"].values
        for g in GROUPS:
            v = ds[f"nis_{g}"].values
            nis[g].append(v[~np.isnan(v)])
        per_run.append(run_summary(seed, ds))
        at = ~np.isnan(value)
        for name in STATES:
            e = ds[f"nav_{name}"].values[at] - ds[name].values[at]
            if name == "psi":
                e = (e + np.pi) % (2 * np.pi) - np.pi
            normalised[name].append(float(np.mean(e ** 2 / ds[f"nav_var_{name}"].values[at])))
    length = min(len(v) for v in nees)
    stack = np.array([v[:length] for v in nees])
    instants = ~np.isnan(stack).any(axis=0)  # the first instant (the prior) and the run's end are no instants
    average = stack[:, instants].mean(axis=0)
    lo, hi = band(n, NEES_DOF)
    out = {
        "runs": n, "completed": completed, "E_max_median": float(np.median(e_max)),
        "nees": {"dof": NEES_DOF, "band": [lo, hi], "mean": float(average.mean()), "median": float(np.median(average)),
                 "inside": float(np.mean((average >= lo) & (average <= hi))), "below": float(np.mean(average < lo)),
                 "above": float(np.mean(average > hi))},
        "nis": {},
        "normalised_error_squared": {name: float(np.mean(v)) for name, v in normalised.items()},
        "per_run": per_run,
    }
    for g, dof in GROUPS.items():
        values = np.concatenate(nis[g])
        out["nis"][g] = {"dof": dof, "updates": int(len(values)), "mean": float(values.mean()),
                         "band": band(len(values), dof),
                         "run_means_inside": float(np.mean([band(len(v), dof)[0] <= v.mean() <=
                                                            band(len(v), dof)[1] for v in nis[g]]))}
    series = {"time": time_axis[:length][instants].tolist(), "nees_average": average.tolist()}
    return out, series


def dead_reckoning(n, t_final=600.0, process="kinematic"):
    """The runs' horizontal position errors at ``t_final`` without position fixes, against their 2-sigma
    ellipses: the fraction inside (86.5 % for a consistent filter) and the errors' and sigmas' scale."""
    inside, radius, sigma = [], [], []
    for ds in runs(n, t_final, fuse=["depth", "attitude", "velocity"], filter=process):
        last = -1
        e = np.array([float(ds["nav_x"][last] - ds["x"][last]), float(ds["nav_y"][last] - ds["y"][last])])
        c = float(ds["nav_cov_x_y"][last])
        P = np.array([[float(ds["nav_var_x"][last]), c], [c, float(ds["nav_var_y"][last])]])
        inside.append(float(e @ np.linalg.solve(P, e)) <= chi2.ppf(0.8647, 2))
        radius.append(float(np.hypot(*e)))
        sigma.append(float(np.sqrt(np.trace(P))))
    return {"runs": n, "t_final": t_final, "inside_2_sigma": float(np.mean(inside)),
            "error_median": float(np.median(radius)), "sigma_median": float(np.median(sigma))}


def table(result):
    """The table of docs/navigation.md §5.4, from ``consistency.json`` (tests/test_navigation_consistency.py
    holds the page to it)."""
    nees = result["nees"]
    lines = ["| check | value | 95 % band | inside the band |", "|---|---|---|---|",
             f"| NEES averaged over the {result['runs']} runs, {nees['dof']} dof: mean over the instants | "
             f"{nees['mean']:.2f} | [{nees['band'][0]:.2f}, {nees['band'][1]:.2f}] at each instant | "
             f"{100 * nees['inside']:.0f} % of the instants ({100 * nees['below']:.0f} % below, "
             f"{100 * nees['above']:.0f} % above) |"]
    for g, v in result["nis"].items():
        inside = v["band"][0] <= v["mean"] <= v["band"][1]
        lines.append(f"| {g} NIS, {v['dof']} dof, over {v['updates']:,} updates | {v['mean']:.3f} | "
                     f"[{v['band'][0]:.3f}, {v['band'][1]:.3f}] | {'yes' if inside else 'no'}; each run's own "
                     f"average inside its band in {100 * v['run_means_inside']:.0f} % of the runs |")
    return "\n".join(lines)


def figure(series, results, path):
    """Per process model: the run-averaged NEES at every instant and over each second against its band, and the
    per-state mean of e^2 / P."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(len(FILTERS), 2, figsize=(12, 4.0 * len(FILTERS)), gridspec_kw={"width_ratios": [2.2, 1]},
                             squeeze=False)
    for (ax, bx), process in zip(axes, FILTERS):
        result = results[process]
        lo, hi = result["nees"]["band"]
        t, average = np.asarray(series[process]["time"]), np.asarray(series[process]["nees_average"])
        ax.plot(t, average, lw=0.3, color="C0", alpha=0.35, label=f"NEES averaged over {result['runs']} runs, every instant")
        per_second = int(round(1.0 / (t[1] - t[0])))
        m = len(average) // per_second * per_second
        ax.plot(t[:m].reshape(-1, per_second).mean(axis=1), average[:m].reshape(-1, per_second).mean(axis=1), lw=1.4,
                color="C0", label="its mean over each second")
        ax.axhspan(lo, hi, color="C2", alpha=0.25, label=f"95 % band of the run average [{lo:.2f}, {hi:.2f}]")
        ax.axhline(NEES_DOF, color="C2", lw=1, ls="--", label=f"consistent: {NEES_DOF} (dof)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("average NEES (x, y, z, theta, psi, u, v, w)")
        ax.set_title(f"{process} process: NEES inside its band {100 * result['nees']['inside']:.0f} % of the instants, "
                     f"below {100 * result['nees']['below']:.0f} %, above {100 * result['nees']['above']:.0f} %",
                     fontsize=10)
        ax.set_ylim(0, 2 * hi)
        ax.legend(loc="lower right", fontsize=8)
        ax.grid(alpha=0.3)
        ratios = result["normalised_error_squared"]
        bx.bar(list(ratios), list(ratios.values()), color="C0")
        bx.axhline(1.0, color="C2", ls="--", lw=1, label="consistent: 1")
        bx.set_yscale("log")
        bx.set_ylim(0.1, 3)
        bx.set_ylabel("mean e^2 / P")
        bx.set_title(f"{process}, per state: error^2 / variance\n(below 1: more unsure than wrong)", fontsize=10)
        bx.legend(fontsize=8)
        bx.grid(alpha=0.3, axis="y")
    fig.suptitle(f"{SCENARIO}: consistency of the navigation filter over {results[FILTERS[0]]['runs']} Monte Carlo runs",
                 fontsize=11)
    fig.tight_layout()
    with files.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs" / "navigation"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    if not out.is_dir():
        parser.error(f"--out {out}: no such folder")
    results, series = {}, {}
    for process in FILTERS:
        started = time.perf_counter()
        results[process], series[process] = consistency(args.runs, process=process)
        results[process]["dead_reckoning"] = dead_reckoning(args.runs, process=process)
        results[process]["wall_s"] = time.perf_counter() - started
        results[process]["scenario"] = SCENARIO
        results[process]["filter"] = process
    results["machine"] = machine()
    files.write_text_atomic(out / "consistency.json", json.dumps(results, indent=1) + "\n")
    figure(series, results, out / "consistency.png")
    for process in FILTERS:
        print(process)
        print(table(results[process]))


if __name__ == "__main__":
    main()
