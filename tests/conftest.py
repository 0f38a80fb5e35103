"""Shared fixtures: the exact-law paper scenario and a start exactly on the spiral."""

import math
from pathlib import Path

import pytest

import auvsim

REPO = Path(__file__).resolve().parent.parent
THETA_D_SPIRAL_DEG = -math.degrees(math.atan(0.1))  # theta_d on the spiral: zd' = 0.1, v_t = 1

#: Started on the spiral at (0, 100, 0) with u = 1 m/s, theta = theta_d, no disturbance, no limits.
ON_SPIRAL = {
    "initial": {"position": [0.0, 100.0, 0.0], "velocity": [1.0, 0.0, 0.0, 0.0, 0.0],
                "attitude_deg": [THETA_D_SPIRAL_DEG, 0.0]},
    "disturbance": {"constant": [0.0, 0.0, 0.0, 0.0, 0.0]},
}


@pytest.fixture(scope="session")
def paper_exact():
    return auvsim.load_scenario("paper_exact")


@pytest.fixture(scope="session")
def on_spiral(paper_exact):
    return paper_exact.updated(ON_SPIRAL)


def write_toml(path, text):
    path.write_text(text)
    return path
