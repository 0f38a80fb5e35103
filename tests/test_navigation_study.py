"""docs/navigation.md §6-7 against docs/navigation/study.json (examples/navigation_study.py): the table, and every
number and claim of the text."""

import json
from pathlib import Path

import example_scripts

REPO = Path(__file__).resolve().parent.parent
PAGE = (REPO / "docs" / "navigation.md").read_text()
STUDY = json.loads((REPO / "docs" / "navigation" / "study.json").read_text())["typical"]
ALL = json.loads((REPO / "docs" / "navigation" / "study.json").read_text())


def _script():
    return example_scripts.load("navigation_study")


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


def test_the_sweep_tables_and_their_claims():
    NS = _script()
    sweep, text = ALL["sweep"], _text()
    for bias in ("0.5/0.5", "0/0"):
        assert NS.sweep_table(sweep, bias) in PAGE
    biased = [v for n in sweep["0.5/0.5"].values() for v in n.values()]
    assert f"in more than {100 * max(v['within_2m'] for v in biased):.0f} % of the runs; the median corner errors are " \
           f"{min(v['corner_median'] for v in biased):.2f}-{max(v['corner_median'] for v in biased):.2f} m" in text
    clean = sweep["0/0"]
    holds = {noise: [rate for rate, v in cells.items() if v["within_2m"] == 1.0] for noise, cells in clean.items()}
    rates = list(clean["0.1/0.1"])
    assert holds["0.1/0.1"] == rates                                # "0.1 m ... in every run at every rate"
    assert holds["0.25/0.25"] == [r for r in rates if float(r) >= 1]  # "0.25 m from 1 Hz up"
    assert holds["0.5/0.5"] == holds["1/1"] == ["5"]                 # "0.5 m and 1 m only at 5 Hz"
    assert holds["2/2"] == []
    assert f"in more than {100 * max(v['within_2m'] for v in clean['2/2'].values()):.0f} % of the runs" in text
    early = {(b, n, r) for b in sweep for n, cells in sweep[b].items() for r, v in cells.items() if v["completed"] < 1}
    assert {(n, r) for _, n, r in early} == {("2/2", "0.2"), ("2/2", "0.5")}  # "completion fails last"


def test_the_dvl_loss_table_and_its_claims():
    NS = _script()
    dvl, text = ALL["dvl_loss"], _text()
    assert NS.dvl_loss_table(dvl) in PAGE
    kinematic, model_aided = dvl["kinematic"], dvl["model_aided"]
    assert f"it completes {round(10 * kinematic['paper']['completed'])} of 10 runs" in text
    assert kinematic["paper"]["completed"] < 0.5 and model_aided["paper"]["completed"] == 1.0
    assert f"completes all ten**, at a median corner error of {model_aided['paper']['corner_median']:.2f} m" in text
    for f in ("los_pid", "ilos_pid", "alos_smc"):  # "complete every run with either filter, close to with the DVL"
        for process in (kinematic, model_aided):
            assert process[f]["completed"] == 1.0
            assert abs(process[f]["corner_median"] - STUDY[f]["typical_filter"]["corner_median"]) < 0.3, f


def test_the_dvl_outage_table_and_its_claims():
    NS = _script()
    outage, text = ALL["dvl_outage"], _text()
    assert NS.dvl_outage_table(outage) in PAGE
    assert list(outage) == ["30", "100", "300"]
    assert all(v["runs"] == 10 for n in outage.values() for p in n.values() for v in p.values())
    short, kinematic = outage["30"], {n: outage[n]["kinematic"]["paper"] for n in ("100", "300")}
    assert short["kinematic"]["paper"]["completed"] == short["model_aided"]["paper"]["completed"] == 1.0
    assert f"{round(10 * kinematic['100']['completed'])} of 10 complete with 100 s lost, " \
           f"{round(10 * kinematic['300']['completed'])} of 10 with 300 s" in text
    assert all(v["completed"] < 1.0 for v in kinematic.values())
    assert f"grows to {kinematic['300']['corner_median']:.2f} m" in text
    aided = [outage[n]["model_aided"]["paper"] for n in outage]
    assert all(v["completed"] == 1.0 for v in aided)
    assert f"at {min(v['corner_median'] for v in aided):.2f}-{max(v['corner_median'] for v in aided):.2f} m" in text
    with_dvl = STUDY["paper"]["typical_filter"]["corner_median"]
    assert all(abs(v["corner_median"] - with_dvl) < 0.2 for v in aided)  # "about what it has with the DVL"
    for f in ("los_pid", "ilos_pid", "alos_smc"):
        for n in outage:
            for p in ("kinematic", "model_aided"):
                v = outage[n][p][f]
                assert v["completed"] == 1.0
                assert abs(v["corner_median"] - STUDY[f]["typical_filter"]["corner_median"]) <= 0.3, (f, n, p)


def test_what_is_not_met_quotes_the_data():
    """docs/navigation.md §8: each number of the summary is the data's (consistency.json, study.json, the benchmark)."""
    section = " ".join(PAGE[PAGE.index("## 8."):].split())
    c = json.loads((REPO / "docs" / "navigation" / "consistency.json").read_text())
    k, m = c["kinematic"], c["model_aided"]
    assert f"({k['nees']['mean']:.2f} and {m['nees']['mean']:.2f} of 8)" in section
    assert all(v["nees"]["mean"] < v["nees"]["band"][0] for v in (k, m))
    assert f"velocity NIS ({k['nis']['velocity']['mean']:.2f} of 3)" in section
    assert k["nis"]["velocity"]["mean"] < k["nis"]["velocity"]["band"][0]
    assert f"velocity NIS is {m['nis']['velocity']['mean']:.2f} of 3" in section
    assert f"(e^2/P {m['normalised_error_squared']['theta']:.2f})" in section
    inside = [100 * v["dead_reckoning"]["inside_2_sigma"] for v in (k, m)]
    assert f"{inside[0]:.0f} % and {inside[1]:.0f} % of the runs end inside the 2-sigma ellipse" in section
    for group in ("attitude",):  # inside with either process
        assert all(v["nis"][group]["band"][0] <= v["nis"][group]["mean"] <= v["nis"][group]["band"][1] for v in (k, m))
    for group in ("position", "depth"):  # inside with the model-aided one
        assert m["nis"][group]["band"][0] <= m["nis"][group]["mean"] <= m["nis"][group]["band"][1]
    paper = STUDY["paper"]
    assert f"{paper['typical_filter']['corner_median'] - paper['perfect_corner_error']:.2f} m above perfect " \
           "navigation, not within 0.5 m" in section
    assert f"the median is {paper['unbiased_fix_filter']['corner_median'] - paper['perfect_corner_error']:.2f} m " \
           "above perfect" in section
    cost = json.loads((REPO / "docs" / "navigation_performance.json").read_text())
    assert f"costs {cost['ratio_navigated_to_raw']['median']:.2f} times" in section
    assert cost["ratio_navigated_to_raw"]["median"] <= 1.5 < cost["ratio_model_aided_to_raw"]["median"]
    assert f"costs {cost['ratio_model_aided_to_raw']['median']:.2f} times" in section
    perfect = [STUDY[f]["perfect_corner_error"] for f in ("los_pid", "ilos_pid", "alos_smc")]
    assert min(perfect) > 2.0 and f"by {min(perfect):.2f}-{max(perfect):.2f} m" in section


def test_the_study_has_the_runs_the_page_says():
    from auvsim import campaign  # noqa: PLC0415

    NS = _script()
    n = sum(len(campaign.plan(campaign.load(REPO / "examples" / "campaigns" / f"{name}.toml")).runs)
            for name in NS.CAMPAIGNS)
    assert f"# {n} runs in five campaigns" in PAGE and len(NS.CAMPAIGNS) == 5
