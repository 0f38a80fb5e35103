"""The errata records: every check runs and computes the expected verdict."""
import pytest

from derivation.symbolic import ERRATA, report_markdown, run_checks
from derivation.symbolic import checks_model as cm
from derivation.symbolic import reference as ref_mod

REQUIRED = {"J", "atan2", "eq8", "eq15", "eq29", "eq52", "eq31", "eq35",
            "eq37", "eq41", "eq43", "eq44", "eq45", "eq46", "m33", "units",
            "reference", "decoupling", "eq47", "eq42", "mismatch"}
VERDICTS = {"correct", "misprint", "substantive error"}


@pytest.fixture(scope="module")
def results():
    return run_checks()


def test_records_cover_required_topics():
    keys = [r.key for r in ERRATA]
    assert len(keys) == len(set(keys))
    assert REQUIRED <= set(keys)
    for r in ERRATA:
        assert r.printed and r.derived and r.consequence and callable(r.check)


def test_every_check_reproduces_its_verdict(results):
    bad = [(r["key"], r["verdict"], r["expected"]) for r in results
           if r["verdict"] != r["expected"]]
    assert not bad
    assert all(r["verdict"] in VERDICTS for r in results)


def test_decoupling_numbers(results):
    d = next(r for r in results if r["key"] == "decoupling")["details"]
    assert d["G_first_row_zero"] and d["G_rq_zero"]
    assert d["det_equals_(1-Gqq)(1-Grr)_max_rel_err"] < 1e-9
    assert d["det_on_track_1mps"] == pytest.approx(0.0356, abs=1e-4)
    assert d["u_star=(m22/m11)v_t"] == pytest.approx(265 / 215)
    assert d["det_after_corner_e_psi=+90"] < 0


def test_report_renders(results):
    text = report_markdown(results)
    assert "Eq. (29)" in text and "substantive error" in text
    assert "**NO**" not in text


def test_units_verdict_is_computed(monkeypatch):
    fixed = []
    for name, role, dims, printed in cm.PARAMETER_LIST:
        if isinstance(role, tuple):
            kind, gen, vel = role
            need = (cm._div(gen, cm._div(vel, (0, 0, 1))) if kind == "added"
                    else cm._div(gen, vel, 1 if kind == "lin" else 2))
        else:
            need = dims
        fixed.append((name, role, need, printed))
    monkeypatch.setattr(cm, "PARAMETER_LIST", fixed)
    assert cm.check_units()["verdict"] == "correct"


def test_reference_verdict_is_computed(monkeypatch):
    orig = ref_mod.trajectory_pieces
    monkeypatch.setattr(cm, "trajectory_pieces",
                        lambda variant="corrected": orig("corrected"))
    assert cm.check_reference()["verdict"] == "correct"
