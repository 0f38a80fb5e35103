"""Figures 3-17 of the paper, from auvsim runs (for ``auvsim reproduce``)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import plots  # noqa: E402

DEG = 180.0 / math.pi


def _save(fig, path_for, name):
    path = path_for(f"{name}.png")
    if fig.get_layout_engine() is None:
        fig.tight_layout()
    fig.savefig(path, dpi=plots.DPI)
    plt.close(fig)
    return path


def _xy(ax, sc, ds, title, window=None, legend=True):
    """The XY projection; with ``window`` ((centre y, centre x), half-width) a magnified square, whose
    legend names the start only if the start is in it."""
    ref = sc.trajectory.position(np.linspace(sc.integrator.t_start, sc.integrator.t_final, 8001))
    path = np.column_stack([ds[n].values for n in "xyz"])
    start = window is None or max(abs(path[0, 1] - window[0][0]), abs(path[0, 0] - window[0][1])) <= window[1]
    plots.projection(ax, sc, ref, path, *plots.XY, start=start, legend=legend)
    if window is not None:
        (cy, cx), half = window
        ax.set_xlim(cy - half, cy + half)
        ax.set_ylim(cx - half, cx + half)
    ax.set_aspect("equal", adjustable="box" if window else "datalim")
    ax.set_title(title, fontsize=9)


#: The span around corner b that Figs. 13-15 magnify [s]: its peaks last a few seconds of 1600.
CORNER_ZOOM_S = (-3.0, 17.0)


def _error_and_regulated(ds, sc, axis, unit, title, corner="b"):
    """e and S of one axis over the whole run, and below, the same around ``corner`` (the whole-run axis
    squeezes the corner peaks the figure is meant to show into lines)."""
    t = ds["time"].values
    fig, (whole, zoom) = plt.subplots(2, 1, figsize=(10, 5.6), layout="constrained")
    corners = dict(sc.trajectory.corners)
    tc = next((t_c for label, t_c in corners.items() if label.split()[0] == corner), None)
    for ax in (whole, zoom):
        ax.plot(t, ds[f"e_{axis}"].values, "-", lw=1, label=f"error e_{axis}")
        ax.plot(t, ds[f"S_{axis}"].values, "--", lw=1, label=f"regulated output S_{axis}")
        ax.set_ylabel(f"e_{axis}, S_{axis} [{unit}]")
        ax.grid(alpha=0.3)
    whole.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    whole.set_xlabel("time [s]")
    if tc is None or not t[0] <= tc <= t[-1]:
        zoom.set_visible(False)
    else:
        whole.axvspan(tc + CORNER_ZOOM_S[0], tc + CORNER_ZOOM_S[1], color="0.85", zorder=0)
        zoom.set_xlim(tc + CORNER_ZOOM_S[0], tc + CORNER_ZOOM_S[1])
        inside = (t >= tc + CORNER_ZOOM_S[0]) & (t <= tc + CORNER_ZOOM_S[1])
        values = np.r_[ds[f"e_{axis}"].values[inside], ds[f"S_{axis}"].values[inside]]
        if values.size and np.ptp(values) > 0:
            pad = 0.08 * np.ptp(values)
            zoom.set_ylim(values.min() - pad, values.max() + pad)
        zoom.axvline(tc, color="0.6", lw=0.8)
        zoom.set_xlabel(f"time [s] (corner {corner} at t = {tc:g} s, magnified: the grey span above)")
    fig.suptitle(title, fontsize=9)
    return fig


def write_all(runs, default, appendix, outdir):
    """Write fig03..fig17; return the paths.

    ``outdir`` is a folder, or a callable mapping a file name to the path to
    write (``auvsim.files.StagedOutputs.path``).
    """
    path_for = outdir if callable(outdir) else Path(outdir).joinpath
    sc, ds = runs[default]
    paths = []
    figs = plots.path_figures(ds, sc)
    for name, number in (("path_3d", 3), ("path_xz", 7)):
        figs[name].axes[0].set_title(f"Fig. {number}: " + figs[name].axes[0].get_title(), fontsize=9)
        paths.append(_save(figs[name], path_for, f"fig{number:02d}_{name}"))
    plt.close(figs["path_xy"])

    fig, ax = plt.subplots(figsize=(7, 7), layout="constrained")
    _xy(ax, sc, ds, "Fig. 4: XY projection (paper scenario)")
    paths.append(_save(fig, path_for, "fig04_path_xy"))
    for number, label in ((5, "c"), (6, "d")):
        tc = dict(sc.trajectory.corners)[label]
        p = sc.trajectory.position([tc])[0]
        fig, ax = plt.subplots(figsize=(6, 6), layout="constrained")
        _xy(ax, sc, ds, f"Fig. {number}: corner {label} magnified (window 20 m x 20 m)", window=((p[1], p[0]), 10.0))
        paths.append(_save(fig, path_for, f"fig{number:02d}_corner_{label}"))

    specs = [
        (8, "overall_and_attitude_errors", [("E [m]", [("E", "E", 1, "-")], None),
                                            ("attitude error [deg]", [("e_theta", "e_theta", DEG, "-"),
                                                                      ("e_psi", "e_psi (wrapped)", DEG, "-")], None)],
         "Fig. 8: overall position error E and attitude errors"),
        (9, "position_errors", [("position error [m]", [("e_x", "e_x", 1, "-"), ("e_y", "e_y", 1, "-"),
                                                        ("e_z", "e_z", 1, "-")], None)],
         "Fig. 9: position errors (body frame)"),
        (10, "linear_velocities", [("u [m/s]", [("u", "u", 1, "-")], None),
                                   ("v, w [m/s]", [("v", "v", 1, "-"), ("w", "w", 1, "-")], None)],
         "Fig. 10: linear velocities"),
        (11, "angular_velocities", [("q, r [rad/s]", [("q", "q", 1, "-"), ("r", "r", 1, "-")], None)],
         "Fig. 11: angular velocities"),
        (12, "control_inputs", plots.input_panels(sc), "Fig. 12: control inputs (limits dotted)"),
    ]
    for number, name, panels, title in specs:
        paths.append(_save(plots.series(ds, sc, panels, title), path_for, f"fig{number:02d}_{name}"))
    for number, (axis, unit, what) in zip((13, 14, 15), (("u", "m/s", "surge velocity"), ("q", "rad/s", "pitch rate"),
                                                         ("r", "rad/s", "yaw rate"))):
        paths.append(_save(_error_and_regulated(ds, sc, axis, unit, f"Fig. {number}: {what} error and its regulated "
                                                "output"), path_for, f"fig{number:02d}_{axis}_error_and_regulated"))

    xsc, xds = runs[appendix]
    fig, axes = plt.subplots(1, 2, figsize=(12, 6), layout="constrained")
    _xy(axes[0], xsc, xds, "Fig. 16: Xu-type law (Eq. 47), corner b at 89 deg, c and d at 90 deg")
    ref = xsc.trajectory.position(np.linspace(0, 1600, 4001))
    pad = 30.0
    axes[0].set_xlim(ref[:, 1].min() - pad, ref[:, 1].max() + pad)
    axes[0].set_ylim(ref[:, 0].min() - pad, ref[:, 0].max() + pad)
    tc = dict(xsc.trajectory.corners)["b (89 deg)"]
    p = xsc.trajectory.position([tc])[0]
    # corner b alone, 40 m across (b and c are 150 m apart: "b and c magnified" spanned 180 m)
    _xy(axes[1], xsc, xds, "corner b (89 deg) magnified (window 40 m x 40 m)", window=((p[1], p[0]), 20.0),
        legend=False)
    paths.append(_save(fig, path_for, "fig16_xu_path"))
    fig = plots.series(xds, xsc, plots.input_panels(xsc), "Fig. 17: Xu-type law, control inputs")
    for ax, lim in zip(fig.axes, xsc.limits.tau_max):
        if math.isfinite(lim):
            ax.set_ylim(-3 * lim, 3 * lim)
    paths.append(_save(fig, path_for, "fig17_xu_inputs"))
    return paths
