"""Shared fixtures: the exact-law paper scenario, the built-in start on the spiral, a short run with corners."""

import math
from pathlib import Path

import fallback_guard
import pytest

import auvsim

REPO = Path(__file__).resolve().parent.parent


def pytest_configure(config):
    """Stop before any test where only the CasADi fallback is there (tests/fallback_guard.py)."""
    message = fallback_guard.refusal(fallback_guard.compiled_error())
    if message:
        pytest.exit(message, returncode=4)
NO_DISTURBANCE = {"disturbance": {"constant": [0.0] * 5}}


@pytest.fixture(scope="session")
def paper_exact():
    return auvsim.load_scenario("paper_exact")


@pytest.fixture(scope="session")
def on_spiral():
    """The built-in ``on_spiral`` start (auvsim/scenario/builtin/on_spiral.toml) without the disturbance."""
    return auvsim.load_scenario("on_spiral").updated(NO_DISTURBANCE)


#: A short scenario with two corners, in the default scenario's law (remedy_bio): 40 s at 1 m/s
#: along a level polyline that turns by 90 deg at t = 15 s and by 45 deg at 30 s.  Without the
#: projection of the estimates (D5), whose switch makes the discrete step discontinuous
#: (docs/tuning.md §2), the run is smooth in the parameters almost everywhere.
SHORT_CORNERS = {
    "scenario": {"name": "short_corners"},
    "controller": {"estimate_bounds": [math.inf] * 3},
    "reference": {"type": "waypoints", "points": [[10.0, 90.0, 10.0], [25.0, 90.0, 10.0], [25.0, 105.0, 10.0],
                                                  [40.0, 120.0, 10.0]], "speed": 1.0, "initial_blend_time": 5.0},
    "initial": {"velocity": [0.5, 0.0, 0.0, 0.0, 0.0]},
    "integrator": {"t_final": 40.0},
}


@pytest.fixture(scope="session")
def short_corners():
    """``paper_remedied``'s law on :data:`SHORT_CORNERS` (the sensitivity and tuning tests)."""
    return auvsim.load_scenario("paper_remedied").updated(SHORT_CORNERS)
