"""The water current's estimate (docs/navigation.md §2, §5.7): the model-aided filter converges to a constant
current within its own covariance; the kinematic one, which no measurement links to the current, keeps its prior.
"""

from pathlib import Path

import numpy as np
import pytest

import auvsim

SEEDS = (1, 2, 3)
#: Speed (m/s) and the direction the water flows towards (deg from north).
CURRENT = (0.2, 60.0)
#: The estimate is judged from here on (s): the prior's 0.5 m/s has shrunk by then.
SETTLED_S = 60.0


def _run(seed, process, t_final=1600.0):
    speed, direction = CURRENT
    sc = auvsim.load_scenario("paper_remedied_navigated").updated({
        "navigation": {"filter": process}, "current": {"type": "constant", "speed": speed, "direction_deg": direction},
        "integrator": {"t_final": t_final}, "scenario": {"seed": seed}})
    ds = auvsim.simulate(sc, record_every=5, progress=False)  # every filter instant
    assert ds.attrs["completed"]
    return ds


def _errors(ds):
    error = np.stack([ds["nav_c_n"].values - ds["current_n"].values, ds["nav_c_e"].values - ds["current_e"].values])
    sigma = np.sqrt(np.stack([ds["nav_var_c_n"].values, ds["nav_var_c_e"].values]))
    return error, sigma, ds["time"].values >= SETTLED_S


@pytest.fixture(scope="module")
def model_aided():
    out = {}
    for seed in SEEDS:
        error, sigma, settled = _errors(_run(seed, "model_aided"))
        out[seed] = {"inside": float(np.mean(np.all(np.abs(error) <= 3 * sigma, axis=0)[settled])),
                     "worst": float(np.max(np.abs(error[:, settled]))), "sigma": float(np.max(sigma[:, settled])),
                     "normalised": float(np.mean((error[:, settled] / sigma[:, settled]) ** 2))}
    return out


def test_the_model_aided_filter_converges_to_a_constant_current(model_aided):
    for seed, r in model_aided.items():
        assert r["sigma"] < 0.005, seed  # from the prior's 0.5 m/s to under 5 mm/s
        assert r["worst"] < 0.02, seed
        assert r["inside"] > 0.9, seed  # within its own 3 sigma
        assert 0.5 < r["normalised"] < 2.5, seed  # e^2 / P per component, 1 for a consistent filter


def test_the_page_states_the_current_convergence(model_aided):
    text = " ".join((Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text().split())
    inside = [r["inside"] for r in model_aided.values()]
    normalised = [r["normalised"] for r in model_aided.values()]
    sentence = (f"its 1-sigma is at most {1000 * max(r['sigma'] for r in model_aided.values()):.1f} mm/s, its error "
                f"at most {1000 * max(r['worst'] for r in model_aided.values()):.1f} mm/s; "
                f"{100 * min(inside):.1f}-{100 * max(inside):.1f} % of the instants lie inside the 3-sigma "
                f"band of both components, and e^2/P averages {min(normalised):.2f}-{max(normalised):.2f}")
    assert sentence in text


def test_the_kinematic_filter_keeps_its_prior_on_the_current():
    ds = _run(1, "kinematic", t_final=200.0)
    error, sigma, settled = _errors(ds)
    speed, direction = CURRENT
    truth = speed * np.array([np.cos(np.radians(direction)), np.sin(np.radians(direction))])
    np.testing.assert_allclose(error[:, -1], -truth, atol=1e-12)  # the estimate stays at the prior's zero
    assert np.all(sigma[:, -1] >= 0.5)  # and its variance only grows (the current's random walk)
