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


#: Test modules that derive the SymPy twins, which derivation/symbolic caches in each process
#: (functools.lru_cache): with pytest-xdist (pyproject.toml's addopts, ``--dist loadgroup``) one worker runs
#: them all, in order, so that each design is derived once, as in a single process (else test_verify.py and
#: test_symbolic_baseline.py derive again what test_crosscheck.py has: 93 s and 53 s more, measured).
SYMPY_MODULES = frozenset({
    "test_baselines.py", "test_crosscheck.py", "test_derivation.py", "test_hardening.py", "test_navigation.py",
    "test_remus100.py", "test_symbolic_baseline.py", "test_symbolic_control.py", "test_symbolic_designs.py",
    "test_symbolic_errata.py", "test_symbolic_kinematics.py", "test_symbolic_lyapunov.py", "test_verify.py"})


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook reads the groups (older pytest-xdist reads them there)
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in SYMPY_MODULES:
            item.add_marker(pytest.mark.xdist_group("sympy"))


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
