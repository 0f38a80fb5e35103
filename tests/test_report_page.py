"""report.html: decimation, size, content, and the page rendered by a real headless Chromium.

The browser test drives the system's Chromium (Debian's ``chromium`` package,
installed by ``.ci/run``) through playwright pointed at that executable;
playwright never downloads a browser here.  Without either, it skips and says why.
"""

import argparse
import html
import re

import headless_browser as browser
import numpy as np
import pytest

import auvsim
from auvsim.core import results
from auvsim.outputs import decimation, html_page, report_page


@pytest.fixture(scope="module")
def full_run():
    """paper_remedied over its 1600 s, recorded every step (160 001 samples)."""
    sc = auvsim.load_scenario("paper_remedied")
    ds = auvsim.simulate(sc, record_every=1, progress=False)
    assert ds.sizes["time"] == 160_001
    return ds, sc


@pytest.fixture(scope="module")
def full_page(full_run, tmp_path_factory):
    ds, sc = full_run
    path = tmp_path_factory.mktemp("page") / "report.html"
    info = report_page.write_report(ds, sc, path)
    return path, info


def test_minmax_decimation_keeps_every_peak():
    rng = np.random.default_rng(1)
    y = rng.normal(size=160_001)
    y[123_457] = 50.0
    y[9_999] = -40.0
    y[50_000:50_010] = np.nan
    idx, coarse, fine = decimation.minmax_indices(y, 4000, fine=[(100_000, 104_000)])
    assert len(idx) <= 4000 + 8 and np.all(np.diff(idx) > 0) and idx[0] == 0 and idx[-1] == len(y) - 1
    assert 123_457 in idx and 9_999 in idx
    assert fine < coarse  # finer bins near the corners
    # every sample lies within the kept samples of its neighbourhood: its bin's extremes are kept
    kept = np.zeros(len(y), dtype=bool)
    kept[idx] = True
    for j in rng.integers(0, len(y), 3000):
        if not np.isfinite(y[j]):
            continue
        a, b = max(0, j - coarse), j + coarse + 1
        around = y[a:b][kept[a:b]]
        assert np.nanmin(around) <= y[j] <= np.nanmax(around)
    short = np.arange(10.0)
    assert np.array_equal(decimation.minmax_indices(short, 4000)[0], np.arange(10))


def test_page_of_a_long_run_is_decimated_bounded_and_self_contained(full_page):
    path, info = full_page
    text = path.read_text()
    assert info.bytes == path.stat().st_size < html_page.PAGE_LIMIT_BYTES
    dec = info.decimation
    assert dec.samples == 160_001 and dec.bin > 1 and dec.corner_bin < dec.bin
    assert dec.points <= decimation.MAX_POINTS + 20 and dec.path_points <= decimation.MAX_PATH_POINTS + 10
    # the page states the decimation and its own size
    stated = re.search(r"<p class='note' id='decimation'>(.*?)</p>", text).group(1)
    assert "160,001 samples" in stated and f"bin of {dec.bin:,} samples" in stated
    size = re.search(r"This page: ([0-9.]+) MB", text)
    assert size and abs(float(size.group(1)) * 1e6 - info.bytes) < 0.06e6
    # self-contained: plotly.js inline, nothing loaded from elsewhere
    assert re.search(r"<script[^>]*\bsrc=", text) is None and re.search(r"<link[^>]*\bhref=", text) is None
    assert "Plotly.newPlot" in text and len(text) > 4_000_000  # plotly.js is in it
    for part in ('id="path3d"', 'id="timeseries"', 'id="corners"', "id='scenario-toml'", "<h2>Metrics</h2>",
                 "corner b", "E_max", "[limits]", "tau_max = ["):
        assert part in text, part
    assert "ended early" not in text


def test_page_of_a_run_that_ended_early_names_the_event(tmp_path):
    sc = auvsim.load_scenario("paper_exact")  # ends with decoupling_singularity at 0.82 s (docs/law.md §5)
    ds = auvsim.simulate(sc, progress=False)
    event = results.event_of(ds)
    assert event is not None
    info = report_page.write_report(ds, sc, tmp_path / "report.html")
    text = info.path.read_text()
    assert f"The run ended early: {event['name']} at t = {event['time']:.4g} s" in text
    assert html.escape(event["message"]) in text and "state at the end" in text
    assert "The reference has no corners in this run." in text


def test_command_line(tmp_path, capsys):
    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 60.0}})
    results.save(auvsim.simulate(sc, progress=False), tmp_path / "result.nc")
    parser = argparse.ArgumentParser(prog="auvsim")
    report_page.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(["report", str(tmp_path / "result.nc")])
    assert args.func(args) == 0
    assert (tmp_path / "report.html").stat().st_size > 4_000_000
    assert f"wrote {tmp_path / 'report.html'}" in capsys.readouterr().out
    with pytest.raises(auvsim.AuvsimError, match="--out"):
        report_page.write_report(auvsim.core.results.load(tmp_path / "result.nc"), sc, tmp_path)  # a folder


# ------------------------------------------------------------------------------------------------
# the real browser


def test_page_renders_in_headless_chromium(full_page):
    sync_api, exe = browser.require_browser()
    path, info = full_page
    with browser.offline_page(sync_api, exe, path) as (page, errors, outside):
        page.wait_for_function("() => document.querySelector('#path3d .gl-container canvas') && "
                               "document.querySelectorAll('#timeseries .scatterlayer .trace').length > 10 && "
                               "document.querySelectorAll('#corners .scatterlayer .trace').length > 10",
                               timeout=60_000)
        page.wait_for_timeout(1500)  # let WebGL draw the scene
        sizes = page.evaluate("""() => {
            const box = s => { const e = document.querySelector(s); if (!e) return null;
                               const r = e.getBoundingClientRect(); return [r.width, r.height]; };
            return {scene: box('#path3d .gl-container canvas'), series: box('#timeseries .main-svg'),
                    corners: box('#corners .main-svg'),
                    series_traces: document.querySelectorAll('#timeseries .scatterlayer .trace').length,
                    webgl: !!document.querySelector('#path3d .gl-container canvas').getContext('webgl')
                           || !!document.querySelector('#path3d .gl-container canvas').getContext('webgl2')};
        }""")
        scene_png = page.locator("#path3d").screenshot()
        series_png = page.locator("#timeseries").screenshot()
        page_png = page.screenshot(full_page=False)

        # the range selector: "corner b" zooms every panel to 1040-1080 s and E's axis fits the corner
        page.locator("#timeseries .updatemenu-button", has_text="corner b").click()
        page.wait_for_timeout(1000)
        zoom = page.evaluate("() => { const l = document.getElementById('timeseries')._fullLayout;"
                             " const xs = Object.keys(l).filter(k => /^xaxis\\d*$/.test(k));"
                             " return {x: xs.map(k => l[k].range), E: l.yaxis.range}; }")
        # the 3-D marker follows the time under the mouse
        panel = page.locator("#timeseries .nsewdrag").first.bounding_box()
        page.mouse.move(panel["x"] + 0.25 * panel["width"], panel["y"] + 0.5 * panel["height"])
        page.wait_for_timeout(800)
        marker = page.evaluate("() => { const d = document.getElementById('path3d').data;"
                               " const m = d[d.length - 1]; return [m.x[0], m.y[0], m.z[0]]; }")

    scene_fill, scene_rgb = browser.content(scene_png)
    series_fill, series_rgb = browser.content(series_png)
    page_fill, _ = browser.content(page_png)
    r, g, b = (scene_rgb[..., k] for k in range(3))
    path_pixels = int(np.sum((b > 120) & (b - r > 40) & (g > r)))  # the AUV path's blue, drawn by WebGL
    print(f"\nbrowser {exe}: console errors {len(errors)}, requests outside the page {len(outside)}; "
          f"3-D canvas {sizes['scene']}, time series {sizes['series']} ({sizes['series_traces']} curves), "
          f"corners {sizes['corners']}; not background: 3-D {scene_fill:.3f}, time series {series_fill:.3f}, "
          f"viewport {page_fill:.3f}; path pixels {path_pixels}, coloured pixels of the time series "
          f"{browser.coloured(series_rgb)}; corner b zoom {zoom}; marker {marker}")
    assert errors == [] and outside == []
    assert sizes["webgl"]
    for name in ("scene", "series", "corners"):
        w, h = sizes[name]
        assert w > 500 and h > 300, (name, sizes[name])
    assert sizes["series_traces"] >= 15
    assert scene_fill > 0.01 and series_fill > 0.02 and page_fill > 0.02  # a blank page: 0
    assert browser.coloured(series_rgb) > 10_000  # the curves themselves
    assert path_pixels > 500  # not only axes: the path itself is on the canvas
    assert len(zoom["x"]) >= 7 and all(x == [1040, 1080] for x in zoom["x"])  # one linked time axis
    assert 1.8 < zoom["E"][1] < 2.2  # E's axis fits the corner (peak 1.84 m), not the whole run
    assert abs(marker[0] - (-104.4)) < 3 and abs(marker[1] - (-84.0)) < 12  # near corner b, where the mouse was
