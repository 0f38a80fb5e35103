"""The paper's law on the REMUS 100: every run, table and figure of docs/remus100_study.md.

    python examples/remus100_study.py --out DIR           # about 1 minute on one core
    python examples/remus100_study.py --out DIR --docs    # also rewrite the figures in docs/

Writes into DIR: ``table.md`` and ``table.json`` (one row per case of :data:`CASES`: outcome,
spiral and corner errors, peak demands, actuator saturation, roll), the two sweeps of
``examples/campaigns/remus100_corners.toml`` and ``remus100_gains.toml`` (campaign folders, run on
two threads), and the figures ``remus100_study_*.png``. Every case is a built-in scenario or a
stated change of one; tests/test_remus100_study.py holds the table to the reviewed numbers of
tests/reference/remus100_study.json.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

import auvsim
from auvsim import campaign, files, formatting
from auvsim.campaign import report as campaign_report
from auvsim.core import metrics, simulation

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent / "docs"
CAMPAIGNS = ("remus100_corners", "remus100_gains")
NO_LIMITS = [math.inf] * 3
#: The paper's input limits of D7 (docs/default_scenario.md), sized for its 185 kg vehicle.
PAPER_LIMITS = [500.0, 100.0, 200.0]


def _derived_vehicle():
    """The paper's 5-DOF parameters derived from the REMUS 100 at 1 m/s (docs/remus100.md §6)."""
    return auvsim.load_scenario("remus100").model_vehicle


#: Case -> (what it is, base scenario, changes). The order of the table.
CASES = {
    "exact, paper's start, forces": (
        "paper_exact's law and start on the REMUS 100, ideal forces", "paper_exact",
        {"plant": {"model": "remus100"}}),
    "exact, paper's start, fins": (
        "paper_exact's law and start on the REMUS 100, its propeller and fins", "paper_exact",
        {"plant": {"model": "remus100", "inputs": "fins"}}),
    "exact, from the spiral, forces": ("built-in remus100_exact", "remus100_exact", {}),
    "exact, from the spiral, fins": ("built-in remus100_fins_exact", "remus100_fins_exact", {}),
    "remedied, forces, paper's limits": (
        "paper_remedied on the REMUS 100, ideal forces within the paper's 500 N, 100 N m, 200 N m (never binding)",
        "remus100", {"limits": {"tau_max": PAPER_LIMITS}}),
    "remedied, 5-DOF plant of the REMUS": (
        "paper_remedied on the paper's 5-DOF plant with the REMUS 100's derived parameters (the controller's "
        "model as the plant)", "paper_remedied", "derived"),
    "remedied, forces, REMUS limits": ("built-in remus100", "remus100", {}),
    "remedied, fins": ("built-in remus100_fins", "remus100_fins", {}),
    "remedied, fins, corners 25 m": (
        "remus100_fins with the corners rounded to 25 m, the paper's gains", "remus100_fins",
        {"reference": {"corner_radius": 25.0}}),
    "remedied, forces, REMUS limits, corners 25 m": (
        "remus100 with the corners rounded to 25 m", "remus100", {"reference": {"corner_radius": 25.0}}),
    "remedied, fins, corners 25 m, k4 = 2": ("built-in remus100_fins_rounded", "remus100_fins_rounded", {}),
    "remedied, fins, corners 25 m, k4 = 2, Munk moments": (
        "remus100_fins_rounded with the Munk moments of C_A restored (munk_factor 1, as in Prestero's model)",
        "remus100_fins_rounded", {"plant": {"parameters": {"munk_factor": 1.0}}}),
}


def scenario_of(case):
    _, base, changes = CASES[case]
    if changes == "derived":
        changes = {"vehicle": _derived_vehicle(), "limits": {"tau_max": PAPER_LIMITS}}
    return auvsim.load_scenario(base).updated(changes)


def _window_max(ds, name, t0, t1):
    t = ds["time"].values
    values = np.abs(ds[name].values[(t >= t0) & (t < t1)])
    return float(values.max()) if values.size else None


def row(case, ds, sc):
    """One row of the table (JSON-storable; None where a run did not reach a window)."""
    m = metrics.compute(ds, sc)
    event = m["event"]
    a = m.get("actuators")
    corners = sc.trajectory.corners
    return {
        "case": case,
        "what": CASES[case][0],
        "variant": sc.variant,
        "outcome": "completes" if m["completed"] else f"{event['name']} at {event['time']:.2f} s",
        "E_max_on_spiral_after_100s": _window_max(ds, "E", 100.0, corners[0][1]) if corners else None,
        "corner_E_max_m": {k: v["E_max"] for k, v in m["corners"].items()},
        "peak_demand": {k: v["peak_commanded"] for k, v in m["inputs"].items()},
        "theta_max_deg": m["theta_max_deg"],
        "roll_max_deg": a["roll_max_deg"] if a else None,
        "rudder_peak_allocated_deg": a["delta_r"]["peak_allocated"] if a else None,
        "rudder_saturated_s": a["delta_r"]["time_saturated_s"] if a else None,
        "stern_saturated_s": a["delta_s"]["time_saturated_s"] if a else None,
        "shaft_saturated_s": a["n"]["time_saturated_s"] if a else None,
    }


def run_cases(record_every=10):
    rows, results = [], {}
    for case in CASES:
        sc = scenario_of(case)
        ds = simulation.simulate(sc, record_every=record_every, progress=False)
        rows.append(row(case, ds, sc))
        results[case] = (sc, ds)
    return rows, results


def _cell(value, digits=3):
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    return f"{value:.{digits}g}"


def table_markdown(rows):
    """The table of docs/remus100_study.md §2."""
    head = ("| case | outcome | spiral E [m] | a | b | c | d | e | f | peak tau_q, tau_r [N m] | roll [deg] "
            "| rudder asked [deg] | rudder, stern saturated [s] |")
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    for r in rows:
        c = r["corner_E_max_m"]
        lines.append("| " + " | ".join([
            formatting.markdown_cell(r["case"]), r["outcome"], _cell(r["E_max_on_spiral_after_100s"]),
            *(_cell(c[k]) for k in "abcdef"),
            f"{_cell(r['peak_demand']['tau_q'])}, {_cell(r['peak_demand']['tau_r'])}",
            _cell(r["roll_max_deg"], 2), _cell(r["rudder_peak_allocated_deg"]),
            "-" if r["rudder_saturated_s"] is None else f"{r['rudder_saturated_s']:.0f}, {r['stern_saturated_s']:.0f}",
        ]) + " |")
    return "\n".join(lines) + "\n"


def run_campaigns(out, workers=2):
    """The two sweeps (resumed if their folders are already complete)."""
    data = {}
    for name in CAMPAIGNS:
        spec = campaign.load(HERE / "campaigns" / f"{name}.toml")
        data[name] = campaign.run(spec, out / name, executor="threads", workers=workers, progress=False)
        campaign_report.write(data[name], spec, out / name)
    return data


# --- figures ------------------------------------------------------------------------------------------
def figures(results, sweeps, path_for):
    """The study's five figures (docs/remus100_study.md); returns their paths."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    return [_paths_figure(results, path_for, plt), _errors_figure(results, path_for, plt),
            _corner_b_figure(results, path_for, plt), _corners_figure(sweeps, path_for, plt),
            _gains_figure(sweeps, path_for, plt)]


def _paths_figure(results, path_for, plt):
    """The paths of the legs: ideal forces limited, fins, fins on the rounded reference."""
    shown = ("remedied, forces, REMUS limits", "remedied, fins", "remedied, fins, corners 25 m, k4 = 2")
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.6), layout="constrained", sharey=True)
    for ax, case in zip(axes, shown):
        sc, ds = results[case]
        t = ds["time"].values
        legs = t >= 980.0
        ref = sc.trajectory.position(np.linspace(980.0, sc.integrator.t_final, 3001))
        ax.plot(ds["y"].values[legs], ds["x"].values[legs], color="tab:blue", lw=1.8, alpha=0.8, label="REMUS 100")
        ax.plot(ref[:, 1], ref[:, 0], "k--", lw=0.9, label="reference")
        for label, tc in sc.trajectory.corners:
            pc = sc.trajectory.position([tc])[0]
            ax.annotate(label, (pc[1], pc[0]), xytext=(4, 4), textcoords="offset points", fontsize=8)
        worst = max(v for v in (row(case, ds, sc)["corner_E_max_m"][k] for k in "bcdef") if v is not None)
        ax.set_title(f"{case}\n{sc.name}: largest error at b-f {worst:.2f} m", fontsize=9)
        ax.set_xlabel("y (east) [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("x (north) [m]")
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("The corners of Section 5 (t >= 980 s) on the REMUS 100", fontsize=10)
    return _save(fig, path_for, "remus100_study_paths.png", plt)


def _errors_figure(results, path_for, plt):
    """E(t) over the corners."""
    fig, ax = plt.subplots(figsize=(11, 4.6), layout="constrained")
    for case in ("remedied, forces, paper's limits", "remedied, forces, REMUS limits", "remedied, fins",
                 "remedied, fins, corners 25 m", "remedied, fins, corners 25 m, k4 = 2"):
        sc, ds = results[case]
        t = ds["time"].values
        keep = t >= 950.0
        ax.semilogy(t[keep], np.maximum(ds["E"].values[keep], 1e-3), lw=1.1, label=case)
    ax.axhline(2.0, color="tab:red", ls=":", lw=1, label="2 m (the paper's claim)")
    sc = results["remedied, fins"][0]
    for label, tc in sc.trajectory.corners:
        ax.axvline(tc, color="0.8", lw=0.8, zorder=0)
        ax.text(tc + 3.0, 0.97, label, transform=ax.get_xaxis_transform(), ha="left", va="top", fontsize=8)
    ax.set_xlabel("time [s] (right-angle corners marked; the rounded reference turns earlier)")
    ax.set_ylabel("E [m]")
    ax.set_ylim(1e-2, 300)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Position error E on the legs of Section 5, REMUS 100", fontsize=10)
    return _save(fig, path_for, "remus100_study_errors.png", plt)


def _corner_b_figure(results, path_for, plt):
    """What breaks first at corner b: the yaw moment the law demands against what the rudder produces."""
    deg = 180.0 / math.pi
    fig, axes = plt.subplots(4, 2, figsize=(13, 10), layout="constrained", sharex="col")
    for col, case in enumerate(("remedied, fins", "remedied, fins, corners 25 m, k4 = 2")):
        sc, ds = results[case]
        t = ds["time"].values
        w = (t >= 1030.0) & (t <= 1130.0)
        ax = axes[0, col]
        ax.plot(t[w], ds["tau_r_demand"].values[w], lw=1, label="tau_r demanded by the law")
        ax.plot(t[w], ds["N_act"].values[w], lw=1.4, label="N produced by the rudder")
        ax.set_ylim(-6, 6)
        ax.set_ylabel("yaw moment [N m]")
        ax.set_title(case, fontsize=9)
        ax = axes[1, col]
        ax.plot(t[w], ds["delta_r_alloc"].values[w] * deg, ":", lw=1, label="allocation")
        ax.plot(t[w], ds["delta_r_act"].values[w] * deg, lw=1.4, label="rudder")
        ax.axhline(20, color="tab:red", ls=":", lw=0.8)
        ax.axhline(-20, color="tab:red", ls=":", lw=0.8, label="limit")
        ax.set_ylim(-60, 60)
        ax.set_ylabel("rudder [deg]")
        ax = axes[2, col]
        ax.plot(t[w], ds["r_d"].values[w] * deg, lw=1, label="r_d (virtual yaw rate, Eq. 23)")
        ax.plot(t[w], ds["r"].values[w] * deg, lw=1.4, label="r")
        ax.set_ylim(-40, 40)
        ax.set_ylabel("yaw rate [deg/s]")
        ax = axes[3, col]
        ax.plot(t[w], ds["E"].values[w], lw=1.4, label="E [m]")
        ax.plot(t[w], ds["phi"].values[w] * deg, lw=1, label="roll phi [deg]")
        ax.axhline(2.0, color="tab:red", ls=":", lw=0.8, label="2 m")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("E [m], phi [deg]")
        for a in axes[:, col]:
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle("Through corner b: on the right angle (left) the law demands many times the yaw moment the rudder "
                 "gives at 1 m/s\nand the rudder sits at its limit; on the 25 m arc (right) the demand stays within "
                 "the rudder's authority", fontsize=10)
    return _save(fig, path_for, "remus100_study_corner_b.png", plt)


def _corners_figure(sweeps, path_for, plt):
    """How round the corners must be (remus100_corners)."""
    ds = sweeps["remus100_corners"]
    radius = ds["reference.corner_radius"].values
    inputs = ds["plant.inputs"].values.astype(str)
    limited = np.isfinite(_tau_u_limit(ds))
    worst = np.nanmax(ds["corner_E_max"].sel(corner=list("bcdef")).values, axis=1)
    fig, ax = plt.subplots(figsize=(8.5, 5), layout="constrained")
    for mode in ("forces", "fins"):
        for lim, style in ((False, "-o"), (True, "--s")):
            sel = (inputs == mode) & (limited == lim)
            order = np.argsort(radius[sel])
            label = f"{'ideal forces' if mode == 'forces' else 'propeller and fins'}, " + \
                    ("limited to the actuators at 1 m/s" if lim else "no limits of Assumption 1")
            ax.semilogy(radius[sel][order], worst[sel][order], style, label=label)
    ax.axhline(2.0, color="tab:red", ls=":", lw=1, label="2 m")
    ax.axvline(18.9, color="0.5", ls="-.", lw=1, label="steady turning radius, 20 deg rudder, 1 m/s")
    ax.set_xlabel("corner radius of the reference [m]")
    ax.set_ylabel("largest E at the corners b-f [m]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("examples/campaigns/remus100_corners.toml: remus100_fins with rounded corners", fontsize=10)
    return _save(fig, path_for, "remus100_study_corners.png", plt)


def _gains_figure(sweeps, path_for, plt):
    """The yaw gains (remus100_gains)."""
    ds = sweeps["remus100_gains"]
    k2, k4 = ds["controller.k[1]"].values, ds["controller.k[3]"].values
    munk = ds["plant.parameters.munk_factor"].values
    corners = ds["corner_E_max"]
    at_a = corners.sel(corner="a").values
    at_bf = np.nanmax(corners.sel(corner=list("bcdef")).values, axis=1)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5), layout="constrained")
    for ax, factor in zip(axes, (0.0, 1.0)):
        sel = munk == factor
        xs, ys = np.unique(k4[sel]), np.unique(k2[sel])
        worst, text = np.full((len(ys), len(xs)), np.nan), np.empty((len(ys), len(xs)), dtype=object)
        for a, b, va, vb in zip(k2[sel], k4[sel], at_a[sel], at_bf[sel]):
            i, j = np.searchsorted(ys, a), np.searchsorted(xs, b)
            worst[i, j] = max(va, vb)
            text[i, j] = f"{_short(vb)} / {_short(va)}"
        if factor == 0.0:
            image = ax.imshow(worst, origin="lower", cmap="RdYlGn_r", vmin=0.0, vmax=4.0, aspect="auto")
            label = "largest E at any corner a-f [m] (2 m: yellow)"
        else:
            image = ax.imshow(np.log10(worst), origin="lower", cmap="magma_r", vmin=0.0, vmax=2.5, aspect="auto")
            label = "log10 of the largest E at any corner [m]"
        fig.colorbar(image, ax=ax, label=label)
        for i in range(len(ys)):
            for j in range(len(xs)):
                ax.text(j, i, text[i, j], ha="center", va="center", fontsize=8,
                        color="black" if factor == 0.0 else "white")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel("k4 (the paper: 0.5)")
        ax.set_ylabel("k2 (the paper: 0.5)")
        ax.set_title(("Fossen's C_A (munk_factor 0)" if factor == 0 else "Munk moments restored (munk_factor 1)")
                     + ": E at b-f / at a [m]", fontsize=9)
    fig.suptitle("examples/campaigns/remus100_gains.toml: remus100_fins_rounded (corners of 25 m) over k2 x k4",
                 fontsize=10)
    return _save(fig, path_for, "remus100_study_gains.png", plt)


def _short(value):
    return f"{value:.0f}" if value >= 10 else f"{value:.2g}"


def _tau_u_limit(ds):
    """The tau_u limit of each run of the corners sweep (the grid's limits.tau_max, written "79.3/1.35/0.962")."""
    return np.array([float(str(v).split("/")[0]) for v in ds["limits.tau_max"].values])


def _save(fig, path_for, name, plt):
    path = path_for(name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--docs", action="store_true", help="also write the figures into docs/")
    parser.add_argument("--workers", type=int, default=2, help="threads of the sweeps (default 2)")
    args = parser.parse_args(argv)
    out = files.check_folder(args.out)
    rows, results = run_cases()
    files.write_text_atomic(out / "table.json", formatting.to_json({"rows": rows}))
    files.write_text_atomic(out / "table.md", table_markdown(rows))
    sweeps = run_campaigns(out / "campaigns", workers=args.workers)
    written = figures(results, sweeps, out.joinpath)
    if args.docs:
        written += figures(results, sweeps, DOCS.joinpath)
    print(table_markdown(rows))
    for path in [out / "table.md", out / "table.json", *written]:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
