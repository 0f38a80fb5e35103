"""The sensors and the navigation filter on the REMUS 100 (docs/navigation.md §5.7).

Its loop samples the same sensors as the paper's, roll with the AHRS's pitch noise and the roll rate with the
gyros' pitch-rate noise; the law reads the measured (or estimated) state through the same hold flag; the filter,
which holds no roll, passes roll and its rate through. The loop's filter equals the replayed one and the CasADi
backend's (tests/test_navigation_loop.py). Here: the sampling, and the table of the page, recomputed.
"""

import math
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.core import metrics
from auvsim.signals import environment

PAGE = " ".join((Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text().split())
SENSORS = {"sensors": {"enabled": True}}
#: The model-aided process's model error on the REMUS (m/s^2/sqrt(Hz) on u, v, w): the defaults, tuned on the
#: paper's vehicle, and two hundred times them.
MODEL_ERRORS = {"default": None, "200x": (1.0, 0.3, 0.1)}
#: The paper's remedied law with rounded corners (25 m radius: with right angles it misses them by 25 m with
#: perfect navigation already, docs/remus100_study.md), and LOS-PID, on the fins.
SCENARIOS = ("remus100_fins_rounded", "remus100_fins_los_pid")


def test_the_remus_samples_roll_like_pitch():
    sc = auvsim.load_scenario("remus100_fins").updated(SENSORS)
    assert sc.variant == "remus100_fins_remedy_bio"  # the same generated loop as without sensors
    periods = sc.sensors.periods(sc.integrator.h)
    assert periods["phi"] == periods["theta"] == 5 and periods["p"] == periods["q"] == 5
    names = sc.layouts.exo.group_names("noise")
    noise = environment.noise_process(sc.sensors, 1, sc.integrator.h / 2, names)
    white = dict(zip((n[len("noise_"):] for n in names), noise.white))
    assert white["phi"] == white["theta"] == sc.sensors.attitude_std[0] > 0
    assert white["p"] == white["q"] == sc.sensors.rates_std[0] > 0
    # and their biases: the same std and correlation time as pitch's and the pitch rate's
    bias = noise.bias
    order = [n[len("noise_"):] for n in names]
    for n, like in environment.SAMPLED_LIKE.items():
        i, j = order.index(n), order.index(like)
        assert bias.std[i] == bias.std[j] > 0 and bias.a[i] == bias.a[j], n  # a: the decay per row, of tau
    rows = noise.rows(0, np.arange(2000) * sc.integrator.h / 2)
    phi, theta = rows[:, names.index("noise_phi")], rows[:, names.index("noise_theta")]
    assert abs(np.corrcoef(phi, theta)[0, 1]) < 0.1  # independent draws


def test_the_law_reads_the_samples():
    """With the sensors on, what the law reads is the held samples (not the truth), and its command changes."""
    sc = auvsim.load_scenario("remus100_fins").updated({**SENSORS, "integrator": {"t_final": 5.0}})
    ds = auvsim.simulate(sc, record_every=1, progress=False)
    perfect = auvsim.simulate(sc.updated({"sensors": {"enabled": False}}), record_every=1, progress=False)
    for n in ("x", "theta", "phi", "p", "r"):
        error = ds[f"meas_{n}"].values - ds[n].values
        assert np.std(error) > 0, n
        np.testing.assert_array_equal(perfect[f"meas_{n}"].values, perfect[n].values)
    assert np.max(np.abs(ds["tau_r_cmd"].values - perfect["tau_r_cmd"].values)) > 1e-3


def _worst_corner(m):
    values = [m["corner_E_max"][c] for c in "bcdef"]
    return max(values) if m["completed"] else math.nan


def _run(name, changes):
    sc = auvsim.load_scenario(name).updated(changes)
    ds = auvsim.simulate(sc, record_every=5, progress=False)
    flat = metrics.flatten(metrics.compute(ds, sc))
    nees = float(np.nanmean(ds["nees"].values)) if "nees" in ds else math.nan
    return {"corner": _worst_corner(flat), "nav_rms": flat["nav_position_error_rms"], "nees": nees}


def compute_table():
    """{scenario: {navigation: {corner, nav_rms, nees}}}: the table of docs/navigation.md §5.7."""
    out = {}
    for name in SCENARIOS:
        out[name] = {
            "perfect navigation": _run(name, {}),
            "raw samples": _run(name, SENSORS),
            "kinematic filter": _run(name, {**SENSORS, "navigation": {"enabled": True}}),
            **{f"model-aided, model error {k}": _run(name, {**SENSORS, "navigation": {
                "enabled": True, "filter": "model_aided", **({"model_error": list(v)} if v else {})}})
               for k, v in MODEL_ERRORS.items()},
        }
    return out


@pytest.fixture(scope="module")
def table():
    return compute_table()


def test_the_filter_on_the_remus(table):
    for name, rows in table.items():
        assert rows["kinematic filter"]["nav_rms"] < 0.7 * rows["raw samples"]["nav_rms"], name
        assert rows["kinematic filter"]["nees"] < 16.0, name  # 8 measured states: 8 for a consistent filter
        # the defaults, tuned on the paper's vehicle, are far too confident in the controller's model of the REMUS
        assert rows["model-aided, model error default"]["nees"] > 100.0, name
        # consistent only with a model error so large that it is dead reckoning again
        assert rows["model-aided, model error 200x"]["nees"] < 16.0, name
        assert rows["model-aided, model error 200x"]["nav_rms"] < 1.1 * rows["kinematic filter"]["nav_rms"], name


def test_the_page_states_what_the_table_shows(table):
    rounded, los = table["remus100_fins_rounded"], table["remus100_fins_los_pid"]
    kin = rounded["kinematic filter"]
    assert f"misses them by {kin['corner']:.2f} m, against {rounded['perfect navigation']['corner']:.2f} m with " \
           f"perfect navigation and {rounded['raw samples']['corner']:.2f} m on the raw samples" in PAGE
    assert all(3.0 < rows["kinematic filter"]["nees"] < 5.0 for rows in table.values())  # "about half of 8"
    default = [rows["model-aided, model error default"] for rows in (los, rounded)]
    assert f"Its NEES is {default[0]['nees']:.0f} and {default[1]['nees']:.0f}" in PAGE
    rms = sorted(v["nav_rms"] for v in default)
    assert f"walks off by {rms[0]:.0f}-{rms[1]:.0f} m RMS" in PAGE


def test_the_page_holds_the_remus_table(table):
    def cell(v, unit=" m"):
        return "fails" if math.isnan(v) else f"{v:.2f}{unit}"

    for name, rows in table.items():
        for label, r in rows.items():
            nees = "" if math.isnan(r["nees"]) else f"{r['nees']:.1f}"
            row = f"| {name} | {label} | {cell(r['corner'])} | {cell(r['nav_rms'])} | {nees or '-'} |"
            assert row in PAGE, row
