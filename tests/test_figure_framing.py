"""Figures and pages as a new user reads them (issue 22): what was run is framed, nothing hides a curve,
axes fit their data, legends name only what is drawn, tables carry units."""

import json

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import auvsim  # noqa: E402
from auvsim.outputs import paper_figures, plots, report_page  # noqa: E402


@pytest.fixture(scope="module")
def exact_run():
    sc = auvsim.load_scenario("paper_exact")
    return sc, auvsim.simulate(sc)


def test_a_run_that_ends_early_is_framed_on_what_was_run(exact_run):
    """paper_exact ends after 0.82 s: the reference is drawn to the run's end, not over 1600 s (the path was
    invisible), and the legend says so; no corner it did not reach is labelled."""
    sc, ds = exact_run
    end = float(ds["time"].values[-1])
    assert end < 2.0
    figs = plots.path_figures(ds, sc)
    for name in ("path_xy", "path_xz"):
        ax = figs[name].axes[0]
        lines = {line.get_label(): line for line in ax.get_lines()}
        label = next(k for k in lines if k.startswith("reference to the run's end"))
        assert f"t = {end:.3g} s" in label
        extent = np.ptp(np.asarray(lines[label].get_xdata(), dtype=float))
        assert extent < 2.0, (name, extent)  # a metre at 1 m/s, not the 300 m of the whole reference
        assert not ax.texts  # no corner labels: the run reached none
    for fig in figs.values():
        plots.plt.close(fig)


def test_the_remus_actuator_axes_fit_the_commands_and_name_an_allocation_off_the_axis():
    sc = auvsim.load_scenario("remus100").updated({"integrator": {"t_final": 1100.0}})
    ds = auvsim.simulate(sc, record_every=10)
    figures = plots.plant_figures(ds, sc)
    fig = figures["actuators"]
    for ax, name in zip(fig.axes[:3], ("n", "delta_s", "delta_r")):
        low, high = ax.get_ylim()
        command = np.nanmax(np.abs(ax.get_lines()[1].get_ydata()))
        limit = max(abs(line.get_ydata()[0]) for line in ax.get_lines() if line.get_label() == "limit")
        assert high == pytest.approx(1.15 * max(command, limit), rel=1e-9) and low == -high, name
        allocation = ax.get_lines()[0]
        beyond = np.nanmax(np.abs(allocation.get_ydata())) > high
        assert ("off the axis" in allocation.get_label()) == beyond, (name, allocation.get_label())
    assert any("off the axis" in ax.get_lines()[0].get_label() for ax in fig.axes[1:3])
    plots.plt.close(fig)


def test_paper_figures_magnify_what_they_say_and_their_legends_name_what_is_drawn():
    sc = auvsim.load_scenario("paper_remedied")
    ds = auvsim.simulate(sc, record_every=5)
    tc = dict(sc.trajectory.corners)["c"]
    p = sc.trajectory.position([tc])[0]
    fig, ax = plots.plt.subplots()
    paper_figures._xy(ax, sc, ds, "Fig. 5", window=((p[1], p[0]), 10.0))  # the start is far outside
    assert "start" not in [t.get_text() for t in ax.get_legend().get_texts()]
    fig2, ax2 = plots.plt.subplots()
    paper_figures._xy(ax2, sc, ds, "second view", window=((p[1], p[0]), 20.0), legend=False)
    assert ax2.get_legend() is None and np.ptp(ax2.get_xlim()) == pytest.approx(40.0)
    fig13 = paper_figures._error_and_regulated(ds, sc, "u", "m/s", "Fig. 13")
    whole, zoom = fig13.axes
    tb = dict(sc.trajectory.corners)["b"]
    assert zoom.get_xlim() == pytest.approx((tb + paper_figures.CORNER_ZOOM_S[0], tb + paper_figures.CORNER_ZOOM_S[1]))
    assert np.ptp(whole.get_xlim()) > 1000
    for f in (fig, fig2, fig13):
        plots.plt.close(f)


def test_the_pages_metric_tables_carry_units_and_no_raw_dict(tmp_path):
    ds = auvsim.simulate(auvsim.load_scenario("on_spiral").updated({"integrator": {"t_final": 5.0}}))
    summary = json.loads(auvsim.core.metrics.to_json(auvsim.core.metrics.compute(ds, auvsim.load_scenario("on_spiral")
                                                                                 .updated({"integrator":
                                                                                           {"t_final": 5.0}}))))
    tables = report_page.metrics_tables(summary)
    scalars = dict(tables["scalars"])
    assert "t_end [s]" in scalars and "theta_max_deg [deg]" in scalars
    by_name = {t["name"]: t for t in tables["tables"]}
    tracking = dict(by_name["tracking"]["rows"])
    assert "E_max [m]" in tracking
    environment = dict(by_name["environment"]["rows"])
    assert "{" not in environment["measurement_error_rms"] and environment["measurement_error_rms"].startswith("x ")
    inputs = by_name["inputs"]
    assert inputs["rows"][0][0] == "tau_u [N]" and "units" not in inputs["columns"]
