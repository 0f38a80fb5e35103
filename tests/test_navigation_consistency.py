"""The navigation filter's consistency over Monte Carlo runs (docs/navigation.md §5.4).

The page's table and numbers are those of docs/navigation/consistency.json, which
examples/navigation_consistency.py wrote; ten of its hundred runs are rerun here bit for bit (slow), and a
few short runs check, quickly, what the table says of the attitude channel and the NEES.
"""

import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pytest

import auvsim

REPO = Path(__file__).resolve().parent.parent
PAGE = (REPO / "docs" / "navigation.md").read_text()
STORED = json.loads((REPO / "docs" / "navigation" / "consistency.json").read_text())


def _script():
    spec = importlib.util.spec_from_file_location("navigation_consistency", REPO / "examples" / "navigation_consistency.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_states_the_stored_result():
    NC = _script()
    assert NC.table(STORED) in PAGE
    dr = STORED["dead_reckoning"]
    assert f"at 600 s, {100 * dr['inside_2_sigma']:.0f} % of the runs lie inside their 2-sigma ellipse" in PAGE.replace("\n  ", " ")
    assert f"The median error is {dr['error_median']:.2f} m, with a median sigma of {dr['sigma_median']:.2f} m" in \
        PAGE.replace("\n  ", " ")
    assert STORED["completed"] == STORED["runs"] == 100
    assert f"median largest tracking error of {STORED['E_max_median']:.2f} m" in PAGE
    ratios = STORED["normalised_error_squared"]
    stated = re.search(r"e\^2 / P is\s+([\d.]+)-([\d.]+) for the velocity, ([\d.]+) for the depth and ([\d.]+)-([\d.]+) for",
                       PAGE).groups()
    velocity = [ratios[n] for n in "uvw"]
    others = [ratios[n] for n in ("x", "y", "theta", "psi")]
    computed = (min(velocity), max(velocity), ratios["z"], min(others), max(others))
    assert [round(v, 2) for v in computed] == [float(s) for s in stated]


@pytest.mark.slow
def test_ten_of_the_stored_runs_again_bit_for_bit():
    NC = _script()
    for seed, ds in enumerate(NC.runs(10)):
        assert NC.run_summary(seed, ds) == STORED["per_run"][seed], seed


def test_a_few_short_runs_agree_with_the_table():
    """Three runs of 200 s: the attitude NIS average inside its band, the NEES below its band's top (the filter is
    not overconfident) and the velocity's NIS far below 3 (docs/navigation.md §5.4: it is conservative)."""
    NC = _script()
    nees, attitude, velocity = [], [], []
    for ds in NC.runs(3, t_final=200.0, seed0=500):
        nees.append(np.nanmean(ds["nees"].values))
        attitude.append(ds["nis_attitude"].values[~np.isnan(ds["nis_attitude"].values)])
        velocity.append(ds["nis_velocity"].values[~np.isnan(ds["nis_velocity"].values)])
    attitude = np.concatenate(attitude)
    lo, hi = NC.band(len(attitude), 2)
    assert lo <= attitude.mean() <= hi, (attitude.mean(), lo, hi)
    assert np.mean(nees) < NC.band(3, 8)[1]
    assert np.concatenate(velocity).mean() < 0.5


def test_a_narrow_velocity_walk_locks_the_filter_out():
    """docs/navigation.md §5.4: the start's surge acceleration (2.27 m/s^2 at 0.07 s), and a walk of 0.02 m/s per
    sqrt(s), whose gate rejects every DVL sample from the first (at 0.2 s) on."""
    sc = auvsim.load_scenario("paper_remedied_navigated").updated({"integrator": {"t_final": 20.0}})
    ds = auvsim.simulate(sc, record_every=1)
    acceleration = np.diff(ds["u"].values) / sc.integrator.h
    assert round(float(acceleration.max()), 2) == 2.27
    assert round(float(ds["time"].values[np.argmax(acceleration)]), 2) == 0.07
    narrow = auvsim.simulate(sc.updated({"navigation": {"velocity_walk": 0.02}}), record_every=5)
    decided = narrow["accepted_velocity"].values
    times = narrow["time"].values[~np.isnan(decided)]
    assert times[0] == pytest.approx(0.2) and not decided[~np.isnan(decided)].any()
    wide = sc.updated({"navigation": {"velocity_walk": 0.5}})
    assert np.nanmean(auvsim.simulate(wide, record_every=5)["accepted_velocity"].values) > 0.99


def test_the_cost_paragraph_states_the_benchmark():
    """docs/navigation.md §5.5 against docs/navigation_performance.json (benchmarks/navigation.py)."""
    perf = json.loads((REPO / "docs" / "navigation_performance.json").read_text())
    r = perf["ratio_navigated_to_raw"]
    text = PAGE.replace("\n", " ")
    assert f"costs {r['median']:.2f} times the other (median of {perf['rounds']} rounds, {r['min']:.2f}-{r['max']:.2f})" \
        in text
    assert f"with {perf['machine']['cores']} cores, {perf['machine']['date']}" in text
    assert r["median"] <= 1.5


def test_the_kernel_sizes_the_cost_paragraph_names():
    """docs/navigation.md §5.5: the prediction's operations (CasADi's count of the generated function) against one
    closed-loop RK4 step's (the manifest's)."""
    from derivation import navigation

    predict = navigation.build_ekf(navigation.kinematic_model())["predict"].n_instructions()
    step = json.loads((REPO / "generated" / "manifest.json").read_text())["variants"]["remedy_bio_ocean"]["functions"][
        "step"]["instructions"]
    assert f"still {round(predict, -3):.0f} operations for the prediction alone" in PAGE.replace("\n", " ")
    assert f"against {step} for one closed-loop RK4 step" in PAGE.replace("\n", " ")
