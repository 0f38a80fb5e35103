"""examples/remus100_study.py: the table of docs/remus100_study.md against its reviewed reference.

The study's twelve runs (about 5 s) against tests/reference/remus100_study.json. Tolerances:
corner and spiral errors 1 % (+1 mm), event times 0.02 s, peak demands 2 %, roll 0.1 deg, time at
the actuator limits 1 s; the outcome exactly. And the claims the docs make of the table.
"""
import importlib.util
import json
from pathlib import Path

import pytest

from auvsim import scenario
from auvsim.campaign import design, spec

REPO = Path(__file__).resolve().parent.parent
REFERENCE = json.loads((REPO / "tests" / "reference" / "remus100_study.json").read_text())["rows"]


def _study():
    spec = importlib.util.spec_from_file_location("remus100_study", REPO / "examples" / "remus100_study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def rows():
    study = _study()
    rows, _ = study.run_cases()
    assert [r["case"] for r in rows] == list(study.CASES) == list(REFERENCE)
    return {r["case"]: r for r in rows}


def _near(got, want, rel, abs_):
    if want is None:
        return got is None
    return got == pytest.approx(want, rel=rel, abs=abs_)


@pytest.mark.slow
@pytest.mark.parametrize("case", list(REFERENCE))
def test_table_against_the_reviewed_reference(rows, case):
    got, want = rows[case], REFERENCE[case]
    assert got["outcome"].split(" at ")[0] == want["outcome"].split(" at ")[0]
    if " at " in want["outcome"]:
        assert float(got["outcome"].split(" at ")[1][:-2]) == pytest.approx(float(want["outcome"].split(" at ")[1][:-2]),
                                                                             abs=0.02)
    assert _near(got["E_max_on_spiral_after_100s"], want["E_max_on_spiral_after_100s"], 0.01, 1e-3)
    for corner, value in want["corner_E_max_m"].items():
        assert _near(got["corner_E_max_m"][corner], value, 0.01, 1e-3), corner
    for axis, value in want["peak_demand"].items():
        assert _near(got["peak_demand"][axis], value, 0.02, 1e-6), axis
    assert _near(got["roll_max_deg"], want["roll_max_deg"], 0.0, 0.1)
    for key in ("rudder_saturated_s", "stern_saturated_s"):
        assert _near(got[key], want[key], 0.0, 1.0), key


@pytest.mark.slow
def test_what_the_docs_say_of_the_table(rows):
    """docs/remus100_study.md §2-6: the claims read off the table."""
    def worst(case, corners="bcdef"):
        return max(rows[case]["corner_E_max_m"][c] for c in corners)

    # the remedied law with unlimited ideal forces meets the paper's 2 m, asking ~90 times the rudder's moment
    assert worst("remedied, forces, paper's limits") < 2.0
    assert rows["remedied, forces, paper's limits"]["peak_demand"]["tau_r"] > 50 * 0.962
    # within what the REMUS can produce, or with its fins, the right-angle corners are missed by metres
    assert worst("remedied, forces, REMUS limits") > 10.0 and worst("remedied, fins") > 20.0
    # rounded corners make it track, every corner within 2 m; retuning k4 halves the largest at b-f
    assert worst("remedied, fins, corners 25 m", "abcdef") < 2.0
    assert worst("remedied, fins, corners 25 m, k4 = 2", "abcdef") < 2.0
    assert worst("remedied, fins, corners 25 m, k4 = 2") < 0.6 * worst("remedied, fins, corners 25 m")
    # with the Munk moments restored the fins lose the vehicle
    assert worst("remedied, fins, corners 25 m, k4 = 2, Munk moments") > 50.0
    # the exact law ends at a decoupling singularity whatever the start
    assert all(rows[c]["outcome"].startswith("decoupling_singularity") for c in rows if c.startswith("exact"))
    # roll stays small with the fins; large only where the ideal forces are unlimited
    assert rows["remedied, fins"]["roll_max_deg"] < 2.0 < rows["remedied, forces, paper's limits"]["roll_max_deg"]


@pytest.mark.parametrize("name, runs", [("remus100_corners", 28), ("remus100_gains", 40)])
def test_the_sweeps_plan_what_the_docs_say(name, runs):
    """docs/remus100_study.md §4-5: the campaigns' runs, and a plant.parameters key reaching the plant."""
    campaign = spec.load(REPO / "examples" / "campaigns" / f"{name}.toml")
    plan = design.plan(campaign)
    assert len(plan.runs) == runs
    scenarios = [scenario.from_dict(design.scenario_table(campaign, run), source=name) for run in plan.runs]
    assert {sc.plant.model for sc in scenarios} == {"remus100"}
    if name == "remus100_gains":
        munk = [sc.plant.remus100_values()["munk_factor"] for sc in scenarios]
        assert sorted(set(munk)) == [0.0, 1.0] and munk.count(1.0) == 20
        assert {tuple(sc.controller.k[i] for i in (1, 3)) for sc in scenarios} == {
            (a, b) for a in (0.1, 0.25, 0.5, 1.0) for b in (0.25, 0.5, 1.0, 2.0, 4.0)}
