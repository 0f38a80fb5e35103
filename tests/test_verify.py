"""`auvsim verify` runs every check and writes the errata report from their results."""

import re
from pathlib import Path

import pytest

from auvsim.commands import cli, verify
from derivation import crosscheck, layout

REPO = Path(__file__).resolve().parent.parent
REQUIRED = {
    # key: verdict the derivation established (the report must carry these rows)
    "J": "misprint", "eq8": "misprint", "atan2": "misprint", "eq15": "misprint",
    "eq29": "substantive error", "eq52": "substantive error", "eq31": "misprint", "eq35": "misprint",
    "eq37": "misprint", "eq41": "substantive error", "eq43": "substantive error",
    "eq44": "substantive error", "eq45": "misprint", "eq46": "substantive error",
    "m33": "misprint", "units": "misprint", "reference": "misprint", "decoupling": "substantive error",
}


def _verdict_table(text):
    return re.findall(r"^\| (\w+) \| ([^|]+) \| ([^|]+) \| (yes|\*\*NO\*\*) \|$", text, flags=re.M)


@pytest.mark.slow
def test_verify_passes_and_writes_the_report(tmp_path, capsys):
    out = tmp_path / "errata.md"
    status = cli.main(["verify", "--out", str(out), "--no-progress"])
    stdout = capsys.readouterr().out
    assert status == 0, stdout
    assert "FAIL" not in stdout
    text = out.read_text()
    rows = {key: verdict.strip() for key, _, verdict, _ in _verdict_table(text)}
    for key, verdict in REQUIRED.items():
        assert rows.get(key) == verdict, key
    assert "**NO**" not in text and "**FAIL**" not in text
    # every generated variant (and every extra option combination) against its SymPy twin
    expected = [f"CasADi vs SymPy, {v}" for v in layout.GENERATED_VARIANTS]
    expected += [f"CasADi vs SymPy, {v} (not generated)" for v in crosscheck.EXTRA_OPTIONS]
    assert set(layout.GENERATED_VARIANTS) >= {"exact_bio", "exact_linear", "printed_bio", "xu_bio", "filtered_bio",
                                              "remedy_bio", "remedy_linear", "xu_remedy_bio"}
    for name in expected + ["V5-dot along the trajectory", "Eq. (35) along the trajectory",
                            "virtual-control derivatives along trajectories",
                            "navigation filter: process models and Jacobians, CasADi vs SymPy"]:
        assert f"| {name} | pass |" in text, name
    # no timings, so that a second run leaves the committed report unchanged
    passed = int(re.search(r"^All checks: (\d+) passed, 0 failed\.$", text, flags=re.M).group(1))
    # the progress bar's total, known before the checks run, is the number the summary counts
    assert passed == (len(verify._errata_tasks()) + len(verify.crosscheck_variants()) + verify.TRAJECTORY_CHECKS
                      + verify.NAVIGATION_CHECKS)
    assert not re.search(r"S[P]EC", text)  # cites the paper and docs/, not the old sheet
    # the committed report is the one these checks produce
    committed = (REPO / "docs" / "errata.md").read_text()
    assert _verdict_table(committed) == _verdict_table(text), "docs/errata.md is stale: run `auvsim verify`"
    for name in expected:
        assert f"| {name} | pass |" in committed, f"docs/errata.md is stale ({name}): run `auvsim verify`"


def test_the_progress_bar_counts_the_checks_the_summary_counts(tmp_path, monkeypatch):
    """It counted 28 tasks while the summary counted 47 checks (issue 22): each group advances it by its checks."""
    bars = []

    class Bar:
        def __init__(self, total, **kw):
            self.total, self.n = total, 0
            bars.append(self)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def update(self, k):
            self.n += k

    def result(i):
        return verify.CheckResult("g", f"check {i}", True, "pass", {}, 0.0)

    monkeypatch.setattr(verify, "tqdm", Bar)
    monkeypatch.setattr(verify, "_errata_tasks", lambda: [lambda i=i: ({"key": i}, result(i)) for i in range(5)])
    monkeypatch.setattr(verify, "crosscheck_results", lambda n: [result(i) for i in range(len(verify.crosscheck_variants()))])
    monkeypatch.setattr(verify, "trajectory_checks", lambda: [result(i) for i in range(verify.TRAJECTORY_CHECKS)])
    monkeypatch.setattr(verify, "navigation_checks", lambda: [result(i) for i in range(verify.NAVIGATION_CHECKS)])
    monkeypatch.setattr(verify, "_markdown", lambda rows, results: "x\n")
    results, _ = verify.run(out=str(tmp_path / "e.md"), progress=True)
    assert bars[0].total == bars[0].n == len(results) == (5 + len(verify.crosscheck_variants()) + 3
                                                           + verify.NAVIGATION_CHECKS)
