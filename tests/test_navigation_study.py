"""docs/navigation.md §7 against docs/navigation/study.json (examples/navigation_study.py): the table, and every
number and claim of the text."""

import importlib.util
import json
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
PAGE = (REPO / "docs" / "navigation.md").read_text()
STUDY = json.loads((REPO / "docs" / "navigation" / "study.json").read_text())


def _script():
    spec = importlib.util.spec_from_file_location("navigation_study", REPO / "examples" / "navigation_study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _text():
    return " ".join(PAGE.split())


def test_the_table_is_the_study():
    assert _script().table(STUDY) in PAGE
    assert all(e[k]["runs"] == 20 for e in STUDY.values() for k in e if isinstance(e[k], dict))


def test_the_claims_hold():
    text = _text()
    paper = STUDY["paper"]
    assert paper["typical_filter"]["completed"] == 1.0 and "completes every run" in text
    assert round(20 * paper["typical_raw"]["completed"]) == 1 and "On the raw samples it completes 1 of 20" in text
    above = paper["typical_filter"]["corner_median"] - paper["perfect_corner_error"]
    assert above > 0.5 and f"{above:.2f} m above perfect navigation's" in text and "it is missed" in text
    unbiased = paper["unbiased_fix_filter"]["corner_median"] - paper["perfect_corner_error"]
    assert unbiased < 0.1 and f"{unbiased:.2f} m above perfect" in text
    baselines = [f for f in STUDY if f != "paper"]
    assert all(STUDY[f]["typical_filter"]["corner_median"] > paper["typical_filter"]["corner_median"] for f in baselines)
    for f in baselines:  # "improves each by about half a metre, and each stays within about 0.5 m of its own perfect"
        e = STUDY[f]
        assert 0.4 <= e["typical_raw"]["corner_median"] - e["typical_filter"]["corner_median"] <= 0.65, f
        assert abs(e["typical_filter"]["corner_median"] - e["perfect_corner_error"] - 0.5) <= 0.1, f
        assert e["typical_filter"]["within_2m"] == 0.0
    assert f"in {100 * paper['typical_filter']['within_2m']:.0f} % of the runs; with a fix without bias, in " \
           f"{100 * paper['unbiased_fix_filter']['within_2m']:.0f} %" in text


def test_the_baselines_page_quotes_the_study():
    page = " ".join((REPO / "docs" / "baselines.md").read_text().split())
    medians = [STUDY[f]["typical_filter"]["corner_median"] for f in ("los_pid", "ilos_pid", "alos_smc")]
    assert round(20 * STUDY["paper"]["typical_filter"]["completed"]) == 20
    assert f"at a median {STUDY['paper']['typical_filter']['corner_median']:.2f} m, against {min(medians):.2f}-" \
           f"{max(medians):.2f} m for the baselines" in page
