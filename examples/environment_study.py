"""The environment study: the default law (and the exact law) in currents, waves, noisy sampled
measurements and lagging actuators (docs/environment_study.md).

Runs (or resumes) the nine ``examples/campaigns/ocean_*.toml`` campaigns into ``OUT/<name>``,
then writes ``OUT/environment_study.md`` (the tables) and ``OUT/environment_study.png`` (the
summary figure)::

    python examples/environment_study.py --out environment_study [--workers 2]

Every number in the tables is a mean over the runs of one condition (several directions or
realisations): "completed" is the fraction of runs that reach t = 1600 s, "corner E" the largest
position error at the right-angle corners b-f of the completed runs (worst over the runs).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CAMPAIGNS = ("ocean_currents", "ocean_currents_on_spiral", "ocean_currents_exact", "ocean_waves",
             "ocean_waves_on_spiral", "ocean_sensors", "ocean_sensors_on_spiral", "ocean_actuators",
             "ocean_actuators_on_spiral")
#: WMO sea state of each significant wave height of ocean_waves.toml (the middle of its band).
SEA_STATE = {0.3: 2, 0.875: 3, 1.875: 4, 3.25: 5}


def run_all(out, workers):
    from auvsim import campaign  # noqa: PLC0415

    return campaign.run_files(HERE / "campaigns", CAMPAIGNS, out, workers=workers)


def by_value(ds, key, values=None):
    """{value: (fraction completed, worst corner error of the completed runs or nan, runs)} over ``key``."""
    from auvsim.campaign import analysis  # noqa: PLC0415

    coord = ds.coords[key].values
    values = sorted(set(coord.tolist())) if values is None else values
    completed = ds["completed"].values.astype(bool)
    corner = analysis.metric(ds, "corner_E_max_worst")
    out = {}
    for v in values:
        select = coord == v
        done = select & completed & np.isfinite(corner)
        out[v] = (float(completed[select].mean()), float(corner[done].max()) if done.any() else np.nan,
                  int(select.sum()))
    return out


def _cell(entry):
    fraction, corner, _ = entry
    return f"{100 * fraction:.0f} % / " + ("-" if np.isnan(corner) else f"{corner:.2f} m")


def _split(ds, key, value):
    select = ds.coords[key].values == value
    return ds.isel(run=np.flatnonzero(select))


def tables(data):
    lines = ["Each cell: runs completed / largest corner error b-f of the completed runs (worst over the "
             "runs of the cell).", ""]
    speeds = sorted(set(data["ocean_currents"].coords["current.speed"].values.tolist()))
    lines += ["### Constant currents (8 directions per speed)", "",
              "| current [m/s] | default law, paper's start | default law, on the spiral | exact law, on the spiral "
              "(limits 300/100/100, decoupling events off) |", "|---|---|---|---|"]
    cols = [by_value(data[n], "current.speed", speeds) for n in ("ocean_currents", "ocean_currents_on_spiral",
                                                                 "ocean_currents_exact")]
    lines += [f"| {s:g} | " + " | ".join(_cell(c[s]) for c in cols) + " |" for s in speeds]
    heights = sorted(SEA_STATE)
    lines += ["", "### Waves near the surface (JONSWAP, 3 directions x 3 realisations per sea state)", "",
              "| sea state (Hs) | default law, paper's start | default law, on the spiral |", "|---|---|---|"]
    cols = [by_value(data[n], "disturbance.significant_height", heights) for n in ("ocean_waves",
                                                                                  "ocean_waves_on_spiral")]
    lines += [f"| {SEA_STATE[h]} ({h:g} m) | " + " | ".join(_cell(c[h]) for c in cols) + " |" for h in heights]
    lines += ["", "### Sampled, noisy measurements (typical DVL, AHRS, depth and gyro; the horizontal position "
              "fix swept; 3 realisations)", "",
              "| position fix noise [m] | 1 Hz, paper's start | 5 Hz, paper's start | 1 Hz, on the spiral | 5 Hz, "
              "on the spiral |", "|---|---|---|---|---|"]
    noises = sorted(set(data["ocean_sensors"].coords["sensors.position_std"].values.tolist()),
                    key=lambda v: float(v.split("/")[0]))
    cols = [by_value(_split(data[n], "sensors.position_rate_hz", rate), "sensors.position_std", noises)
            for n in ("ocean_sensors", "ocean_sensors_on_spiral") for rate in (1.0, 5.0)]
    cols = [cols[0], cols[1], cols[2], cols[3]]
    lines += [f"| {v.split('/')[0]} | " + " | ".join(_cell(c[v]) for c in cols) + " |" for v in noises]
    lines += ["", "### First-order actuators (all three inputs)", "",
              "| time constant [s] | no rate limit, paper's start | rate limit 500 N/s, 100 and 200 N m/s, paper's "
              "start | no rate limit, on the spiral | rate limit, on the spiral |", "|---|---|---|---|---|"]
    lags = sorted(set(data["ocean_actuators"].coords["actuators.time_constant"].values.tolist()),
                  key=lambda v: float(v.split("/")[0]))
    rates = sorted(set(data["ocean_actuators"].coords["actuators.rate_limit"].values.tolist()), reverse=True)
    cols = [by_value(_split(data[n], "actuators.rate_limit", r), "actuators.time_constant", lags)
            for n in ("ocean_actuators", "ocean_actuators_on_spiral") for r in rates]
    lines += [f"| {v.split('/')[0]} | " + " | ".join(_cell(c[v]) for c in cols) + " |" for v in lags]
    return "\n".join(lines) + "\n"


def figure(data, path):
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(2, 4, figsize=(15, 6.4), layout="constrained", sharex="col")

    def panel(col, curves, xlabel, xs_of=float):
        for label, entries, style in curves:
            xs = [xs_of(v) for v in entries]
            axes[0, col].plot(xs, [100 * e[0] for e in entries.values()], style, label=label)
            axes[1, col].plot(xs, [e[1] for e in entries.values()], style, label=label)
        axes[0, col].set_ylim(-5, 105)
        axes[1, col].axhline(2.0, color="tab:red", ls=":", lw=1)
        axes[1, col].set_xlabel(xlabel)
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
        axes[0, col].legend(fontsize=7, loc="lower left")

    speeds = sorted(set(data["ocean_currents"].coords["current.speed"].values.tolist()))
    panel(0, [("default law, paper's start", by_value(data["ocean_currents"], "current.speed", speeds), "o-"),
              ("default law, on the spiral", by_value(data["ocean_currents_on_spiral"], "current.speed", speeds),
               "s--"),
              ("exact law, on the spiral", by_value(data["ocean_currents_exact"], "current.speed", speeds), "^-")],
          "constant current speed [m/s] (8 directions)")
    heights = sorted(SEA_STATE)
    panel(1, [("paper's start", by_value(data["ocean_waves"], "disturbance.significant_height", heights), "o-"),
              ("on the spiral", by_value(data["ocean_waves_on_spiral"], "disturbance.significant_height", heights),
               "s--")], "significant wave height [m] (sea states 2-5)")
    noises = sorted(set(data["ocean_sensors"].coords["sensors.position_std"].values.tolist()),
                    key=lambda v: float(v.split("/")[0]))
    panel(2, [(f"{int(rate)} Hz fix, {start}", by_value(_split(data[n], "sensors.position_rate_hz", rate),
                                                         "sensors.position_std", noises), style)
              for n, start in (("ocean_sensors", "paper's start"), ("ocean_sensors_on_spiral", "on the spiral"))
              for rate, style in ((1.0, "o-" if start[0] == "p" else "s--"), (5.0, "v-" if start[0] == "p" else "d--"))],
          "position fix white noise std [m]", xs_of=lambda v: float(v.split("/")[0]))
    lags = sorted(set(data["ocean_actuators"].coords["actuators.time_constant"].values.tolist()),
                  key=lambda v: float(v.split("/")[0]))
    rates = sorted(set(data["ocean_actuators"].coords["actuators.rate_limit"].values.tolist()), reverse=True)
    panel(3, [(f"{'no rate limit' if r.startswith('inf') else 'rate-limited'}, {start}",
               by_value(_split(data[n], "actuators.rate_limit", r), "actuators.time_constant", lags), style)
              for n, start in (("ocean_actuators", "paper's start"), ("ocean_actuators_on_spiral", "on the spiral"))
              for r, style in zip(rates, ("o-", "v-") if start[0] == "p" else ("s--", "d--"))],
          "actuator time constant [s]", xs_of=lambda v: float(v.split("/")[0]))
    axes[0, 0].set_ylabel("runs completed [%]")
    axes[1, 0].set_ylabel("largest corner error b-f [m]\n(completed runs; dotted: 2 m)")
    for ax, title in zip(axes[0], ("currents", "waves near the surface", "position fix noise", "actuator lag")):
        ax.set_title(title, fontsize=10)
    fig.suptitle("paper_remedied (and the exact law) in the ocean: which runs complete, and their corner errors",
                 fontsize=11)
    fig.savefig(path, dpi=110, format="png")
    plt.close(fig)


SENSOR_GROUPS = ("position", "depth", "attitude", "velocity", "rates")


def sensor_groups(seeds=(0, 1, 2)):
    """One sensor group at a time at its typical noise and bias, the others sampled but exact.

    Returns markdown: per case and seed, the event (or completed) and the largest E after 100 s.
    """
    from auvsim import load_scenario  # noqa: PLC0415
    from auvsim.core import simulation  # noqa: PLC0415

    base = load_scenario("paper_remedied")
    exact = {}
    for g in SENSOR_GROUPS:
        n = len(getattr(base.sensors, f"{g}_std"))
        exact.update({f"{g}_std": [0.0] * n, f"{g}_bias_std": [0.0] * n})
    cases = {"all sampled, none noisy": {}}
    for g in SENSOR_GROUPS:
        cases[f"{g} noisy"] = {k: list(getattr(base.sensors, k)) for k in (f"{g}_std", f"{g}_bias_std")}
    cases["all noisy (typical)"] = {k: list(getattr(base.sensors, k)) for k in exact}
    lines = ["| sensors | " + " | ".join(f"seed {s}" for s in seeds) + " |", "|---" * (len(seeds) + 1) + "|"]
    for name, change in cases.items():
        cells = []
        for seed in seeds:
            sc = base.updated({"scenario": {"seed": seed}, "sensors": dict(exact, **change, enabled=True)})
            ds, m = simulation.simulate_with_metrics(sc, record_every=100)
            cells.append(f"{m['tracking']['E_max_after_100s']:.2f} m" if m["completed"]
                         else f"{ds.attrs['event']} at {m['t_end']:.0f} s")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="environment_study", help="folder of the campaigns and the summary")
    parser.add_argument("--workers", type=int, default=None, help="threads (default: cores)")
    args = parser.parse_args(argv)
    from auvsim import files  # noqa: PLC0415

    out = files.check_folder(args.out)
    data = run_all(out, args.workers)
    text = tables(data) + ("\n### One sensor group noisy at a time (paper_remedied; completed: largest E after "
                           "100 s)\n\n") + sensor_groups()
    files.write_text_atomic(out / "environment_study.md", text)
    with files.atomic_path(out / "environment_study.png") as tmp:
        figure(data, tmp)
    print(f"wrote {out / 'environment_study.md'} and {out / 'environment_study.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
