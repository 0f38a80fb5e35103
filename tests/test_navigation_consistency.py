"""The navigation filter's consistency over Monte Carlo runs (docs/navigation.md §5.4).

The page's table and numbers are those of docs/navigation/consistency.json, which
examples/navigation_consistency.py wrote; ten of its hundred runs are rerun here bit for bit (slow), and a
few short runs check, quickly, what the table says of the attitude channel and the NEES.
"""

import json
import re
from pathlib import Path

import example_scripts
import numpy as np
import pytest

import auvsim

REPO = Path(__file__).resolve().parent.parent
PAGE = (REPO / "docs" / "navigation.md").read_text()
STORED = json.loads((REPO / "docs" / "navigation" / "consistency.json").read_text())


def _script():
    return example_scripts.load("navigation_consistency")


def _sentence(text):
    return text.replace("\n  ", " ").replace("\n", " ")


@pytest.mark.parametrize("process", ["kinematic", "model_aided"])
def test_the_page_states_the_stored_result(process):
    NC = _script()
    stored = STORED[process]
    assert NC.table(stored) in PAGE
    dr = stored["dead_reckoning"]
    page = _sentence(PAGE)
    assert f"{process}: at 600 s, {100 * dr['inside_2_sigma']:.0f} % of the runs lie inside their 2-sigma ellipse, " \
        f"with a median error of {dr['error_median']:.2f} m and a median sigma of {dr['sigma_median']:.2f} m" in page
    assert stored["completed"] == stored["runs"] == 100
    assert f"{process}: all 100 runs complete, with a median largest tracking error of {stored['E_max_median']:.2f} m" \
        in page
    ratios = stored["normalised_error_squared"]
    stated = re.search(rf"{process}, the mean of e\^2 / P per state: " + ", ".join(
        rf"{n} (\d+\.\d\d)" for n in NC.STATES), page)
    assert stated, process
    assert [float(v) for v in stated.groups()] == [round(ratios[n], 2) for n in NC.STATES]


def test_the_comparison_of_the_two_processes_states_the_stored_numbers():
    k, m = STORED["kinematic"], STORED["model_aided"]
    page = " ".join(PAGE.split())
    assert f"{m['nis']['velocity']['mean']:.2f} of 3, against {k['nis']['velocity']['mean']:.2f}. " \
           f"Its NEES, {m['nees']['mean']:.2f} of 8, is still below its band" in page
    assert m["nees"]["mean"] < m["nees"]["band"][0]
    for g in ("position", "depth", "attitude"):  # "its position, depth and attitude NIS are inside their bands"
        lo, hi = m["nis"][g]["band"]
        assert lo <= m["nis"][g]["mean"] <= hi, g
    ratios = m["normalised_error_squared"]
    assert [n for n, v in ratios.items() if v > 1] == ["theta"]  # "pitch is now the one state it is surer of"
    assert f"than it should be (e^2 / P of {ratios['theta']:.2f})" in page


@pytest.mark.slow
@pytest.mark.parametrize("process", ["kinematic", "model_aided"])
def test_five_of_the_stored_runs_again_bit_for_bit(process):
    NC = _script()
    for seed, ds in enumerate(NC.runs(5, filter=process)):
        assert NC.run_summary(seed, ds) == STORED[process]["per_run"][seed], (process, seed)


@pytest.mark.parametrize("process", ["kinematic", "model_aided"])
def test_a_few_short_runs_agree_with_the_table(process):
    """Three runs of 200 s: the attitude NIS average inside its band and the NEES below its band's top (neither
    process is overconfident); the velocity's NIS far below 3 with the kinematic process, near it with the
    model-aided one (docs/navigation.md §5.4)."""
    NC = _script()
    nees, attitude, velocity = [], [], []
    for ds in NC.runs(3, t_final=200.0, seed0=500, filter=process):
        nees.append(np.nanmean(ds["nees"].values))
        attitude.append(ds["nis_attitude"].values[~np.isnan(ds["nis_attitude"].values)])
        velocity.append(ds["nis_velocity"].values[~np.isnan(ds["nis_velocity"].values)])
    attitude = np.concatenate(attitude)
    lo, hi = NC.band(len(attitude), 2)
    assert lo <= attitude.mean() <= hi, (attitude.mean(), lo, hi)
    assert np.mean(nees) < NC.band(3, 8)[1]
    velocity = np.concatenate(velocity).mean()
    assert velocity < 0.5 if process == "kinematic" else 2.0 < velocity < 3.1, velocity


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
    import statistics  # noqa: PLC0415

    perf = json.loads((REPO / "docs" / "navigation_performance.json").read_text())
    r, m = perf["ratio_navigated_to_raw"], perf["ratio_model_aided_to_raw"]
    seconds = {k: statistics.median(v) for k, v in perf["seconds"].items()}
    text = _sentence(PAGE)
    assert f"costs {r['median']:.2f} times the other (median of {perf['rounds']} rounds, {r['min']:.2f}-{r['max']:.2f}), " \
        f"{seconds['navigated']:.2f} s against {seconds['raw']:.2f} s" in text
    assert f"with the model-aided process, {m['median']:.2f} times ({m['min']:.2f}-{m['max']:.2f}), " \
        f"{seconds['model_aided']:.2f} s" in text
    assert f"with {perf['machine']['cores']} cores, {perf['machine']['date']}" in text
    assert r["median"] <= 1.5 < m["median"]  # "the kinematic process meets it; the model-aided one does not"


def test_the_kernel_sizes_the_cost_paragraph_names():
    """docs/navigation.md §5.5: the predictions' operations (CasADi's count of the generated functions) against one
    closed-loop RK4 step's (the manifest's)."""
    from derivation import navigation

    counts = [navigation.build_ekf(m)["predict"].n_instructions()
              for m in (navigation.kinematic_model(), navigation.model_aided_model())]
    step = json.loads((REPO / "generated" / "manifest.json").read_text())["variants"]["remedy_bio_ocean"]["functions"][
        "step"]["instructions"]
    assert f"still {round(counts[0], -3):.0f} operations for the kinematic prediction alone, {round(counts[1], -3):.0f} " \
        f"for the model-aided one" in _sentence(PAGE)
    assert f"against {step} for one closed-loop RK4 step" in _sentence(PAGE)
