"""``auvsim animate``: a 3-D animation of a run (GIF, or MP4 when ffmpeg is present).

Each frame shows, in two 3-D views:

- left, the whole path: the reference (dashed black, on top), the travelled
  path (blue), the vehicle as a torpedo with its attitude (orange, drawn
  :data:`OVERVIEW_BODY_FRACTION` of the path's extent long so that it is
  visible against a 300 m path), the corners labelled;
- right, a view that follows the vehicle (a cube of ``2 * zoom`` metres
  centred on it, depth down) with the body drawn at :data:`ZOOM_BODY_FRACTION`
  of that cube, the reference and the travelled path near it, and the
  current position error as a red line from the vehicle to the reference
  point p_d(t);
- below it, E(t) over a sliding window with the current time marked;
- a clock: the simulated time, the run's end, and the playback speed.

**Corners are slowed down.** Playback runs at ``speed`` simulated seconds
per second of video (default :data:`SPEED`, i.e. 100x real time), and at
``corner_speed`` (default :data:`CORNER_SPEED`, 5x) from
``corner_window[0]`` to ``corner_window[1]`` seconds around every corner of
the reference (default 3 s before to 12 s after: the error of a right-angle
corner of ``paper_remedied`` peaks about 2 s after it and has decayed by
12 s).  Between the two the speed changes geometrically over
:data:`RAMP_S` simulated seconds, so the slow-down is gradual.  The clock
says which corner is being shown slowly.  The follow view is the zoom: it is
always on, and at a corner it shows the error line metres long.

Headless: matplotlib's Agg canvas renders the frames; GIF frames are
quantised to one shared palette and written by Pillow (no system
dependency); MP4 frames are piped to ``ffmpeg`` (the system's, or the one
the optional ``imageio-ffmpeg`` package ships: ``pip install "auvsim[video]"``).
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import files
from ..exceptions import AuvsimError

# matplotlib (through auvsim.outputs.plots, which selects the Agg backend) and xarray are imported where they
# are used, so that registering the command line costs nothing.

#: Playback speed away from the corners: simulated seconds per second of video.
SPEED = 100.0
#: Playback speed near a corner.
CORNER_SPEED = 5.0
#: Seconds before and after each corner shown at ``CORNER_SPEED``.
CORNER_WINDOW = (-3.0, 12.0)
#: Simulated seconds over which the speed changes between the two (geometrically).
RAMP_S = 10.0
#: Frames per second of video.
FPS = 10
#: A span shorter than ``speed * MIN_VIDEO_S`` is played slower, so that it lasts this many seconds
#: (a run that ends after 0.8 s is shown in slow motion, not as two frames).
MIN_VIDEO_S = 5.0
#: Camera elevation and azimuth of both 3-D views [deg].
VIEW = (25.0, -60.0)
#: Half-width of the follow view's cube [m].
ZOOM = 5.0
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
#: Seconds the last frame of a GIF is held (so that a loop does not jump at once).
HOLD_LAST_S = 2.0

FORMATS = {".gif": "gif", ".mp4": "mp4"}


class AnimationError(AuvsimError):
    """An animation cannot be written as asked; the message says why and what to do."""


# ----------------------------------------------------------------------------------------------------
# results as the commands read them


def load_result(path, what="RESULT"):
    """Read a result file written by ``auvsim run`` (:func:`auvsim.core.results.save`).

    Raises
    ------
    AuvsimError
        One line naming the file, when it is missing or not a result.
    """
    from ..core import results  # noqa: PLC0415

    path = Path(path)
    if not path.is_file():
        raise AuvsimError(f"{what} {path}: no such file (a result.nc written by auvsim run)")
    try:
        ds = results.load(path)
    except Exception as exc:  # noqa: BLE001  (h5py/xarray raise many kinds)
        raise AuvsimError(f"{what} {path}: cannot be read as a result ({type(exc).__name__}: {exc})") from None
    missing = [n for n in ("x", "y", "z", "theta", "psi", "x_d", "y_d", "z_d", "E") if n not in ds]
    if "time" not in ds.dims or missing:
        raise AuvsimError(f"{what} {path}: not an auvsim result (missing {', '.join(missing) or 'time'})")
    return ds


def scenario_of(ds):
    """The scenario a result was run with, rebuilt from its ``scenario_json`` attribute."""
    from ..scenario import from_dict  # noqa: PLC0415

    return from_dict(json.loads(ds.attrs["scenario_json"]), source=f"{ds.attrs.get('scenario', 'result')} (result)")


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
# timeline


@dataclass(frozen=True)
class Timeline:
    """The simulated time of every frame and the playback speed there.

    Attributes
    ----------
    times : ndarray
        Simulated time of each frame [s], increasing, the first at the start
        and the last at the end of the animated span.
    speeds : ndarray
        Playback speed at each frame (simulated seconds per second of video).
    corners : list of str or None
        The corner whose slow window a frame is in, or None.
    fps : float
        Frames per second of video.
    """

    times: np.ndarray
    speeds: np.ndarray
    corners: list
    fps: float

    @property
    def frames(self):
        return len(self.times)

    @property
    def duration_s(self):
        """Seconds of video (without the hold on the last frame)."""
        return self.frames / self.fps


def timeline(t_start, t_stop, corners=(), fps=FPS, speed=SPEED, corner_speed=CORNER_SPEED,
             corner_window=CORNER_WINDOW, ramp_s=RAMP_S):
    """Frame times from ``t_start`` to ``t_stop``: ``speed`` x real time, ``corner_speed`` near the corners.

    Parameters
    ----------
    t_start, t_stop : float
        The simulated span [s].
    corners : sequence of (label, time)
        The reference's corners (``Scenario.trajectory.corners``).
    fps : float
        Frames per second of video.
    speed, corner_speed : float
        Simulated seconds per second of video, away from and near the corners.
        ``corner_speed = None`` (or equal to ``speed``) plays everything at ``speed``.
        Both are lowered for a span shorter than ``speed * MIN_VIDEO_S``, which
        is then played in :data:`MIN_VIDEO_S` seconds.
    corner_window : (float, float)
        The slow span around each corner, in seconds relative to it.
    ramp_s : float
        Simulated seconds over which the speed goes from ``corner_speed`` to ``speed``.

    Returns
    -------
    Timeline
    """
    for name, value in (("fps", fps), ("speed", speed)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise AnimationError(f"--{name}: must be a positive number, got {value}")
    if corner_speed is not None and not (math.isfinite(corner_speed) and corner_speed > 0):
        raise AnimationError(f"--corner-speed: must be a positive number, got {corner_speed}")
    if not t_stop > t_start:
        raise AnimationError(f"the animated span [{t_start:g}, {t_stop:g}] s is empty")
    speed = min(speed, (t_stop - t_start) / MIN_VIDEO_S)
    slow = min(corner_speed if corner_speed is not None else speed, speed)
    windows = [(label, tc + corner_window[0], tc + corner_window[1]) for label, tc in corners
               if tc + corner_window[1] >= t_start and tc + corner_window[0] <= t_stop]

    def at(t):
        d, which = math.inf, None
        for label, a, b in windows:
            dist = 0.0 if a <= t <= b else min(abs(t - a), abs(t - b))
            if dist < d:
                d, which = dist, label
        if slow >= speed or d == math.inf:
            return speed, None
        s = slow * (speed / slow) ** min(1.0, d / ramp_s) if ramp_s > 0 else (slow if d == 0 else speed)
        return s, (which if d == 0 else None)

    times, speeds, labels = [], [], []
    t = float(t_start)
    while t < t_stop:
        s, which = at(t)
        times.append(t)
        speeds.append(s)
        labels.append(which)
        t += s / fps
    s, which = at(t_stop)
    if not times or t_stop - times[-1] > 1e-9 * max(1.0, abs(t_stop)):
        times.append(float(t_stop))
        speeds.append(s)
        labels.append(which)
    return Timeline(np.array(times), np.array(speeds), labels, float(fps))


# ----------------------------------------------------------------------------------------------------
# frame sinks


def _ffmpeg():
    """Path of an ffmpeg executable (the system's, else imageio-ffmpeg's), or None."""
    exe = shutil.which("ffmpeg")
    if exe:
        return exe
    try:
        import imageio_ffmpeg  # noqa: PLC0415

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001  (not installed, or its binary is missing)
        return None


def check_output(path, what="--out"):
    """Check that an animation can be written to ``path`` before any work: format, folder, ffmpeg.

    Returns
    -------
    (Path, str)
        The path and its format, ``"gif"`` or ``"mp4"``.
    """
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise AnimationError(f"{what} {path}: an animation is a .gif or a .mp4 file")
    files.check_file(path, what=what)
    if fmt == "mp4" and _ffmpeg() is None:
        raise AnimationError(f"{what} {path}: MP4 needs ffmpeg, which was not found; install it "
                             "(apt-get install ffmpeg, or pip install 'auvsim[video]'), or write a .gif")
    return path, fmt


class _GifSink:
    def __init__(self, path, fps):
        self.path, self.fps, self.frames, self.palette = path, fps, [], None

    def add(self, rgb):
        from PIL import Image  # noqa: PLC0415

        im = Image.fromarray(rgb)
        if self.palette is None:
            self.palette = im.quantize(colors=255, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        self.frames.append(im.quantize(palette=self.palette, dither=Image.Dither.NONE))

    def close(self):
        step = round(1000 / self.fps)
        durations = [step] * len(self.frames)
        durations[-1] = max(step, round(1000 * HOLD_LAST_S))
        self.frames[0].save(self.path, format="GIF", save_all=True, append_images=self.frames[1:],
                            duration=durations, loop=0, optimize=True, disposal=1)

    def abort(self):
        self.frames = []


class _Mp4Sink:
    def __init__(self, path, fps, size):
        w, h = size
        self.fps = fps
        self.proc = subprocess.Popen(
            [_ffmpeg(), "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
             "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "23",
             "-movflags", "+faststart", "-f", "mp4", str(path)],
            stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self.last = None

    def add(self, rgb):
        self.last = rgb
        self.proc.stdin.write(np.ascontiguousarray(rgb).tobytes())

    def close(self):
        for _ in range(max(0, round(HOLD_LAST_S * self.fps) - 1)):  # constant frame rate: repeat the last frame
            self.proc.stdin.write(np.ascontiguousarray(self.last).tobytes())
        self.proc.stdin.close()
        err = self.proc.stderr.read().decode(errors="replace").strip()
        if self.proc.wait() != 0:
            raise AnimationError(f"ffmpeg failed: {err.splitlines()[-1] if err else 'exit ' + str(self.proc.returncode)}")

    def abort(self):
        self.proc.kill()
        self.proc.wait()


# ----------------------------------------------------------------------------------------------------
# the scene


def _decimated_indices(n, max_points, keep=()):
    step = max(1, math.ceil(n / max_points))
    idx = np.arange(0, n, step)
    return np.unique(np.concatenate([idx, [n - 1], np.asarray(keep, dtype=int)]))


def _cube(ax, center, half):
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] + half, center[2] - half)  # depth down


def _inside(points, center, half):
    """``points`` with the rows outside the cube set to NaN (3-D axes do not clip)."""
    out = points.copy()
    out[np.any(np.abs(points - center) > half, axis=1)] = np.nan
    return out


class _Scene:
    """The figure of an animation: a static background drawn once, the moving artists drawn on it per frame.

    Every axis of the figure is fixed (the follow view is in metres from the
    vehicle, the E strip in seconds from now), so the axes, grids, ticks and
    labels are rendered once and each frame only restores that background and
    draws the path, the reference over it, the body, the error line and the clock
    (matplotlib's blitting).
    """

    def __init__(self, ds, scenario, zoom):
        import matplotlib.pyplot as plt  # noqa: PLC0415
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: PLC0415

        from ..core import results  # noqa: PLC0415
        from .plots import PATH_STYLE, REFERENCE_STYLE, corners_to_mark, plain  # noqa: PLC0415  (Agg backend)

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

        # the overview's box: the reference and the path, without the samples of a diverged run that are
        # far outside the reference's extent (those are not drawn)
        finite = np.all(np.isfinite(self.pd), axis=1)
        lo, hi = self.pd[finite].min(axis=0), self.pd[finite].max(axis=0)
        margin = max(float(np.max(hi - lo)), 20.0)
        inside = np.all((self.p >= lo - margin) & (self.p <= hi + margin), axis=1)
        self.p_shown = np.where(inside[:, None], self.p, np.nan)
        if inside.any():
            lo, hi = np.minimum(lo, self.p[inside].min(axis=0)), np.maximum(hi, self.p[inside].max(axis=0))
        span = max(float(np.max(hi - lo)), 2 * zoom)
        mid = (lo + hi) / 2
        half = np.maximum((hi - lo) / 2, 0.075 * span) + 0.05 * span  # a level path keeps a visible depth range
        lo, hi = mid - half, mid + half
        self.overview_length = OVERVIEW_BODY_FRACTION * span
        self.zoom_length = ZOOM_BODY_FRACTION * 2 * zoom
        keep = np.clip(np.searchsorted(t, [tc for _, tc in self.corners]), 0, len(t) - 1)
        self.idx = _decimated_indices(len(t), MAX_OVERVIEW_POINTS, keep=keep)
        self.strip_s = min(STRIP_S, self.t_end - float(t[0]))
        self.clock_format = ".2f" if self.t_end - float(t[0]) < 10 else ".1f"
        E = self.E[np.isfinite(self.E)]
        self.E_top = max(0.1, 1.1 * float(E.max())) if E.size else 1.0

        fig = self.fig = plt.figure(figsize=FIGSIZE, dpi=DPI)
        ax = self.ax = fig.add_axes((0.0, 0.06, 0.52, 0.82), projection="3d")
        az = self.az = fig.add_axes((0.53, 0.27, 0.46, 0.64), projection="3d")
        ae = self.ae = fig.add_axes((0.6, 0.08, 0.37, 0.15))

        self.dynamic = []  # (axes or figure, artist), drawn in this order every frame

        def moving(owner, artist):
            artist.set_animated(True)
            self.dynamic.append((owner, artist))
            return artist

        # whole path
        (self.path_line,) = ax.plot([], [], [], **{**PATH_STYLE, "label": "AUV path"})
        moving(ax, self.path_line)
        moving(ax, ax.plot(*self.pd[self.idx].T, **REFERENCE_STYLE)[0])  # on top of the path, as in every figure
        self.poly_o = moving(ax, Poly3DCollection([], edgecolor="none"))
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

        # the view that follows the vehicle, in metres from it
        (self.path_local,) = az.plot([], [], [], **{**PATH_STYLE, "lw": 2.2})
        moving(az, self.path_local)
        self.ref_local = moving(az, az.plot([], [], [], **{**REFERENCE_STYLE, "lw": 1.3})[0])
        self.poly_z = moving(az, Poly3DCollection([], edgecolor="none"))
        az.add_collection3d(self.poly_z)
        self.body_z = Body(self.zoom_length)
        self.err_line = moving(az, az.plot([], [], [], color=ERROR_COLOR, lw=2.0)[0])
        self.ref_point = moving(az, az.plot([], [], [], "o", color="black", ms=4)[0])
        _cube(az, np.zeros(3), zoom)
        az.set_box_aspect((1, 1, 1))
        az.set_xlabel("north of vehicle [m]", fontsize=8, labelpad=-4)
        az.set_ylabel("east of vehicle [m]", fontsize=8, labelpad=-4)
        az.set_zlabel("below vehicle [m]", fontsize=8, labelpad=-4)
        az.tick_params(labelsize=6, pad=-1)
        az.view_init(elev=VIEW[0], azim=VIEW[1])
        self.az_title = moving(fig, fig.text(0.76, 0.93, "", fontsize=9, ha="center", va="bottom"))

        # E over the last STRIP_S seconds
        self.e_line = moving(ae, ae.plot([], [], color="tab:blue", lw=1.0)[0])
        self.e_corners = moving(ae, ae.plot([], [], color="0.6", lw=0.8)[0])
        self.e_labels = [(tc, moving(ae, ae.text(0.0, 1.0, plain(label), transform=ae.get_xaxis_transform(),
                                                 ha="center", va="bottom", fontsize=7, color="0.35")))
                         for label, tc in self.corners]
        ae.axvline(0.0, color=ERROR_COLOR, lw=1.2)
        ae.set_xlim(-self.strip_s, 0.04 * self.strip_s)
        ae.set_ylim(0.0, self.E_top)
        ae.set_xlabel("seconds before now (corners marked)", fontsize=8, labelpad=1)
        ae.set_ylabel("E [m]", fontsize=8)
        ae.tick_params(labelsize=7)
        ae.grid(alpha=0.3)

        from matplotlib.lines import Line2D  # noqa: PLC0415
        from matplotlib.patches import Patch  # noqa: PLC0415

        handles = [Line2D([], [], **{**PATH_STYLE, "label": "AUV path"}),
                   Line2D([], [], **{**REFERENCE_STYLE, "label": "reference"}),
                   Patch(color=BODY_COLOR, label="vehicle with its attitude (not to scale)"),
                   Line2D([], [], color=ERROR_COLOR, lw=2, label="position error to p_d(t)")]
        fig.legend(handles=handles, loc="lower left", fontsize=7, ncol=2, frameon=False, bbox_to_anchor=(0.0, 0.0))
        event = results.event_of(ds)
        status = "completed" if event is None else f"ended early: {event['name']} at t = {event['time']:.2f} s"
        fig.text(0.01, 0.975, f"{plain(ds.attrs.get('scenario', ''))} ({ds.attrs.get('variant', '')}): {status}",
                 fontsize=9, va="top")
        self.clock = moving(fig, fig.text(0.01, 0.925, "", fontsize=11, va="top", family="monospace",
                                          weight="bold"))
        fig.canvas.draw()
        self.background = fig.canvas.copy_from_bbox(fig.bbox)
        self.size = fig.canvas.get_width_height()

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
        import matplotlib.pyplot as plt  # noqa: PLC0415

        plt.close(self.fig)


@dataclass(frozen=True)
class AnimationInfo:
    """What :func:`write_animation` wrote.

    Attributes
    ----------
    path : Path
    format : str
        ``"gif"`` or ``"mp4"``.
    frames : int
        Frames rendered (an MP4 also repeats the last one for ``HOLD_LAST_S``).
    size : (int, int)
        Width and height in pixels.
    fps : float
    duration_s : float
        Seconds of video, without the hold on the last frame.
    timeline : Timeline
    wall_time_s : float
    """

    path: Path
    format: str
    frames: int
    size: tuple
    fps: float
    duration_s: float
    timeline: Timeline = field(repr=False)
    wall_time_s: float = 0.0


def write_animation(ds, scenario, path, *, fps=FPS, speed=SPEED, corner_speed=CORNER_SPEED,
                    corner_window=CORNER_WINDOW, zoom=ZOOM, t_start=None, t_stop=None, progress=False):
    """Write a 3-D animation of a run to ``path`` (``.gif``, or ``.mp4`` with ffmpeg), atomically.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`auvsim.simulate` (or :func:`auvsim.core.results.load`).
    scenario : Scenario or None
        The scenario it was run with: its corners are labelled and slowed
        down.  None: rebuilt from ``ds.attrs["scenario_json"]``.
    path : str or Path
        The file to write; its suffix picks the format.
    fps : float
        Frames per second of video.
    speed, corner_speed : float
        Playback speed (simulated seconds per second of video) away from and
        near the corners (see :func:`timeline`).
    corner_window : (float, float)
        Seconds before (negative) and after each corner played at ``corner_speed``.
    zoom : float
        Half-width of the follow view's cube [m].
    t_start, t_stop : float, optional
        Animate only this span of the run (default: all of it).
    progress : bool
        Print the progress to standard error.

    Returns
    -------
    AnimationInfo

    Raises
    ------
    AnimationError
        Bad format, folder, ffmpeg missing for MP4, an empty span.
    """
    started = _time.perf_counter()
    path, fmt = check_output(path)
    if scenario is None:
        scenario = scenario_of(ds)
    if not (math.isfinite(zoom) and zoom > 0):
        raise AnimationError(f"--zoom: must be a positive number of metres, got {zoom}")
    t = ds["time"].values
    if len(t) < 2:
        raise AnimationError("the result has fewer than two samples: nothing to animate")
    lo = float(t[0]) if t_start is None else max(float(t[0]), float(t_start))
    hi = float(t[-1]) if t_stop is None else min(float(t[-1]), float(t_stop))
    from .plots import corners_to_mark  # noqa: PLC0415

    corners, _ = corners_to_mark(scenario)
    line = timeline(lo, hi, corners, fps=fps, speed=speed, corner_speed=corner_speed, corner_window=corner_window)
    scene = _Scene(ds, scenario, float(zoom))
    size = scene.size
    with files.atomic_path(path) as tmp:
        sink = _GifSink(tmp, line.fps) if fmt == "gif" else _Mp4Sink(tmp, line.fps, size)
        try:
            for k, (tf, s, c) in enumerate(zip(line.times, line.speeds, line.corners)):
                sink.add(scene.draw(float(tf), float(s), c))
                if progress and (k % 50 == 0 or k == line.frames - 1):
                    print(f"\ranimation: frame {k + 1} of {line.frames}", end="", file=sys.stderr, flush=True)
            if progress:
                print(file=sys.stderr)
            sink.close()
        except BaseException:
            sink.abort()
            raise
        finally:
            scene.close()
    return AnimationInfo(path, fmt, line.frames, tuple(size), line.fps, line.duration_s, line,
                         _time.perf_counter() - started)


# ----------------------------------------------------------------------------------------------------
# command line


def add_parser(subparsers):
    """Register ``auvsim animate RESULT.nc --out FILE.(gif|mp4)`` on an argparse ``subparsers``."""
    p = subparsers.add_parser("animate", help="3-D animation of a result (GIF, or MP4 with ffmpeg)",
                              description="A 3-D animation of a run: the vehicle with its attitude, the "
                              "reference and the travelled path, the position error, a clock; corners slowed down.")
    p.add_argument("result", help="a result.nc written by auvsim run")
    p.add_argument("--out", default=None, help="GIF or MP4 file (default: animation.gif beside RESULT)")
    add_options(p)
    p.add_argument("--start", type=float, default=None, help="first simulated time to show [s]")
    p.add_argument("--stop", type=float, default=None, help="last simulated time to show [s]")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None, help="show the progress")
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress")
    p.set_defaults(func=main)
    return p


def add_options(parser):
    """The playback options, shared by ``auvsim animate`` and ``auvsim run --animate``."""
    g = parser.add_argument_group("animation")
    g.add_argument("--speed", type=float, default=SPEED,
                   help=f"playback: simulated seconds per second of video (default {SPEED:g})")
    g.add_argument("--corner-speed", type=float, default=CORNER_SPEED,
                   help=f"playback from {-CORNER_WINDOW[0]:g} s before to {CORNER_WINDOW[1]:g} s after each corner "
                        f"(default {CORNER_SPEED:g}; equal to --speed: no slow-down)")
    g.add_argument("--fps", type=float, default=FPS, help=f"frames per second (default {FPS})")
    g.add_argument("--zoom", type=float, default=ZOOM,
                   help=f"half-width of the view that follows the vehicle [m] (default {ZOOM:g})")
    return g


def add_run_arguments(run_parser):
    """``auvsim run --animate [--animation-format gif|mp4]`` and the playback options."""
    run_parser.add_argument("--animate", action="store_true",
                            help="also write animation.gif (3-D, corners slowed down; see auvsim animate)")
    run_parser.add_argument("--animation-format", choices=tuple(FORMATS.values()), default="gif",
                            help="gif (default, no system dependency) or mp4 (needs ffmpeg)")
    add_options(run_parser)


def run_output(args, folder):
    """The file name ``auvsim run --animate`` writes into ``folder``, checked before the simulation; or None.

    Raises
    ------
    AnimationError
        MP4 asked and no ffmpeg (so that the run fails before it simulates).
    """
    if not getattr(args, "animate", False):
        return None
    name = f"animation.{args.animation_format}"
    check_output(Path(folder) / name)
    return name


def write_for_run(ds, scenario, args, path_for):
    """Write the animation of ``auvsim run --animate``; return its path, or None.

    ``path_for`` maps a file name to the path to write
    (:meth:`auvsim.files.StagedOutputs.path`).  Like the figures, an
    animation that fails to draw costs a warning, not the result.
    """
    if not getattr(args, "animate", False):
        return None
    progress = sys.stderr.isatty() if args.progress is None else args.progress
    try:
        info = write_animation(ds, scenario, path_for(f"animation.{args.animation_format}"), progress=progress,
                               **options(args))
    except AnimationError:
        raise
    except Exception as exc:  # noqa: BLE001  (an animation must not cost the result)
        print(f"auvsim: warning: the animation could not be written ({type(exc).__name__}: {exc}); "
              "the result and the metrics are saved", file=sys.stderr)
        return None
    return info.path


def options(args):
    """The keyword arguments of :func:`write_animation` from parsed :func:`add_options` options."""
    return dict(fps=args.fps, speed=args.speed, corner_speed=args.corner_speed, zoom=args.zoom)


def main(args):
    """``auvsim animate``: load the result, write the animation, say what was written."""
    out = Path(args.out) if args.out else Path(args.result).with_name("animation.gif")
    check_output(out)
    ds = load_result(args.result)
    info = write_animation(ds, None, out, t_start=args.start, t_stop=args.stop,
                           progress=sys.stderr.isatty() if args.progress is None else args.progress, **options(args))
    print(f"wrote {info.path}: {info.frames} frames of {info.size[0]} x {info.size[1]} at {info.fps:g} fps "
          f"({info.duration_s:.1f} s of video), {info.path.stat().st_size / 1e6:.1f} MB, "
          f"in {info.wall_time_s:.1f} s")
    return 0
