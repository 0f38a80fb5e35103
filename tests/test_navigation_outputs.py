"""What a navigated run reports (docs/navigation.md §5.6): the navigation-error metrics, computed by the C loop's
monitor at every step, held against the record of every step in NumPy; the figures of the filter's errors
against its own 3-sigma band (PNG and the run's page, rendered in Chromium); a campaign's store of the
per-corner navigation error.
"""

import math
from pathlib import Path

import headless_browser as browser
import numpy as np
import pytest

import auvsim
from auvsim.campaign import store
from auvsim.core import metrics
from auvsim.outputs import plots, report_page

#: Past the first two corners (a at 1000 s, b at 1050 s): b's window is the last, to the run's end.
T_FINAL = 1100.0


@pytest.fixture(scope="module")
def navigated():
    sc = auvsim.load_scenario("paper_remedied_navigated").updated({"integrator": {"t_final": T_FINAL}})
    ds = auvsim.simulate(sc, record_every=1, progress=False)
    return sc, ds, metrics.compute(ds, sc)


def _errors(ds, names):
    return {n: ds[f"meas_{n}"].values - ds[n].values for n in names}


def test_the_navigation_metrics_are_those_of_every_step(navigated):
    """The monitor's peaks and RMS of what the controller reads minus the truth equal the record's (every step)."""
    sc, ds, m = navigated
    t = ds["time"].values
    e = _errors(ds, metrics.SEEN_STATES)
    nav = m["navigation"]
    assert not np.allclose(e["x"], 0.0)  # the filter's error, not a perfect measurement
    for n, error in e.items():
        assert nav["error_peak"][n] == pytest.approx(np.max(np.abs(error)), rel=1e-12, abs=1e-15), n
        assert nav["error_peak_at_corners"][n] == pytest.approx(np.max(np.abs(error[t >= 1000.0])), rel=1e-12), n
    position = sum(e[n] ** 2 for n in "xyz")
    assert nav["position_error_rms"] == pytest.approx(math.sqrt(np.mean(position)), rel=1e-10)
    worst = np.max(np.abs(np.stack([e[n] for n in "xyz"])), axis=0)
    a, b = m["corners"]["a"], m["corners"]["b"]
    assert a["position_error_peak"] == pytest.approx(np.max(worst[(t >= 1000.0) & (t < 1050.0)]), rel=1e-12)
    assert b["position_error_peak"] == pytest.approx(np.max(worst[t >= 1050.0]), rel=1e-12)
    assert m["corners"]["c"]["position_error_peak"] is None  # not reached
    flat = metrics.flatten(m)
    assert flat["corner_position_error_peak"]["a"] == a["position_error_peak"]
    assert math.isnan(flat["corner_position_error_peak"]["c"])
    assert flat["nav_error_peak_psi"] == nav["error_peak"]["psi"]


def test_perfect_navigation_has_no_navigation_error():
    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 20.0}})
    nav = metrics.compute(auvsim.simulate(sc, progress=False), sc)["navigation"]
    assert nav["position_error_rms"] == 0.0 and set(nav["error_peak"].values()) == {0.0}


def test_a_campaign_stores_the_corner_navigation_error(navigated):
    sc, ds, m = navigated
    corners = tuple(label for label, _ in sc.trajectory.corners)
    flat = metrics.flatten(m)
    records = [{"run": 0, "metrics": flat, "status": "ok", "wall": 1.0},
               {"run": 1, "metrics": None, "status": "failed: ...", "wall": 0.0}]
    out = store.metrics_dataset(records, corners)
    assert set(metrics.CORNER_METRICS) == {"corner_E_max", "corner_position_error_peak"}
    peak = out["corner_position_error_peak"]
    assert peak.dims == ("run", "corner") and peak.attrs["units"] == "m"
    assert float(peak.sel(run=0, corner="b")) == m["corners"]["b"]["position_error_peak"]
    assert np.isnan(peak.sel(run=1)).all() and np.isnan(float(peak.sel(run=0, corner="c")))
    assert float(out["nav_position_error_rms"].sel(run=0)) == m["navigation"]["position_error_rms"]


def test_the_navigation_figure_holds_the_errors_and_their_bands(navigated, tmp_path):
    sc, ds, _ = navigated
    paths = plots.write_figures(ds, sc, tmp_path)
    assert tmp_path / "navigation.png" in paths
    fig = plots.navigation_figures(ds, sc)["navigation"]
    try:
        axes = fig.axes
        assert len(axes) == len(plots.NAVIGATION_PANELS) + 1
        instants, every = plots.navigation_instants(ds, sc)
        assert every == 5 and len(instants["time"]) == (len(ds["time"]) - 1) // 5 + 1
        error, band = plots.navigation_error(instants, "z")
        inside = np.mean(np.abs(error) <= band)
        assert 0.95 < inside <= 1.0
        labels = [t.get_text() for t in axes[1].get_legend().get_texts()]
        assert labels == [f"z: {100 * inside:.1f} % within 3σ"]
        line = axes[1].get_lines()[0]
        np.testing.assert_array_equal(line.get_ydata(), error)
    finally:
        plots.plt.close(fig)
    # no filter, no figure
    plain = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 5.0}})
    assert plots.navigation_figures(auvsim.simulate(plain, progress=False), plain) == {}


def test_the_heading_error_wraps():
    import xarray as xr  # noqa: PLC0415

    ds = xr.Dataset({"nav_psi": ("time", [3.1, -3.1]), "psi": ("time", [-3.1, 3.1]),
                     "nav_var_psi": ("time", [1e-4, 1e-4])})
    error, band = plots.navigation_error(ds, "psi")
    np.testing.assert_allclose(error, [6.2 - 2 * math.pi, 2 * math.pi - 6.2], atol=1e-12)
    np.testing.assert_allclose(band, [0.03, 0.03])


def test_the_page_of_a_navigated_run_shows_the_filter(navigated, tmp_path):
    sc, ds, _ = navigated
    page, _ = report_page.build_html(ds, sc)
    assert "<h2>Navigation</h2>" in page and 'id="navigation"' in page
    plain = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 5.0}})
    other, _ = report_page.build_html(auvsim.simulate(plain, progress=False), plain)
    assert "<h2>Navigation</h2>" not in other
    path = tmp_path / "report.html"
    path.write_text(page)
    sync_api, exe = browser.require_browser()
    with browser.offline_page(sync_api, exe, path) as (view, errors, outside):
        view.wait_for_function("() => document.querySelectorAll('#navigation .scatterlayer .trace').length > 20",
                               timeout=60_000)
        drawn = view.evaluate("() => document.getElementById('navigation').data.map(t => t.name || '')")
        png = view.locator("#navigation").screenshot()
    assert not errors and not outside
    # per entry: the two bands (two traces each) and the error
    assert len(drawn) == 5 * sum(len(entries) for _, entries, _, _ in plots.NAVIGATION_PANELS)
    assert sum("within 3σ" in name for name in drawn) == 8
    filled, rgb = browser.content(png)
    assert filled > 0.1 and browser.coloured(rgb) > 10_000


def test_the_page_states_the_held_estimates_heading_error(navigated):
    """docs/navigation.md §5.6: at corner a the held estimate's heading error between instants, the yaw rate
    there and the error at the instants, as the built-in navigated run records them."""
    sc, ds, _ = navigated
    t = ds["time"].values
    window = (t >= 1000.0) & (t < 1050.0)
    error = np.abs(plots.navigation_error(ds, "psi")[0])
    steps = np.rint((t - sc.integrator.t_start) / sc.integrator.h)
    at_instants = np.mod(steps, 5) == 0
    i = np.flatnonzero(window)[np.argmax(error[window])]
    assert not at_instants[i]
    text = " ".join((Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text().split())
    assert (f"up to {error[i]:.3f} rad of heading, at a yaw rate of {abs(ds['r'].values[i]):.2f} rad/s, against at "
            f"most {np.max(error[window & at_instants]):.3f} rad at the instants") in text
