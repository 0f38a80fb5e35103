"""The campaign's report.html: content against the dataset, its size bound, and the page in headless Chromium.

A small real campaign (paper_remedied to 1480 s, just past corner f, a Saltelli design over two
masses with a paired [compare]; some runs end early at the pitch limit) is run once for the module.
The browser test drives the system's Chromium as tests/test_report_page.py does (tests/headless_browser.py)
and skips, saying why, without it.
"""

import argparse
import re
import tomllib

import headless_browser as browser
import numpy as np
import pytest

from auvsim import campaign as campaign_api
from auvsim.campaign import analysis, design, outcomes, page_figures, spec, store
from auvsim.campaign import html as campaign_html
from auvsim.core import metrics
from auvsim.outputs import html_page

SMALL = """# a comment that the page keeps: the campaign file is shown as written
[campaign]
name = "html_test"
description = "a small Saltelli campaign with a paired setting, for the page test"
base = "paper_remedied"
design = "saltelli"
samples = 2
seed = 6
runs_per_task = 4
t_final = 1480.0

[vary."vehicle.m11"]
distribution = "uniform"
scale = "relative"
low = 0.8
high = 1.35

[vary."vehicle.m33"]
distribution = "uniform"
scale = "relative"
low = 0.6
high = 1.1

[compare]
"controller.regulator" = ["bio", "linear"]
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """(folder, dataset, campaign, page path, PageInfo) of the small campaign, its page written as the CLI does."""
    folder = tmp_path_factory.mktemp("campaign")
    path = folder / "small.toml"
    path.write_text(SMALL)
    c = spec.load(path)
    ds = campaign_api.run(c, folder / "out", workers=2, progress=False)
    written = campaign_html.write_for_campaign(ds, c, argparse.Namespace(html=True), folder / "out")
    assert written == folder / "out" / "report.html"
    text = written.read_text()
    return folder / "out", ds, c, written, text


def test_the_small_campaign_has_every_outcome(small):
    _, ds, _, _, _ = small
    outcome = outcomes.outcome_of_runs(ds)
    # computed here from the corner values, independently of analysis.worst_corner_error
    corners = ds["corner_E_max"].sel(corner=list("bcdef")).values
    completed = ds["completed"].values == 1
    within = completed & np.all(corners <= 2.0, axis=1)
    above = completed & np.any(corners > 2.0, axis=1)
    assert list(outcome == "within") == list(within) and list(outcome == "above") == list(above)
    assert list(outcome == "ended") == list(~completed)
    assert within.any() and above.any() and (~completed).any()  # the page below shows all three


def test_sobol_intervals_reproduce_with_the_seed(small):
    """SALib's bootstrap of the Sobol intervals is seeded (it ignores a seed of 0: analysis passes seed + 1)."""
    from auvsim.campaign import analysis, design  # noqa: PLC0415

    _, ds, c, _, _ = small
    plan = design.plan(c)
    names = ("E_max_after_100s",)
    first, again = (analysis.sobol_indices(ds, plan, names, seed=0) for _ in range(2))
    assert first == again and first
    assert analysis.sobol_indices(ds, plan, names, seed=5) != first


def test_page_shows_the_campaign(small):
    _, ds, _, path, text = small
    n = ds.sizes["run"]
    assert n == 16
    # self-contained: plotly.js inline, nothing loaded from elsewhere; the size is stated and bounded
    assert re.search(r"<script[^>]*\bsrc=", text) is None and re.search(r"<link[^>]*\bhref=", text) is None
    assert path.stat().st_size < html_page.PAGE_LIMIT_BYTES and len(text) > 4_000_000
    stated = re.search(r"This page: ([0-9.]+) MB", text)
    assert stated and abs(float(stated.group(1)) * 1e6 - path.stat().st_size) < 0.06e6
    for part in ('id="outcomes"', 'id="distributions"', 'id="drivers"', 'id="paired-1"', 'id="paired-scatter-1"',
                 'id="sobol"', "id='outcome'", "id='worst-runs'", "id='campaign-toml'", "id='base-toml'",
                 "Sensitivity (Sobol indices)", "Paired comparison", "worst/run-", "vehicle.m11 (p = "):
        assert part in text, part
    assert "Success map" not in text  # no grid of two keys
    # the outcome per setting, computed here from the dataset: completed, and within 2 m at b-f
    corners = ds["corner_E_max"].sel(corner=list("bcdef")).values
    for s, label in enumerate(("controller.regulator = bio", "controller.regulator = linear")):
        select = ds["setting"].values == s
        done = ds["completed"].values[select] == 1
        within = done & np.all(corners[select] <= 2.0, axis=1)
        row = re.search(rf"<tr><th>{re.escape(label)}</th><td>8</td><td>([0-9.]+) % .*?</td><td>([0-9.]+) %", text)
        assert row, label
        assert float(row.group(1)) == pytest.approx(100 * done.mean(), abs=0.05)
        assert float(row.group(2)) == pytest.approx(100 * within.mean(), abs=0.05)
    # the campaign file as written (its comment kept), and it says what the page drew
    assert "# a comment that the page keeps" in text
    assert "every value of every run" in text and "all 16 runs" in text
    # the worst runs are those of analysis.robustness, with the files report.md's writer gives them
    worst = [w["run"] for w in analysis.robustness(ds)["worst_runs"]]
    table = text[text.index("id='worst-runs'"):]
    assert [int(r) for r in re.findall(r"<tr><th>(\d+)</th>", table)[:len(worst)]] == worst


def test_main_metric_falls_back_when_no_run_reaches_the_corners(small):
    _, ds, _, _, _ = small
    assert outcomes.main_metric(ds)[0] == "corner_E_max_worst"
    short = ds.copy()
    short["corner_E_max"] = short["corner_E_max"].where(short["corner"] == "a")  # as if the runs stopped before b
    name, _, values = outcomes.main_metric(short)
    assert name == "E_max_after_100s"
    np.testing.assert_array_equal(values, ds["E_max_after_100s"].values)
    assert set(outcomes.outcome_of_runs(short)) <= {"unreached", "ended"}


def test_view_range_leaves_out_only_far_outliers():
    rng = np.random.default_rng(3)
    v = rng.normal(2.0, 0.1, 1000)
    assert page_figures.view_range(v) == (v.min(), v.max(), False)
    far = np.append(v, [40.0, np.nan])
    lo, hi, capped = page_figures.view_range(far)
    assert capped and hi == pytest.approx(np.nanquantile(far, page_figures.VIEW_QUANTILE)) and hi < 3.0
    assert page_figures.view_range(far, lower=False)[0] == v.min()


def test_the_scatter_sample_keeps_failures_and_whole_conditions(small):
    _, ds, _, _, _ = small
    outcome = outcomes.outcome_of_runs(ds)
    idx = page_figures.sample_runs(ds, outcome, limit=6)
    condition = ds["condition"].values
    assert len(idx) <= 6
    kept = set(condition[idx])
    assert all((condition[idx] == c).sum() == 2 for c in kept)  # both settings of a condition
    failed = set(condition[outcome == "ended"])
    assert failed <= kept if 2 * len(failed) <= 6 else len(kept & failed) == len(kept)


def _big_campaign():
    """A campaign of 6400 runs: 34 varied elements, a grid of 10 x 5 and 8 paired settings (planned, not run)."""
    text = '[campaign]\nname = "big"\nbase = "paper_remedied"\ndesign = "random"\nsamples = 16\nseed = 1\n'
    text += ('[grid]\n"controller.filter_zeta" = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4]\n'
             '"controller.virtual_velocity_max" = [1.0, 2.0, 3.0, 4.0, inf]\n')
    for key in ("m11", "m22", "m33", "m55", "m66", "X_u", "X_uu", "Y_vv", "Z_ww", "M_qq", "N_r", "N_rr", "W_GM"):
        text += f'[vary."vehicle.{key}"]\ndistribution = "uniform"\nscale = "relative"\nlow = 0.9\nhigh = 1.1\n'
    for key in ("disturbance.constant", "controller.k", "initial.position", "initial.attitude_deg", "controller.c",
                "controller.A"):
        text += f'[vary."{key}"]\ndistribution = "normal"\nscale = "offset"\nmean = 0.0\nstd = 0.01\n'
    text += '[compare]\n"controller.regulator" = ["bio", "linear"]\n"controller.filter_omega" = [5.0, 10.0, 20.0, 40.0]\n'
    return spec.from_dict(tomllib.loads(text))


def test_the_page_of_a_large_campaign_stays_under_its_bound(tmp_path, monkeypatch):
    c = _big_campaign()
    plan = design.plan(c)
    n = len(plan.runs)
    assert n == 6400 and len(plan.dimension_names) == 34 and plan.n_settings == 8 and plan.n_conditions == 800
    rng = np.random.default_rng(0)
    corners = tuple(label for label, _ in c.base_scenario().trajectory.corners)
    records = []
    names = [k for k in metrics.METRIC_INFO if k not in ("completed", "event", *metrics.CORNER_METRICS)]
    for r in plan.runs:  # made-up metrics with every outcome (the page's size does not depend on their values)
        done = rng.random() > 0.05
        flat = {k: float(rng.lognormal()) for k in names}
        flat.update(completed=done, event="" if done else "theta_limit",
                    **{name: {label: float(rng.normal(1.9, 0.2)) if done else np.nan for label in corners}
                       for name in metrics.CORNER_METRICS})
        records.append({"run": r.run, "metrics": flat, "status": "ok", "wall": 0.1})
    ds = store.metrics_dataset(records, corners).drop_vars("wall_time_s")
    store.add_design_coordinates(ds, plan)
    # the intervals are not what is measured here: a quick stand-in for the 10 000 resamples
    monkeypatch.setattr(analysis, "bootstrap_interval", lambda values, *a, **k: (0.0, 1.0))
    info = campaign_html.write_report(ds, c, tmp_path / "report.html", plan=plan)
    shown = info.shown
    print(f"\n6400 runs, 36 parameters, 8 settings: {info.bytes / 1e6:.2f} MB; {' '.join(shown.sentences())}")
    assert info.bytes < html_page.PAGE_LIMIT_BYTES
    assert shown.scatter_runs <= page_figures.MAX_SCATTER_RUNS and shown.panels == page_figures.MAX_DRIVER_PANELS
    assert shown.ecdf_thinned and shown.ecdf_points <= page_figures.MAX_ECDF_POINTS
    text = info.path.read_text()
    assert f"{shown.scatter_runs:,} of 6,400 runs" in text and "30 of 36 varied parameters" in text
    assert text.count('id="paired-scatter-') == 7 and 'id="success-map"' in text


def test_command_line_option_and_a_failing_page(small, tmp_path, monkeypatch, capsys):
    _, ds, c, _, _ = small
    parser = argparse.ArgumentParser()
    campaign_html.add_campaign_arguments(parser)
    assert parser.parse_args([]).html is False and parser.parse_args(["--html"]).html is True
    assert campaign_html.write_for_campaign(ds, c, parser.parse_args([]), tmp_path) is None
    assert not (tmp_path / "report.html").exists()

    def broken(*args, **kwargs):
        raise RuntimeError("no page today")

    monkeypatch.setattr(campaign_html, "build_html", broken)
    assert campaign_html.write_for_campaign(ds, c, parser.parse_args(["--html"]), tmp_path) is None
    err = capsys.readouterr().err
    assert "warning: report.html could not be written (RuntimeError: no page today)" in err
    assert not (tmp_path / "report.html").exists()
    monkeypatch.undo()
    other = spec.from_dict(tomllib.loads(SMALL.replace("samples = 2", "samples = 4")))
    with pytest.raises(html_page.ReportError, match="the dataset has 16 runs, the campaign plans 32"):
        campaign_html.build_html(ds, other)


# ------------------------------------------------------------------------------------------------
# the real browser

FIGURES = ("outcomes", "distributions", "drivers", "paired-1", "paired-scatter-1", "sobol")


def test_page_renders_in_headless_chromium(small):
    sync_api, exe = browser.require_browser()
    _, ds, _, path, _ = small
    with browser.offline_page(sync_api, exe, path) as (page, errors, outside):
        selector = " && ".join(f"document.querySelector('#{f} .main-svg')" for f in FIGURES)
        page.wait_for_function(f"() => {selector} && document.querySelector('#drivers canvas')", timeout=60_000)
        page.wait_for_timeout(1000)  # let WebGL draw the scatter panels
        sizes = page.evaluate("""(ids) => {
            const box = s => { const e = document.querySelector(s); if (!e) return null;
                               const r = e.getBoundingClientRect(); return [r.width, r.height]; };
            const out = {};
            ids.forEach(id => { out[id] = box('#' + id + ' .main-svg'); });
            out.gl = box('#drivers canvas.gl-canvas-context') || box('#drivers canvas');
            out.points = document.getElementById('drivers')._fullData
                .reduce((n, t) => n + (t.x ? t.x.filter(v => v !== null).length : 0), 0);
            out.bars = document.querySelectorAll('#paired-1 .bars .point').length;
            out.ecdf = document.querySelectorAll('#distributions .scatterlayer .trace').length;
            return out; }""", list(FIGURES))
        drivers_png = page.locator("#drivers").screenshot()
        outcome_png = page.locator("#outcomes").screenshot()
        page_png = page.screenshot(full_page=False)

    drivers_fill, drivers_rgb = browser.content(drivers_png)
    page_fill, _ = browser.content(page_png)
    _, outcome_rgb = browser.content(outcome_png)
    r, g, b = (drivers_rgb[..., k].astype(int) for k in range(3))
    green = int(np.sum((g > 110) & (g - r > 50) & (g - b > 50)))  # runs within 2 m, drawn by WebGL
    red = int(np.sum((r > 170) & (r - g > 90) & (r - b > 90)))     # runs that ended early
    print(f"\nbrowser {exe}: console errors {len(errors)}, requests outside the page {len(outside)}; sizes {sizes}; "
          f"not background: drivers {drivers_fill:.3f}, viewport {page_fill:.3f}; drivers green pixels {green}, "
          f"red pixels {red}; coloured pixels of the outcome bars {browser.coloured(outcome_rgb)}")
    assert errors == [] and outside == []
    for name in FIGURES:
        w, h = sizes[name]
        assert w > 500 and h > 100, (name, sizes[name])
    assert sizes["gl"] and sizes["gl"][0] > 500 and sizes["gl"][1] > 100
    assert sizes["points"] == 2 * ds.sizes["run"]  # every run in each of the two panels
    assert sizes["bars"] >= 10 * page_figures.HISTOGRAM_BINS and sizes["ecdf"] == 6 * 2
    assert drivers_fill > 0.01 and page_fill > 0.02  # a blank page: 0
    assert green > 100 and red > 20  # the points themselves, not only the axes
    assert browser.coloured(outcome_rgb) > 10_000


def test_the_total_wall_time_reads_in_its_unit():
    """A campaign of 14 s said "0.231 min" (issue 22)."""
    import xarray as xr

    from auvsim import formatting
    from auvsim.campaign import page_sections

    timings = xr.Dataset({"wall_time_s": ("run", np.full(10, 1.386))})
    assert page_sections.wall_time(timings)["total"] == "13.9 s"
    assert [formatting.duration(s) for s in (119.0, 234.0, 9000.0)] == ["119 s", "3.9 min", "2.5 h"]
