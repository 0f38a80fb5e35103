"""``auvsim animate``: a 3-D animation of a run (GIF, or MP4 when ffmpeg is present).

Each frame shows, in two 3-D views:

- left, the whole path: the reference (dashed black, on top), the travelled
  path (blue), the vehicle as a torpedo with its attitude (orange, drawn
  :data:`.animation_frames.OVERVIEW_BODY_FRACTION` of the path's extent long
  so that it is visible against a 300 m path), the corners labelled;
- right, a view that follows the vehicle (a cube of ``2 * zoom`` metres
  centred on it, depth down) with the body drawn at
  :data:`.animation_frames.ZOOM_BODY_FRACTION` of that cube, the reference
  and the travelled path near it, and the current position error as a red
  line from the vehicle to the reference point p_d(t);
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

Headless: matplotlib's Agg canvas renders the frames
(:class:`.animation_frames.FrameDrawer`); GIF frames are
quantised to one shared palette and written by Pillow (no system
dependency); MP4 frames are piped to ``ffmpeg`` (the system's, or the one
the optional ``imageio-ffmpeg`` package ships: ``pip install "auvsim[video]"``).
"""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import files, interrupts
from ..exceptions import AuvsimError

__all__ = ["AnimationError", "write_animation"]

# matplotlib (through .animation_frames and .plots, which select the Agg backend) is imported when an animation
# is drawn, so that registering the command line costs nothing.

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
#: Half-width of the follow view's cube [m].
ZOOM = 5.0
#: Seconds the last frame of a GIF is held (so that a loop does not jump at once).
HOLD_LAST_S = 2.0

FORMATS = {".gif": "gif", ".mp4": "mp4"}
#: The most frames per second of video.
MAX_FPS = 240
#: The most frames of one animation (about 2.8 hours of video at 10 fps).
MAX_FRAMES = 100_000


class AnimationError(AuvsimError):
    """An animation cannot be written as asked; the message says why and what to do."""


# ----------------------------------------------------------------------------------------------------
# timeline


def check_options(*, fps=FPS, speed=SPEED, corner_speed=CORNER_SPEED, zoom=ZOOM, t_start=None, t_stop=None):
    """Refuse playback options that are not finite positive numbers (``--fps`` at most :data:`MAX_FPS`),
    and a ``--start`` or ``--stop`` that is not a finite number: before any work."""
    for name, value in (("fps", fps), ("speed", speed), ("corner-speed", corner_speed), ("zoom", zoom)):
        if value is None and name == "corner-speed":
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise AnimationError(f"--{name}: must be a finite positive number, got {value}")
    if fps > MAX_FPS:
        raise AnimationError(f"--fps: at most {MAX_FPS:g} frames per second, got {fps:g}")
    for name, value in (("start", t_start), ("stop", t_stop)):
        if value is not None and not math.isfinite(value):
            raise AnimationError(f"--{name}: must be a finite time [s], got {value}")


def check_frames(t_start, t_stop, corners=(), *, fps=FPS, speed=SPEED, corner_speed=CORNER_SPEED,
                 corner_window=CORNER_WINDOW, ramp_s=RAMP_S):
    """Refuse a playback of more than :data:`MAX_FRAMES` frames (an upper bound of :func:`timeline`'s count:
    the span at ``speed``, and the corner windows with their ramps at ``corner_speed``)."""
    span = t_stop - t_start
    speed = min(speed, span / MIN_VIDEO_S)
    slow = min(corner_speed if corner_speed is not None else speed, speed)
    near = min(span, sum(1 for _, tc in corners if t_start - corner_window[1] - ramp_s <= tc
                         <= t_stop - corner_window[0] + ramp_s) * (corner_window[1] - corner_window[0] + 2 * ramp_s))
    bound = fps * (span / speed + near / slow) + 2
    if bound > MAX_FRAMES:
        raise AnimationError(f"the animation of {span:g} s would take up to {bound:,.0f} frames (at most "
                             f"{MAX_FRAMES:,}): raise --speed or --corner-speed, lower --fps, or animate a span "
                             "(auvsim animate --start/--stop)")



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
    check_options(fps=fps, speed=speed, corner_speed=corner_speed)
    if not t_stop > t_start:
        raise AnimationError(f"the animated span [{t_start:g}, {t_stop:g}] s is empty")
    check_frames(t_start, t_stop, corners, fps=fps, speed=speed, corner_speed=corner_speed,
                 corner_window=corner_window, ramp_s=ramp_s)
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
        import imageio_ffmpeg  # noqa: PLC0415  (optional: pip install 'auvsim[video]')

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
    if not str(path).strip():
        raise AnimationError(f"{what}: the path is empty")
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
        from PIL import Image  # noqa: PLC0415  (Pillow: loaded when a GIF is written)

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
    from ..core import results  # noqa: PLC0415  (xarray: imported when used, not by --help)

    started = _time.perf_counter()
    path, fmt = check_output(path)
    if scenario is None:
        scenario = results.scenario_of(ds)
    check_options(fps=fps, speed=speed, corner_speed=corner_speed, zoom=zoom, t_start=t_start, t_stop=t_stop)
    t = ds["time"].values
    if len(t) < 2:
        raise AnimationError("the result has fewer than two samples: nothing to animate")
    lo = float(t[0]) if t_start is None else max(float(t[0]), float(t_start))
    hi = float(t[-1]) if t_stop is None else min(float(t[-1]), float(t_stop))
    from . import animation_frames, plots  # noqa: PLC0415  (matplotlib: loaded when an animation is drawn)

    corners, _ = plots.corners_to_mark(scenario)
    line = timeline(lo, hi, corners, fps=fps, speed=speed, corner_speed=corner_speed, corner_window=corner_window)
    scene = animation_frames.FrameDrawer(ds, scenario, float(zoom))
    size = scene.size
    with files.atomic_path(path) as tmp:
        sink = _GifSink(tmp, line.fps) if fmt == "gif" else _Mp4Sink(tmp, line.fps, size)
        try:
            for k, (tf, s, c) in enumerate(zip(line.times, line.speeds, line.corners)):
                interrupts.check()  # a stop request ends the animation here (nothing is written)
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


def run_output(args, folder, scenario=None):
    """The file name ``auvsim run --animate`` writes into ``folder``, checked before the simulation; or None.

    Raises
    ------
    AnimationError
        MP4 asked and no ffmpeg, a playback option out of range, or more frames than :data:`MAX_FRAMES` over
        ``scenario``'s horizon (so that the run fails before it simulates).
    """
    if not getattr(args, "animate", False):
        return None
    check_options(**options(args))
    if scenario is not None:
        from . import plots  # noqa: PLC0415  (matplotlib)

        corners, _ = plots.corners_to_mark(scenario)
        check_frames(scenario.integrator.t_start, scenario.integrator.t_final, corners, fps=args.fps,
                     speed=args.speed, corner_speed=args.corner_speed)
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
    from ..core import results  # noqa: PLC0415  (xarray: imported when used, not by --help)

    check_options(**options(args), t_start=args.start, t_stop=args.stop)
    out, _ = check_output(args.out if args.out is not None else Path(args.result).with_name("animation.gif"))
    ds = results.load_result(args.result)
    info = write_animation(ds, None, out, t_start=args.start, t_stop=args.stop,
                           progress=sys.stderr.isatty() if args.progress is None else args.progress, **options(args))
    print(f"wrote {info.path}: {info.frames} frames of {info.size[0]} x {info.size[1]} at {info.fps:g} fps "
          f"({info.duration_s:.1f} s of video), {info.path.stat().st_size / 1e6:.1f} MB, "
          f"in {info.wall_time_s:.1f} s")
    return 0
