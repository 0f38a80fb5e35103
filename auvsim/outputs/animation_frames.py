"""The frames of ``auvsim animate``: the vehicle's body, and the figure that draws each frame.

:class:`FrameDrawer` lays a frame out (:mod:`.animate` describes what it
shows), renders the static part once and then, per frame, only the artists
that move (matplotlib's blitting on the Agg canvas).  The vehicle is a
torpedo (:func:`torpedo`) rotated by the run's attitude (:func:`rotation`,
roll zero as in the paper's model: docs/model.md §2) and shaded by a fixed
light, in :data:`BODY_COLOR`, which nothing else in a frame uses.

This module imports matplotlib; :mod:`.animate` imports it when an animation
is drawn, not when the command line is set up.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ..core import results
from .decimation import stride_indices
from .plots import PATH_STYLE, REFERENCE_STYLE, corners_to_mark, plain  # plots selects the Agg backend

#: Camera elevation and azimuth of both 3-D views [deg].
VIEW = (25.0, -60.0)
#: Seconds of E shown before the current time (at most: the whole run if it is shorter).
STRIP_S = 50.0
#: Frame size: inches and dots per inch (960 x 540 pixels).
FIGSIZE = (9.6, 5.4)
DPI = 100
#: Drawn body length as a fraction of the largest extent of the path (overview) ...
OVERVIEW_BODY_FRACTION = 0.06
#: ... and of the follow view's cube edge.
ZOOM_BODY_FRACTION = 0.3
#: At most this many samples of the whole path are drawn in the overview.
MAX_OVERVIEW_POINTS = 3000
#: The vehicle's colour; nothing else in a frame uses it (the tests look for it).
BODY_COLOR = (1.0, 0.5, 0.05)
ERROR_COLOR = "tab:red"


# ----------------------------------------------------------------------------------------------------
# geometry


def rotation(theta, psi):
    """Body-to-earth rotation R = Rz(psi) Ry(theta) (roll zero; docs/model.md §2), NumPy."""
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([[cp * ct, -sp, cp * st],
                     [sp * ct, cp, sp * st],
                     [-st, 0.0, ct]])


def torpedo(length=1.0, n_around=14):
    """A torpedo in body axes (x forward, y starboard, z down), nose at +length/2.

    Returns
    -------
    polygons : list of (k, 3) arrays
        Quadrilaterals of the hull (a body of revolution: elliptic nose,
        cylinder, tapered tail) and the four triangles of the cruciform tail fins.
    """
    radius = length / 12.0
    s = np.array([-0.5, -0.42, -0.3, -0.1, 0.2, 0.32, 0.4, 0.45, 0.48, 0.5]) * length
    nose = 0.32 * length
    r = np.where(s > nose, radius * np.sqrt(np.clip(1 - ((s - nose) / (0.5 * length - nose)) ** 2, 0, 1)),
                 np.where(s < -0.3 * length, radius * (0.35 + 0.65 * (s + 0.5 * length) / (0.2 * length)), radius))
    a = np.linspace(0, 2 * np.pi, n_around + 1)
    ring = [np.column_stack([np.full_like(a, si), ri * np.cos(a), ri * np.sin(a)]) for si, ri in zip(s, r)]
    polys = []
    for i in range(len(s) - 1):
        for j in range(n_around):
            polys.append(np.array([ring[i][j], ring[i][j + 1], ring[i + 1][j + 1], ring[i + 1][j]]))
    tail = -0.5 * length
    for dy, dz in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        base = np.array([0.0, dy, dz])
        polys.append(np.array([[tail, 0, 0] + 0.3 * radius * base, [tail, 0, 0] + 2.4 * radius * base,
                               [tail + 0.16 * length, 0, 0] + 0.9 * radius * base]))
    return polys


def _normals(polys):
    out = []
    for p in polys:
        n = np.cross(p[1] - p[0], p[2] - p[0])
        if np.linalg.norm(n) < 1e-12 and len(p) > 3:
            n = np.cross(p[2] - p[0], p[3] - p[0])
        out.append(n / (np.linalg.norm(n) or 1.0))
    return np.array(out)


class Body:
    """The vehicle's polygons placed at a position and attitude, shaded by a fixed light."""

    LIGHT = np.array([0.3, -0.4, -0.87]) / np.linalg.norm([0.3, -0.4, -0.87])  # from above (z down)

    def __init__(self, length):
        self.polys = torpedo(length)
        self.normals = _normals(self.polys)

    def placed(self, p, theta, psi):
        """Polygons and face colours (RGBA) of the body at ``p`` with pitch ``theta``, yaw ``psi``."""
        R = rotation(theta, psi)
        verts = [pts @ R.T + p for pts in self.polys]
        lit = np.abs(self.normals @ R.T @ self.LIGHT)  # two-sided
        shade = 0.45 + 0.55 * lit
        colors = np.column_stack([np.outer(shade, BODY_COLOR), np.ones(len(shade))])
        return verts, np.clip(colors, 0, 1)


# ----------------------------------------------------------------------------------------------------
# the frames


def _cube(ax, center, half):
    """Show the cube of half-width ``half`` around ``center`` in the 3-D axes ``ax``, depth down."""
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] + half, center[2] - half)  # depth down


def _inside(points, center, half):
    """``points`` with the rows outside the cube set to NaN (3-D axes do not clip)."""
    out = points.copy()
    out[np.any(np.abs(points - center) > half, axis=1)] = np.nan
    return out


class FrameDrawer:
    """The figure of an animation: a static background drawn once, the moving artists drawn on it per frame.

    Every axis of the figure is fixed (the follow view is in metres from the
    vehicle, the E strip in seconds from now), so the axes, grids, ticks and
    labels are rendered once and each frame only restores that background and
    draws the path, the reference over it, the body, the error line and the clock
    (matplotlib's blitting).

    Parameters
    ----------
    ds : xarray.Dataset
        The run (a result of :func:`auvsim.simulate`).
    scenario : Scenario or None
        Its scenario: the corners are labelled (none without it).
    zoom : float
        Half-width of the follow view's cube [m].
    """

    def __init__(self, ds, scenario, zoom):
        self.ds, self.scenario, self.zoom = ds, scenario, zoom
        t = ds["time"].values
        self.t = t
        self.p = np.column_stack([ds[n].values for n in "xyz"])
        self.pd = np.column_stack([ds[n].values for n in ("x_d", "y_d", "z_d")])
        self.att = np.column_stack([ds["theta"].values, ds["psi"].values])
        self.E = ds["E"].values
        corners = corners_to_mark(scenario)[0] if scenario is not None else ()
        self.corners = [(label, tc) for label, tc in corners if t[0] <= tc <= t[-1]]
        self.t_end = float(t[-1])
        lo, hi, span = self._overview_box()
        self.overview_length = OVERVIEW_BODY_FRACTION * span
        self.zoom_length = ZOOM_BODY_FRACTION * 2 * zoom
        keep = np.clip(np.searchsorted(t, [tc for _, tc in self.corners]), 0, len(t) - 1)
        self.idx = stride_indices(len(t), MAX_OVERVIEW_POINTS, keep=keep)[0]
        self.strip_s = min(STRIP_S, self.t_end - float(t[0]))
        self.clock_format = ".2f" if self.t_end - float(t[0]) < 10 else ".1f"
        E = self.E[np.isfinite(self.E)]
        self.E_top = max(0.1, 1.1 * float(E.max())) if E.size else 1.0

        fig = self.fig = plt.figure(figsize=FIGSIZE, dpi=DPI)
        self.ax = fig.add_axes((0.0, 0.06, 0.52, 0.82), projection="3d")
        self.az = fig.add_axes((0.53, 0.27, 0.46, 0.64), projection="3d")
        self.ae = fig.add_axes((0.6, 0.08, 0.37, 0.15))
        self.dynamic = []  # (axes or figure, artist), drawn in this order every frame
        self._lay_out_overview(lo, hi)
        self._lay_out_follow_view()
        self._lay_out_error_strip()
        self._lay_out_legend_and_clock()
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)
        self.size = fig.canvas.get_width_height()

    def _overview_box(self):
        """(lo, hi, span) of the overview: the reference and the path, and ``p_shown``, the path drawn.

        The samples of a diverged run that lie far outside the reference's
        extent are not drawn (they would shrink the rest to a point).
        """
        finite = np.all(np.isfinite(self.pd), axis=1)
        lo, hi = self.pd[finite].min(axis=0), self.pd[finite].max(axis=0)
        margin = max(float(np.max(hi - lo)), 20.0)
        inside = np.all((self.p >= lo - margin) & (self.p <= hi + margin), axis=1)
        self.p_shown = np.where(inside[:, None], self.p, np.nan)
        if inside.any():
            lo, hi = np.minimum(lo, self.p[inside].min(axis=0)), np.maximum(hi, self.p[inside].max(axis=0))
        span = max(float(np.max(hi - lo)), 2 * self.zoom)
        mid = (lo + hi) / 2
        half = np.maximum((hi - lo) / 2, 0.075 * span) + 0.05 * span  # a level path keeps a visible depth range
        return mid - half, mid + half, span

    def _moving(self, owner, artist):
        """Register ``artist`` (of the axes or figure ``owner``) as drawn anew in every frame."""
        artist.set_animated(True)
        self.dynamic.append((owner, artist))
        return artist

    def _lay_out_overview(self, lo, hi):
        """The left view: the whole path, the reference on top, the body, the corners labelled."""
        ax, t = self.ax, self.t
        (self.path_line,) = ax.plot([], [], [], **{**PATH_STYLE, "label": "AUV path"})
        self._moving(ax, self.path_line)
        self._moving(ax, ax.plot(*self.pd[self.idx].T, **REFERENCE_STYLE)[0])  # on top of the path, as in every figure
        self.poly_o = self._moving(ax, Poly3DCollection([], edgecolor="none"))
        ax.add_collection3d(self.poly_o)
        self.body_o = Body(self.overview_length)
        for label, tc in self.corners:
            pc = [np.interp(tc, t, self.pd[:, k]) for k in range(3)]
            ax.text(*pc, f" {plain(label)}", fontsize=8, color="0.15")
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(hi[2], lo[2])  # depth down
        ax.set_box_aspect(tuple(hi - lo))
        ax.set_xlabel("x north [m]", fontsize=8, labelpad=-2)
        ax.set_ylabel("y east [m]", fontsize=8, labelpad=-2)
        ax.set_zlabel("z depth [m]", fontsize=8, labelpad=-2)
        ax.tick_params(labelsize=7, pad=0)
        ax.view_init(elev=VIEW[0], azim=VIEW[1])
        ax.set_title(f"whole path (vehicle drawn {self.overview_length:.0f} m long)", fontsize=9, y=0.97)

    def _lay_out_follow_view(self):
        """The right view: a cube of ``2 * zoom`` metres that follows the vehicle, in metres from it."""
        az = self.az
        (self.path_local,) = az.plot([], [], [], **{**PATH_STYLE, "lw": 2.2})
        self._moving(az, self.path_local)
        self.ref_local = self._moving(az, az.plot([], [], [], **{**REFERENCE_STYLE, "lw": 1.3})[0])
        self.poly_z = self._moving(az, Poly3DCollection([], edgecolor="none"))
        az.add_collection3d(self.poly_z)
        self.body_z = Body(self.zoom_length)
        self.err_line = self._moving(az, az.plot([], [], [], color=ERROR_COLOR, lw=2.0)[0])
        self.ref_point = self._moving(az, az.plot([], [], [], "o", color="black", ms=4)[0])
        _cube(az, np.zeros(3), self.zoom)
        az.set_box_aspect((1, 1, 1))
        az.set_xlabel("north of vehicle [m]", fontsize=8, labelpad=-4)
        az.set_ylabel("east of vehicle [m]", fontsize=8, labelpad=-4)
        az.set_zlabel("below vehicle [m]", fontsize=8, labelpad=-4)
        az.tick_params(labelsize=6, pad=-1)
        az.view_init(elev=VIEW[0], azim=VIEW[1])
        self.az_title = self._moving(self.fig, self.fig.text(0.76, 0.93, "", fontsize=9, ha="center", va="bottom"))

    def _lay_out_error_strip(self):
        """Below the follow view: E over the last :data:`STRIP_S` seconds, the corners marked."""
        ae = self.ae
        self.e_line = self._moving(ae, ae.plot([], [], color="tab:blue", lw=1.0)[0])
        self.e_corners = self._moving(ae, ae.plot([], [], color="0.6", lw=0.8)[0])
        self.e_labels = [(tc, self._moving(ae, ae.text(0.0, 1.0, plain(label), transform=ae.get_xaxis_transform(),
                                                       ha="center", va="bottom", fontsize=7, color="0.35")))
                         for label, tc in self.corners]
        ae.axvline(0.0, color=ERROR_COLOR, lw=1.2)
        ae.set_xlim(-self.strip_s, 0.04 * self.strip_s)
        ae.set_ylim(0.0, self.E_top)
        ae.set_xlabel("seconds before now (corners marked)", fontsize=8, labelpad=1)
        ae.set_ylabel("E [m]", fontsize=8)
        ae.tick_params(labelsize=7)
        ae.grid(alpha=0.3)

    def _lay_out_legend_and_clock(self):
        """The legend, the run's name and outcome, and the clock (moving)."""
        fig, ds = self.fig, self.ds
        handles = [Line2D([], [], **{**PATH_STYLE, "label": "AUV path"}),
                   Line2D([], [], **{**REFERENCE_STYLE, "label": "reference"}),
                   Patch(color=BODY_COLOR, label="vehicle with its attitude (not to scale)"),
                   Line2D([], [], color=ERROR_COLOR, lw=2, label="position error to p_d(t)")]
        fig.legend(handles=handles, loc="lower left", fontsize=7, ncol=2, frameon=False, bbox_to_anchor=(0.0, 0.0))
        event = results.event_of(ds)
        status = "completed" if event is None else f"ended early: {event['name']} at t = {event['time']:.2f} s"
        fig.text(0.01, 0.975, f"{plain(ds.attrs.get('scenario', ''))} ({ds.attrs.get('variant', '')}): {status}",
                 fontsize=9, va="top")
        self.clock = self._moving(fig, fig.text(0.01, 0.925, "", fontsize=11, va="top", family="monospace",
                                                weight="bold"))

    def draw(self, tf, speed, corner):
        """The frame at simulated time ``tf`` as an (height, width, 3) uint8 array."""
        t = self.t
        i = int(np.searchsorted(t, tf, side="right"))  # samples up to tf
        p = np.array([np.interp(tf, t, self.p_shown[:, k]) for k in range(3)])
        pv = np.array([np.interp(tf, t, self.p[:, k]) for k in range(3)])
        pd = np.array([np.interp(tf, t, self.pd[:, k]) for k in range(3)])
        theta, psi = (float(np.interp(tf, t, self.att[:, k])) for k in range(2))

        shown = self.idx[self.idx < i]
        path = np.vstack([self.p_shown[shown], p])
        self.path_line.set_data_3d(*path.T)
        if np.all(np.isfinite(p)):
            self.poly_o.set_verts(self.body_o.placed(p, theta, psi)[0])
            self.poly_o.set_facecolor(self.body_o.placed(p, theta, psi)[1])
        else:
            self.poly_o.set_verts([])

        # the follow view (3-D axes do not clip: what is outside the cube is hidden by hand)
        half = self.zoom
        window = max(30.0, 6 * half)  # seconds of path either side that can reach the cube
        a, b = np.searchsorted(t, [tf - window, tf + window])
        self.ref_local.set_data_3d(*_inside(self.pd[a:b] - pv, 0.0, half).T)
        self.path_local.set_data_3d(*_inside(np.vstack([self.p[a:i], pv]) - pv, 0.0, half).T)
        d = pd - pv
        reach = np.max(np.abs(d))
        end = d if reach <= half else d * (half / reach)  # outside the cube: the line goes to its edge
        self.err_line.set_data_3d(*np.vstack([np.zeros(3), end]).T)
        self.ref_point.set_data_3d(*([[c] for c in d] if reach <= half else ([], [], [])))
        verts, colors = self.body_z.placed(np.zeros(3), theta, psi)
        self.poly_z.set_verts(verts)
        self.poly_z.set_facecolor(colors)
        self.az_title.set_text(f"following the vehicle at ({pv[0]:.1f}, {pv[1]:.1f}, {pv[2]:.1f}) m\n"
                               f"{2 * half:g} m cube; position error |p - p_d| = {np.linalg.norm(d):.2f} m")

        strip = self.strip_s
        a = int(np.searchsorted(t, tf - 1.05 * strip))
        self.e_line.set_data(t[a:i] - tf, self.E[a:i])
        marks = [tc - tf for tc, _ in self.e_labels if -strip <= tc - tf <= 0]
        self.e_corners.set_data(np.repeat(marks, 3), np.tile([0.0, self.E_top, np.nan], len(marks)))
        for tc, text in self.e_labels:
            text.set_x(tc - tf)
            text.set_visible(-strip <= tc - tf <= 0)

        pace = f"{speed:5.3g}x real time" + (f", slowed at corner {corner}" if corner else "")
        f = self.clock_format
        self.clock.set_text(f"t = {tf:7{f}} s of {self.t_end:{f}} s   {pace}")

        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for owner, artist in self.dynamic:
            if not artist.get_visible():
                continue
            if artist is self.poly_o or artist is self.poly_z:
                artist.do_3d_projection()  # the depth order of the body's faces
            owner.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()

    def close(self):
        """Close the figure (pyplot keeps it otherwise)."""
        plt.close(self.fig)

