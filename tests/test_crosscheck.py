"""Every generated variant against its SymPy twin, at random points (fast).

``derivation.crosscheck`` builds the CasADi closed loop of each variant in
process from ``derivation/`` (no regeneration) and compares every recorded
output, the full G and the right-hand side over all states with the
independent SymPy derivation of the same options (docs/law.md §9,
docs/default_scenario.md §3; the REMUS 100 family: docs/remus100.md,
``derivation/symbolic/remus100_closed_loop.py``; the baselines: docs/baselines.md,
``derivation/symbolic/baseline.py``), relative 1e-10.
"""
import dataclasses
import zlib

import numpy as np
import pytest

from derivation import crosscheck, layout
from derivation import symbolic as sym
from derivation.controller import LAW_OPTION_VALUES, LawOptions
from derivation.symbolic.baseline import NAN_OUTPUTS, BaselineDesign
from derivation.symbolic.remus100_closed_loop import Remus100Design

RTOL = 1e-10
POINTS = 100
CHECKED = tuple(layout.GENERATED_VARIANTS) + tuple(crosscheck.EXTRA_OPTIONS)


def test_every_generated_variant_has_a_sympy_twin():
    twins = {name: crosscheck.twin(name) for name in layout.GENERATED_VARIANTS}
    for name, d in twins.items():
        options = crosscheck.variant_options(name)
        law = d
        if options.plant == "remus100":
            assert isinstance(d, Remus100Design), name
            law = d.law
        assert isinstance(law, sym.Design if options.family == "paper" else BaselineDesign), name
    # distinct options, distinct twins: the mapping loses nothing
    assert len(set(twins.values())) == len(twins)


def test_every_option_value_has_a_twin():
    for name, values in LAW_OPTION_VALUES.items():
        plant = {"plant": "remus100"} if name == "inputs" else {}  # the paper's vehicle has forces only
        fins = {"plant": "remus100", "inputs": "fins"}  # pvs_autopilots commands the REMUS's fins only
        designs = {crosscheck.sympy_design(LawOptions(**{name: v, **(fins if v == "pvs_autopilots" else plant)}))
                   for v in values}
        assert len(designs) == len(values), name
    assert crosscheck.sympy_design(LawOptions()) == sym.Design()  # the paper's, corrected


def test_an_option_or_value_without_a_twin_is_refused(monkeypatch):
    @dataclasses.dataclass(frozen=True)
    class Extended(LawOptions):
        new_option: str = "something"

    with pytest.raises(crosscheck.NoTwin, match="new_option"):
        crosscheck.sympy_design(Extended())
    twins = dict(crosscheck.OPTION_TWINS)
    twins["regulator"] = ("regulator", {"bio": "bio"})
    monkeypatch.setattr(crosscheck, "OPTION_TWINS", twins)
    with pytest.raises(crosscheck.NoTwin, match="regulator"):
        crosscheck.sympy_design(LawOptions(regulator="linear"))


def test_twins_of_the_remedy():
    """remedy_bio, the default of `auvsim run`, is docs/default_scenario.md D1-D4."""
    assert crosscheck.twin("remedy_bio") == sym.Design(
        family="corrected", regulator="bio", derivatives="filtered", rate_error="virtual",
        position_lyapunov="sqrt", feedforward=False, velocity_limit=True)
    assert crosscheck.twin("xu_remedy_bio").family == "xu"
    # the REMUS 100 variants: the same laws on the six-DOF plant
    # the law of the paper's loop with sensors ("_ocean": it reads them where they are on)
    assert crosscheck.twin("remus100_remedy_bio") == Remus100Design(law=crosscheck.twin("remedy_bio_ocean"),
                                                                    inputs="forces")
    assert crosscheck.twin("remus100_fins_exact_bio") == Remus100Design(law=crosscheck.twin("exact_bio_ocean"),
                                                                        inputs="fins")


def test_twins_of_the_baselines():
    """A baseline's twin is its family and loop (docs/baselines.md), on the REMUS 100 too."""
    for family in ("los_pid", "ilos_pid", "alos_smc"):
        assert crosscheck.twin(family) == BaselineDesign(family=family)
        assert crosscheck.twin(f"{family}_ocean") == BaselineDesign(family=family, environment="ocean")
        # the REMUS loop's law reads the sensors where they are on: the twin's "ocean"
        assert crosscheck.twin(f"remus100_fins_{family}") == Remus100Design(
            law=BaselineDesign(family=family, environment="ocean"), inputs="fins")


def test_only_outputs_a_baseline_lacks_may_be_nan_on_both_sides():
    a, b = np.array([np.nan, 1.0]), np.array([np.nan, 1.0])
    assert crosscheck.relative_error(a, b, both_nan=True) == 0.0
    assert crosscheck.relative_error(a, b) == np.inf  # NaN counts as inf elsewhere
    assert crosscheck.relative_error(a, np.array([0.0, 1.0]), both_nan=True) == np.inf  # NaN on one side only
    assert set(NAN_OUTPUTS) <= set(layout.OUTPUT_NAMES)


@pytest.mark.parametrize("variant", CHECKED)
def test_casadi_matches_sympy(variant):
    r = crosscheck.compare(variant, n=POINTS, seed=zlib.crc32(variant.encode()) % 1000)
    bad = {k: f"{v:.1e}" for k, v in r["errors"].items() if not v < RTOL}
    assert not bad, f"{variant}: CasADi and SymPy differ (relative, worst per quantity): {bad}"
    assert r["points"] >= 0.9 * POINTS, r
    # every recorded output and every state's derivative was compared
    vectors = layout.FAMILY_LAYOUTS[crosscheck.variant_options(variant).plant]
    assert set(vectors["output"].names) <= set(r["errors"])
    assert {f"x_dot[{g}]" for g in crosscheck.STATE_GROUPS} <= set(r["errors"])
    c = r["coverage"]
    assert c["negative v, w, q, r"] >= 0.3 * POINTS
    assert c["max |pitch| deg"] > 75
    assert c["B != D"] == POINTS
    assert c["saturated inputs (not held)"] > 0 and c["held points"] > 0
    assert min(c["finite / infinite vmax"]) > 0
    if crosscheck.variant_options(variant).family == "paper":
        assert c["projected estimates"] > 0
    else:  # a baseline: both branches of the anti-windup and of the heading's wrap (docs/baselines.md §2.4)
        assert min(c["stopped integrators"], c["running integrators"], c["wrapped heading errors"]) > 0, c
    if "saturated actuators" in c:  # the REMUS 100: every branch of the allocation and the actuators
        assert min(c["saturated actuators"], c["unsaturated actuators"], c["reversing shaft"],
                   c["below the speed floor"]) > 0, c


def test_sample_spans_the_state():
    point = crosscheck.sample(crosscheck.variant_options("remedy_bio"), POINTS, seed=3)
    for name in ("u", "v", "w", "q", "r", "S_u", "what_q", "xf_q", "xf_q_dot", "xf_r", "xf_r_dot"):
        assert point[name].min() < 0 < point[name].max(), name
    assert np.degrees(point["theta"]).min() < -75 and np.degrees(point["theta"]).max() > 75
    assert np.all(np.hypot(point["x_d1"], point["y_d1"]) > 0)  # v_t > 0
    for name in ("what_max_u", "virtual_velocity_max", "tau_max_r"):
        assert np.isinf(point[name]).any() and np.isfinite(point[name]).any(), name
    assert np.any(point["plant_m11"] != point["m11"])
