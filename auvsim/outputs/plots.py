"""Figures of one run: paths against the reference, errors, velocities, inputs."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .. import interrupts  # noqa: E402
from ..core import results  # noqa: E402
from ..signals import environment  # noqa: E402

__all__ = ["write_figures"]

DPI = 130
#: Beyond this many corners they are not marked one by one (a reference of thousands of
#: waypoints would spend minutes and gigabytes on labels); the figure says so instead.
MAX_CORNER_MARKS = 30
#: The AUV path is drawn first and the reference on top of it, dashed, so that both show.
PATH_STYLE = dict(color="tab:blue", lw=1.8, alpha=0.75, label="AUV", zorder=2)
REFERENCE_STYLE = dict(color="black", lw=0.9, ls=(0, (4, 3)), label="reference (drawn on top)", zorder=3)


def plain(text):
    """User text (a scenario name) shown literally: ``$`` would start matplotlib's mathtext."""
    return str(text).replace("$", r"\$")


def _title(ds, what):
    event = results.event_of(ds)
    status = "completed" if event is None else f"ended by {event['name']} at t = {event['time']:.2f} s"
    return f"{what}: {plain(ds.attrs['scenario'])} ({ds.attrs['variant']})\n{status}"


def corners_to_mark(scenario):
    """The corners that figures label, and a note when there are too many to label."""
    corners = scenario.trajectory.corners
    if len(corners) > MAX_CORNER_MARKS:
        return (), f"{len(corners)} corners, not marked"
    return corners, ""


def _mark_corners(ax, corners, t_end):
    for label, t in corners:
        if t <= t_end:
            ax.axvline(t, color="0.75", lw=0.8, zorder=0)
            # above the plotting area, where no legend or curve can hide it
            ax.text(t, 1.0, plain(label), transform=ax.get_xaxis_transform(), va="bottom", ha="center",
                    fontsize=7, color="0.35", clip_on=False)


def _span_limits(values, min_span):
    """Axis limits around finite ``values`` spanning at least ``min_span``.

    Keeps a level path from being drawn on a 1e-4 m scale.
    """
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    half = max(hi - lo, min_span) / 2 * 1.05
    mid = (lo + hi) / 2
    return mid - half, mid + half


def _run_end(ds, scenario):
    """The last recorded time of the run: the end of the horizon, or where an event ended it."""
    t = ds["time"].values
    return float(t[-1]) if len(t) else scenario.integrator.t_final


def _reference_curve(scenario, ds):
    """The reference over the span the run covered (a run that ended after 0.8 s is framed on its own
    path, not drowned in the whole 1600 s reference): the check grid and the corners, so that a polyline
    keeps its corners."""
    end = _run_end(ds, scenario)
    t = np.unique(scenario.trajectory.check_grid(scenario.integrator.t_start, scenario.integrator.t_final))
    if end < scenario.integrator.t_final:
        t = np.unique(np.r_[np.linspace(scenario.integrator.t_start, end, 400), t[t <= end], end])
    return scenario.trajectory.position(t)


def _reference_style(ds, scenario):
    end = _run_end(ds, scenario)
    if end < scenario.integrator.t_final:
        return {**REFERENCE_STYLE, "label": f"reference to the run's end (t = {end:.3g} s; drawn on top)"}
    return REFERENCE_STYLE


def _corners_run(scenario, ds):
    """The corners to label that the run reached, and the note of :func:`corners_to_mark`."""
    corners, note = corners_to_mark(scenario)
    end = _run_end(ds, scenario)
    return tuple((label, t) for label, t in corners if t <= end), note


def _clip_diverged(values, ref_values):
    """Hide samples far outside the reference's extent (a diverged run) so the
    reference stays readable; return the clipped copy and whether anything was hidden."""
    lo, hi = np.nanmin(ref_values), np.nanmax(ref_values)
    margin = max(hi - lo, 10.0)
    out = np.where((values < lo - margin) | (values > hi + margin), np.nan, values)
    return out, bool(np.any(np.isnan(out) & np.isfinite(values)))


XY = ((1, 0), ("y (east) [m]", "x (north) [m]"))


def projection(ax, scenario, ref, path, axes, labels, ds=None, start=True, legend=True):
    """Reference and vehicle path projected on the coordinates ``axes`` (indices
    into x, y, z), with the start (``start``: marked and in the legend) and the corners (that the run
    reached, given ``ds``) labelled; ``legend=False`` for a second view of the same curves."""
    i, j = axes
    ax.plot(path[:, i], path[:, j], **PATH_STYLE)
    ax.plot(ref[:, i], ref[:, j], **(REFERENCE_STYLE if ds is None else _reference_style(ds, scenario)))
    if start:
        ax.plot(path[0, i], path[0, j], "ko", ms=4, label="start", zorder=4)
    corners, note = corners_to_mark(scenario) if ds is None else _corners_run(scenario, ds)
    # corners that fall on one point of this projection share one label ("b/c")
    at = {}
    for label, t in corners:
        pc = scenario.trajectory.position([t])[0]
        at.setdefault((round(pc[i], 1), round(pc[j], 1)), []).append(plain(label))
    for (pi, pj), labels_here in at.items():
        ax.annotate("/".join(labels_here), (pi, pj), fontsize=8, color="0.2", xytext=(5, 5),
                    textcoords="offset points", zorder=5,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.7))
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), title=note or None, title_fontsize=7)


def path_figures(ds, scenario):
    """3-D path, XY and XZ projections against the reference."""
    ref = _reference_curve(scenario, ds)
    (x, cx), (y, cy), (z, cz) = (_clip_diverged(ds[n].values, ref[:, i]) for i, n in enumerate("xyz"))
    clipped = cx or cy or cz
    figs = {}

    fig = plt.figure(figsize=(9, 7))
    ax = fig.add_subplot(projection="3d")
    ax.plot(x, y, z, **PATH_STYLE)
    ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], **_reference_style(ds, scenario))
    ax.scatter([x[0]], [y[0]], [z[0]], color="k", s=12, label="start")
    corners, corner_note = _corners_run(scenario, ds)
    for label, t in corners:
        pc = scenario.trajectory.position([t])[0]
        ax.text(pc[0], pc[1], pc[2], f" {plain(label)}", fontsize=8, color="0.15", zorder=5)
    ax.set_xlabel("x (north) [m]")
    ax.set_ylabel("y (east) [m]")
    ax.set_zlabel("z (depth) [m]")
    horizontal = max(np.ptp(np.r_[x[np.isfinite(x)], ref[:, 0]]), np.ptp(np.r_[y[np.isfinite(y)], ref[:, 1]]))
    ax.set_zlim(*_span_limits(np.r_[z, ref[:, 2]], max(2.0, 0.1 * horizontal))[::-1])  # depth down
    ax.legend(loc="upper left", title=corner_note or None, title_fontsize=7, fontsize=8)
    note = "; samples far outside the reference not drawn" if clipped else ""
    ax.set_title(_title(ds, "3-D path") + note, fontsize=9)
    figs["path_3d"] = fig

    for name, (i, j), labels in (("path_xy", *XY),
                                 ("path_xz", (0, 2), ("x (north) [m]", "z (depth) [m]"))):
        fig, ax = plt.subplots(figsize=(8.5, 6), layout="constrained")
        projection(ax, scenario, ref, np.column_stack([x, y, z]), (i, j), labels, ds)
        if name == "path_xz":
            ax.set_ylim(*_span_limits(np.r_[z, ref[:, 2]], 2.0)[::-1])  # depth down
        else:
            ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(_title(ds, "XY projection" if name == "path_xy" else "XZ projection") + note, fontsize=9)
        figs[name] = fig
    return figs


def series(ds, scenario, panels, title):
    """One figure of stacked time-series panels, sharing the time axis.

    ``panels``: [(ylabel, [(variable, label, scale, style)], limit)], with
    ``limit`` a symmetric bound drawn dotted (None or inf: none), or
    [(ylabel, text)] for a panel that only states ``text``.  Corners of the
    reference are marked above every panel; legends sit to the right of the
    panels, where they hide nothing.
    """
    t = ds["time"].values
    corners, note = corners_to_mark(scenario)
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.4 * len(panels) + 0.8), sharex=True, squeeze=False,
                             layout="constrained")
    for ax, panel in zip(axes[:, 0], panels):
        if isinstance(panel[1], str):
            ax.text(0.5, 0.5, panel[1], transform=ax.transAxes, ha="center", va="center", fontsize=9, color="0.3")
            ax.set_yticks([])
            ax.set_ylabel(panel[0])
            _mark_corners(ax, corners, t[-1])
            continue
        ylabel, curves, limit = panel
        for var, label, scale, style in curves:
            ax.plot(t, ds[var].values * scale, style, lw=1, label=label)
        if limit is not None and math.isfinite(limit):
            for sign in (1, -1):
                ax.axhline(sign * limit, color="tab:red", lw=0.8, ls=":", label="limit" if sign > 0 else None)
        ax.set_ylabel(ylabel)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        _mark_corners(ax, corners, t[-1])
    axes[-1, 0].set_xlabel("time [s]" + (f" ({note})" if note else ""))
    fig.suptitle(title, fontsize=9)
    return fig


def input_panels(scenario):
    """Commanded and applied inputs with their limits (Assumption 1)."""
    return [(f"tau_{a} [{unit}]", [(f"tau_{a}_cmd", "commanded", 1.0, "-"), (f"tau_{a}", "applied", 1.0, "--")], limit)
            for (a, unit), limit in zip((("u", "N"), ("q", "N m"), ("r", "N m")), scenario.limits.tau_max)]


def decoupling_panels(scenario):
    """det(I - G) over time, or no panel when the law has no implicit loop (det = 1: the title says so; a
    quarter of the figure held one sentence)."""
    if scenario.law_options["derivatives"] == "filtered":
        return []
    return [("det(I - G)", [("decoupling_det", "det(I - G)", 1.0, "-")], None)]


def _regulation_title(ds, scenario):
    if scenario.law_options["derivatives"] == "filtered":
        return _title(ds, "Velocity errors and regulator outputs (det(I - G) = 1: filtered derivatives, no "
                          "implicit loop, docs/law.md §5)")
    return _title(ds, "Velocity errors, regulator outputs, det(I - G)")


def time_figures(ds, scenario):
    deg = 180.0 / math.pi
    return {
        "errors": series(ds, scenario, [
            ("E [m]", [("E", "E", 1.0, "-")], None),
            ("position error [m]", [("e_x", "e_x", 1.0, "-"), ("e_y", "e_y", 1.0, "-"), ("e_z", "e_z", 1.0, "-")], None),
            ("attitude error [deg]", [("e_theta", "e_theta", deg, "-"), ("e_psi", "e_psi (wrapped)", deg, "-")], None),
        ], _title(ds, "Position and attitude errors")),
        "velocities": series(ds, scenario, [
            ("linear [m/s]", [("u", "u", 1.0, "-"), ("v", "v", 1.0, "-"), ("w", "w", 1.0, "-")], None),
            # q and r apart: the yaw rate of the corners hid the pitch rate in one panel
            ("pitch rate q [rad/s]", [("q", "q", 1.0, "-")], None),
            ("yaw rate r [rad/s]", [("r", "r", 1.0, "-")], None),
        ], _title(ds, "Velocities")),
        "inputs": series(ds, scenario, input_panels(scenario), _title(ds, "Control inputs (limits dotted)")),
        "regulation": series(ds, scenario, [
            (f"e_{a}, S_{a} [{u}]", [(f"e_{a}", f"e_{a}", 1.0, "-"), (f"S_{a}", f"S_{a}", 1.0, "--")], None)
            for a, u in (("u", "m/s"), ("q", "rad/s"), ("r", "rad/s"))
        ] + decoupling_panels(scenario), _regulation_title(ds, scenario)),
    }


def plant_figures(ds, scenario):
    """The figures the scenario's plant adds (:meth:`auvsim.plants.base.PlantType.figures`: the REMUS 100's
    actuators and roll), drawn as :func:`series` panels with the y limits the plant asks for."""
    figures = {}
    for name, (title, panels, limits) in scenario.plant_type.figures(ds, scenario).items():
        fig = series(ds, scenario, panels, _title(ds, title))
        for ax, ylim in zip(fig.axes, limits):
            if ylim is not None:
                ax.set_ylim(*ylim)
        figures[name] = fig
    return figures


#: The navigation figure's panels: (label, [state entries], scale, units); errors of what the filter
#: estimates (estimate - truth) with the filter's own 3-sigma band (docs/navigation.md §5.6).
NAVIGATION_PANELS = (("horizontal position", ("x", "y"), 1.0, "m"), ("depth", ("z",), 1.0, "m"),
                     ("pitch", ("theta",), 180.0 / math.pi, "deg"), ("heading", ("psi",), 180.0 / math.pi, "deg"),
                     ("surge", ("u",), 1.0, "m/s"), ("sway, heave", ("v", "w"), 1.0, "m/s"))
#: The estimated water current against the true one: (estimate, truth).
NAVIGATION_CURRENT = (("c_n", "current_n"), ("c_e", "current_e"))


def navigation_error(ds, entry):
    """estimate - truth of a navigation state entry (heading wrapped to [-pi, pi)) and its 3 sigma."""
    error = ds[f"nav_{entry}"].values - ds[entry].values
    if entry == "psi":
        error = np.mod(error + math.pi, 2.0 * math.pi) - math.pi
    return error, 3.0 * np.sqrt(ds[f"nav_var_{entry}"].values)


def navigation_instants(ds, scenario):
    """The records of ``ds`` at the navigation filter's instants, and the filter's period in steps: its band
    holds there; between them the loop holds the last estimate."""
    every = float(scenario.run_inputs.setting("navigation_every"))
    steps = np.rint((ds["time"].values - scenario.integrator.t_start) / scenario.integrator.h)
    return ds.isel(time=np.flatnonzero(np.mod(steps, every) == 0)), every


def navigation_figures(ds, scenario):
    """The navigation filter's errors against its own 3-sigma bands, and its current against the truth
    ({} for a run without the filter), at the recorded filter instants.  Each panel's legend gives the
    fraction of those inside the band.  Between instants the controller reads the last estimate: the
    run's ``navigation.error_peak`` metrics include that staleness, this figure does not."""
    if "nav_x" not in ds:
        return {}
    ds, every = navigation_instants(ds, scenario)
    t = ds["time"].values
    corners, note = corners_to_mark(scenario)
    panels = len(NAVIGATION_PANELS) + 1
    fig, axes = plt.subplots(panels, 1, figsize=(10, 1.9 * panels + 0.8), sharex=True, layout="constrained")
    colors = ("tab:blue", "tab:orange")
    for ax, (label, entries, scale, units) in zip(axes, NAVIGATION_PANELS):
        for entry, color in zip(entries, colors):
            error, band = navigation_error(ds, entry)
            inside = np.mean(np.abs(error) <= band)
            ax.fill_between(t, -band * scale, band * scale, color=color, alpha=0.15, lw=0)
            ax.plot(t, error * scale, color=color, lw=0.8, label=f"{entry}: {100 * inside:.1f} % within 3σ")
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_ylabel(f"{label}\nerror [{units}]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        _mark_corners(ax, corners, t[-1])
    # where a sensor was lost ([sensors] <group>_outages): hatched, on every panel
    for group, label in environment.OUTAGE_GROUPS.items():
        for start, stop in getattr(scenario.sensors, f"{group}_outages"):
            start, stop = max(start, t[0]), min(stop, t[-1])
            if start >= stop:  # outside the run
                continue
            for ax in axes:
                ax.axvspan(start, stop, color="0.85", hatch="//" if group == "position" else None, lw=0, zorder=0)
            axes[0].text((start + stop) / 2, 0.02, label, transform=axes[0].get_xaxis_transform(), ha="center",
                         fontsize=7, color="0.3")
    ax = axes[-1]
    for (entry, truth), color in zip(NAVIGATION_CURRENT, colors):
        band = 3.0 * np.sqrt(ds[f"nav_var_{entry}"].values)
        estimate = ds[f"nav_{entry}"].values
        ax.fill_between(t, estimate - band, estimate + band, color=color, alpha=0.15, lw=0)
        ax.plot(t, estimate, color=color, lw=0.9, label=f"{entry} estimate ± 3σ")
        ax.plot(t, ds[truth].values, color=color, lw=0.9, ls="--", label=f"{truth} (truth)")
    ax.set_ylabel("water current\n[m/s]", fontsize=8)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    _mark_corners(ax, corners, t[-1])
    axes[-1].set_xlabel("time [s]" + (f" ({note})" if note else ""))
    fig.suptitle(_title(ds, f"Navigation ({scenario.navigation.filter} filter): estimate - truth at the filter's "
                            f"instants (every {every * scenario.integrator.h:g} s), shaded: its 3σ"), fontsize=9)
    return {"navigation": fig}


def write_figures(ds, scenario, outdir):
    """Write every figure as PNG; return the paths.

    ``outdir`` is a folder, or a callable mapping a file name to the path to
    write (``auvsim.files.StagedOutputs.path``).

    The figures: ``path_3d``, ``path_xy``, ``path_xz`` (the path against the reference), ``errors``,
    ``velocities``, ``inputs``, ``regulation`` (time series), the plant's own (the REMUS 100's actuators and
    roll) and, where the navigation filter is on, ``navigation``; each is written as ``<name>.png``.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`auvsim.simulate`, :func:`auvsim.core.results.load_result`).
    scenario : Scenario
        The scenario the result was run with (:func:`auvsim.core.results.scenario_of`): its reference,
        corners, limits and plant.
    outdir : str or Path or callable
        The folder to write into (made if it does not exist), or a function of a file name that returns the
        path to write it to.

    Returns
    -------
    list
        The paths written, in the order above.

    Raises
    ------
    auvsim.interrupts.Interrupted
        When a stop is requested (Ctrl-C) between two figures; the figures already written stay.
    """
    if callable(outdir):
        path_for = outdir
    else:
        folder = Path(outdir)
        folder.mkdir(parents=True, exist_ok=True)
        path_for = folder.joinpath
    paths = []
    figures = {**path_figures(ds, scenario), **time_figures(ds, scenario), **plant_figures(ds, scenario),
               **navigation_figures(ds, scenario)}
    try:
        for name, fig in figures.items():
            interrupts.check()  # a stop request ends the figures here
            path = path_for(f"{name}.png")
            fig.savefig(path, dpi=DPI)
            paths.append(path)
    finally:
        for fig in figures.values():
            plt.close(fig)
    return paths
