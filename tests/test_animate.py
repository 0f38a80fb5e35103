"""``auvsim animate``: frame times, frame count and size, the vehicle drawn in the frames, formats, errors."""

import argparse

import numpy as np
import pytest
from PIL import Image, ImageSequence

import auvsim
from auvsim.core import results
from auvsim.exceptions import AuvsimError
from auvsim.outputs import animate, animation_frames


@pytest.fixture(scope="module")
def corner_run():
    """paper_remedied up to just after corner b (1050 s), every 10th step."""
    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 1075.0}})
    return auvsim.simulate(sc, record_every=10, progress=False), sc


def body_mask(rgb):
    """Pixels of the vehicle's colour (BODY_COLOR under any shade of the light), and nothing else's."""
    r, g, b = (rgb[..., k].astype(float) for k in range(3))
    return (r > 90) & (np.abs(g - 0.5 * r) < 0.12 * r + 6) & (b < 0.2 * r + 8)


def frames_of(path):
    with Image.open(path) as im:
        return [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)], im.size, im.n_frames


def test_timeline_slows_down_at_the_corners():
    corners = (("a", 1000.0), ("b", 1050.0))
    line = animate.timeline(500.0, 1100.0, corners, fps=10, speed=100, corner_speed=5,
                            corner_window=(-3.0, 12.0), ramp_s=10.0)
    t = line.times
    assert t[0] == 500.0 and t[-1] == 1100.0 and np.all(np.diff(t) > 0)
    step = np.diff(t)
    assert step[0] == pytest.approx(10.0)  # 100 s of simulation per second of video at 10 fps: 10 s a frame
    inside = (t[:-1] >= 997.0) & (t[:-1] <= 1012.0)  # 3 s before to 12 s after corner a
    assert inside.sum() == 30 and step[inside] == pytest.approx(0.5)  # 5 s per second of video: 0.5 s a frame
    ramp = (t[:-1] > 1012.0) & (t[:-1] < 1022.0)
    assert np.all((step[ramp] > 0.5) & (step[ramp] < 10.0))  # the speed changes gradually
    assert {c for c in line.corners if c} == {"a", "b"}
    assert line.frames == len(t) and line.duration_s == pytest.approx(len(t) / 10)
    # no slow-down asked: every step is the same
    flat = animate.timeline(500.0, 1100.0, corners, fps=10, speed=100, corner_speed=100)
    assert np.allclose(np.diff(flat.times)[:-1], 10.0) and not any(flat.corners)
    # a short span is played in MIN_VIDEO_S seconds, not in one frame
    short = animate.timeline(0.0, 0.8, (), fps=10, speed=100)
    assert short.duration_s >= animate.MIN_VIDEO_S
    with pytest.raises(animate.AnimationError, match="--speed"):
        animate.timeline(0.0, 10.0, (), speed=0.0)


def test_gif_has_the_expected_frames_and_shows_the_vehicle(corner_run, tmp_path):
    ds, sc = corner_run
    out = tmp_path / "corner.gif"
    info = animate.write_animation(ds, sc, out, t_start=1040.0, t_stop=1070.0)
    expected = animate.timeline(1040.0, 1070.0, sc.trajectory.corners)
    assert info.frames == expected.frames and np.array_equal(info.timeline.times, expected.times)
    frames, size, n = frames_of(out)
    assert n == info.frames and size == info.size == (960, 540)
    assert all(f.shape == (540, 960, 3) for f in frames)

    mid = frames[n // 2]
    assert info.timeline.times[n // 2] > 1050.0  # after corner b: the error is metres long
    white = np.all(mid > 245, axis=2)
    assert 0.03 < 1 - white.mean() < 0.6  # drawn, not blank, not a solid fill
    body = body_mask(mid)
    w = mid.shape[1]
    follow = body[:, int(0.53 * w):]
    overview = body[:, : int(0.52 * w)]
    # the follow view draws the vehicle 3 m long in a 10 m cube: hundreds of pixels; the overview a few dozen
    assert follow.sum() > 400, follow.sum()
    assert overview.sum() > 15, overview.sum()
    # the follow view is centred on the vehicle: its pixels are near the middle of the right panel
    ys, xs = np.nonzero(follow)
    assert abs(xs.mean() / follow.shape[1] - 0.5) < 0.2 and 0.2 < ys.mean() / follow.shape[0] < 0.6
    # the error line (red) is drawn from the vehicle in the follow view
    r, g, b = (mid[:, int(0.53 * w):, k].astype(int) for k in range(3))
    assert ((r > 170) & (g < 90) & (b < 90)).sum() > 30
    # successive frames differ (the clock, the vehicle), the first and last frames show the vehicle too
    assert np.any(frames[0] != frames[1])
    assert body_mask(frames[0]).sum() > 400 and body_mask(frames[-1]).sum() > 400


def test_mp4_or_a_clear_message(corner_run, tmp_path, monkeypatch):
    ds, sc = corner_run
    out = tmp_path / "corner.mp4"
    if animate._ffmpeg() is None:
        with pytest.raises(animate.AnimationError, match="ffmpeg"):
            animate.write_animation(ds, sc, out, t_start=1045.0, t_stop=1050.0)
        pytest.skip("no ffmpeg here (apt-get install ffmpeg, or pip install 'auvsim[video]'): MP4 not written")
    info = animate.write_animation(ds, sc, out, t_start=1045.0, t_stop=1050.0)
    assert info.format == "mp4" and out.stat().st_size > 10_000
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    # without ffmpeg: one line saying what to install, before any work
    monkeypatch.setattr(animate, "_ffmpeg", lambda: None)
    with pytest.raises(animate.AnimationError, match=r"MP4 needs ffmpeg.*apt-get install ffmpeg.*auvsim\[video\]"):
        animate.write_animation(ds, sc, tmp_path / "other.mp4")
    assert not (tmp_path / "other.mp4").exists()


def test_bad_outputs_and_inputs(corner_run, tmp_path):
    ds, sc = corner_run
    with pytest.raises(animate.AnimationError, match=r"\.gif or a \.mp4"):
        animate.write_animation(ds, sc, tmp_path / "a.avi")
    with pytest.raises(animate.AnimationError, match="empty"):
        animate.write_animation(ds, sc, tmp_path / "a.gif", t_start=2000.0)
    with pytest.raises(AuvsimError, match="no such file"):
        results.load_result(tmp_path / "missing.nc")
    (tmp_path / "junk.nc").write_text("not a result")
    with pytest.raises(AuvsimError, match="cannot be read as a result"):
        results.load_result(tmp_path / "junk.nc")


def test_a_failed_write_leaves_nothing(corner_run, tmp_path, monkeypatch):
    ds, sc = corner_run
    out = tmp_path / "a.gif"
    out.write_bytes(b"previous")
    calls = []

    def broken(self, tf, speed, corner):
        calls.append(tf)
        if len(calls) > 2:
            raise RuntimeError("drawing failed")
        return np.zeros((540, 960, 3), dtype=np.uint8)

    monkeypatch.setattr(animation_frames.FrameDrawer, "draw", broken)
    with pytest.raises(RuntimeError):
        animate.write_animation(ds, sc, out, t_start=1040.0, t_stop=1050.0)
    assert out.read_bytes() == b"previous" and sorted(p.name for p in tmp_path.iterdir()) == ["a.gif"]


def test_command_line(corner_run, tmp_path, capsys):
    ds, sc = corner_run
    results.save(ds, tmp_path / "result.nc")
    parser = argparse.ArgumentParser(prog="auvsim")
    animate.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["animate", str(tmp_path / "result.nc"), "--start", "1048", "--stop", "1056",
                              "--speed", "50", "--corner-speed", "4", "--no-progress"])
    assert args.func(args) == 0
    out = tmp_path / "animation.gif"
    _, size, n = frames_of(out)
    assert size == (960, 540) and n == animate.timeline(1048.0, 1056.0, sc.trajectory.corners, speed=50,
                                                        corner_speed=4).frames
    assert f"wrote {out}: {n} frames of 960 x 540" in capsys.readouterr().out
