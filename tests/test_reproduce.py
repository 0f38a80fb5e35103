"""`auvsim reproduce`: figures, claims table, variant table, and a regression on stored values."""

import json
import math
from pathlib import Path

import pytest

from auvsim.commands import reproduce

REFERENCE = json.loads((Path(__file__).parent / "reference" / "reproduce_metrics.json").read_text())["variants"]
FIGURES = [f"fig{n:02d}" for n in range(3, 18)]
VERDICTS = {"reproduced", "not reproduced", "partly"}


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    claims, rows, figures = reproduce.run(out)
    return out, claims, {r["variant"]: r for r in rows}, figures


@pytest.mark.slow
def test_outputs_are_written(reproduction):
    out, claims, rows, figures = reproduction
    names = sorted(p.name for p in figures)
    for prefix in FIGURES:
        assert any(n.startswith(prefix) for n in names), prefix
        assert all(p.stat().st_size > 20_000 for p in figures)
    for name in ("report.md", "claims.json", "variants.md", "variants.json"):
        assert (out / name).stat().st_size > 500
    report = (out / "report.md").read_text()
    assert report.count("\n| ") >= len(claims) + len(rows)


@pytest.mark.slow
def test_claims_table(reproduction):
    _, claims, _, _ = reproduction
    assert len(claims) == 7  # docs/claims.md: corners, errors, velocities, three overshoots, the Xu law
    assert {c["verdict"] for c in claims} <= VERDICTS
    for c in claims:
        assert c["paper"] and c["ours"] and c["evidence"]
    overshoot = [c for c in claims if "overshoot" in c["claim"]]
    assert len(overshoot) == 3
    for c in overshoot:  # both readings are given
        assert "same run" in c["ours"] and "bio vs linear" in c["ours"]


@pytest.mark.slow
def test_default_meets_the_target(reproduction):
    _, _, rows, _ = reproduction
    default = rows[reproduce.DEFAULT]
    assert default["outcome"] == "completes"
    assert default["theta_below_90_deg"]
    assert max(default["corner_E_max_m"][c] for c in "bcdef") <= 2.0
    assert rows["exact"]["outcome"].startswith("decoupling_singularity")


# Tolerances of the regression: corner and spiral errors 1 % (+1 mm), pitch 0.5 deg,
# peak inputs 2 %, time at the limits 0.5 s.
@pytest.mark.slow
@pytest.mark.parametrize("variant", sorted(REFERENCE))
def test_regression_against_stored_reference(reproduction, variant):
    _, _, rows, _ = reproduction
    got, want = rows[variant], REFERENCE[variant]
    assert got["outcome"].split(" at ")[0] == want["outcome"].split(" at ")[0]
    if " at " in want["outcome"]:
        assert float(got["outcome"].split(" at ")[1][:-2]) == pytest.approx(float(want["outcome"].split(" at ")[1][:-2]),
                                                                             abs=0.02)
    for corner, value in want["corner_E_max_m"].items():
        if value is None:
            assert got["corner_E_max_m"][corner] is None
        else:
            assert got["corner_E_max_m"][corner] == pytest.approx(value, rel=0.01, abs=1e-3), corner
    if want["outcome"] == "completes":
        assert got["theta_max_deg"] == pytest.approx(want["theta_max_deg"], abs=0.5)
        for axis, value in want["peak_inputs"].items():
            assert got["peak_inputs"][axis] == pytest.approx(value, rel=0.02), axis
        for axis, value in want["time_at_limits_s"].items():
            assert got["time_at_limits_s"][axis] == pytest.approx(value, abs=0.5), axis
        spiral = want["E_max_on_spiral_after_100s"]
        assert got["E_max_on_spiral_after_100s"] == pytest.approx(spiral, rel=0.01, abs=1e-3)
    assert not math.isnan(got["theta_max_deg"])
