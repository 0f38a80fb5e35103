"""Property-based: generated ``auvsim tune`` and ``auvsim campaign`` command lines (issue 22).

Every option takes values from its grammar and just outside it (nan, inf, 1e400, negative, empty, a
string, a number where a name goes).  Whatever the command line says, the command ends in one of
three ways: exit 0 with its outputs written, exit 2 with one line on standard error that starts
``auvsim: error:`` or is argparse's usage error, never a traceback, and never nonsense accepted: a
tuning that exits 0 has a finite objective and a tuned scenario that loads.
"""

import json
import math

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, event, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import auvsim  # noqa: E402
from auvsim.commands import cli  # noqa: E402
from auvsim.tune import objectives  # noqa: E402

NUMBERS = st.sampled_from(["0", "1", "2", "8", "-1", "0.5", "1e-9", "1e308", "1e400", "nan", "inf", "-inf", "", "x",
                           "1,2", "64", "65", "3.5"])
NAMES = st.sampled_from(["k1", "k2", "A_u", "c_u", "kx", "", "k1,k1", "D_q", "plant_m11", "k1,k2", " k1 ", "1"])
TERMS = st.sampled_from(list(objectives.TERMS) + ["track", "", "tracking;rm", "__import__"])


@st.composite
def objective_texts(draw):
    parts = draw(st.lists(st.tuples(TERMS, st.one_of(st.none(), NUMBERS)), min_size=1, max_size=3))
    return ",".join(name if weight is None else f"{name}={weight}" for name, weight in parts)


@st.composite
def bounds_texts(draw):
    name = draw(NAMES)
    return draw(st.sampled_from(["", f"{name}=0.5:8", f"{name}=8:0.5", f"{name}=0:1e999", f"{name}=nan:1",
                                 f"{name}=1", f"{name}=a:b", "=1:2", f"{name}=1:2,{name}=1:3"]))


OPTIONS = {
    "--objective": objective_texts(), "--bounds": bounds_texts(), "--maxiter": NUMBERS, "--ftol": NUMBERS,
    "--p-norm": NUMBERS, "--lse-beta": NUMBERS, "--det-margin": NUMBERS, "--threads": NUMBERS,
    "--validation-seed": NUMBERS, "--gradient": st.sampled_from(["forward", "adjoint", "reverse", ""]),
}


def _one_line_or_usage(err):
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err, err
    assert lines and (lines[-1].startswith("auvsim: error: ") or lines[-1].startswith("auvsim tune: error:")
                      or lines[-1].startswith("auvsim campaign: error:")), err


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                HealthCheck.too_slow])
@given(params=NAMES, chosen=st.dictionaries(st.sampled_from(sorted(OPTIONS)), st.just(None), max_size=5),
       data=st.data())
def test_generated_tune_command_lines_end_cleanly(tmp_path_factory, capsys, params, chosen, data):
    out = tmp_path_factory.mktemp("tune") / "out"
    argv = ["tune", "on_spiral", "--params", params, "--t-final", "3", "--out", str(out)]
    for option in chosen:
        argv += [option, data.draw(OPTIONS[option], label=option)]
    if "--maxiter" not in chosen:
        argv += ["--maxiter", "1"]
    if "--objective" not in chosen:  # on_spiral's 3 s reach no corner: the default corner_pnorm is refused
        argv += ["--objective", "tracking"]
    try:
        status = cli.main(argv)
    except SystemExit as exc:  # argparse: a value that is not a number where one goes
        status = exc.code
    captured = capsys.readouterr()
    event(f"exit {status}")
    assert status in (0, 2), (argv, captured.err)
    if status == 2:
        _one_line_or_usage(captured.err)
        return
    history = json.loads((out / "history.json").read_text())
    assert all(math.isfinite(h["value"]) for h in history["history"]), argv
    assert auvsim.load_scenario(out / "tuned.toml").name.endswith("_tuned")


CAMPAIGN_KEYS = {
    "design": st.sampled_from(['"random"', '"lhs"', '"sobol"', '"saltelli"', '"grid"', '"nope"', "1"]),
    "samples": NUMBERS, "seed": NUMBERS, "runs_per_task": NUMBERS, "replicates": NUMBERS,
    "t_final": st.sampled_from(["2.0", "0", "-1", "1e400", "nan", '"x"']),
    "keep": st.sampled_from(['"metrics"', '"trajectories"', '"all"']),
    "record_every": NUMBERS,
}
VARY = st.sampled_from([
    '[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\nlow = 0.9\nhigh = 1.1\n',
    '[vary."vehicle.m11"]\ndistribution = "normal"\nscale = "relative"\nmean = 1.0\nstd = nan\n',
    '[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\nlow = 1.1\nhigh = 0.9\n',
    '[vary."vehicle.nothing"]\ndistribution = "uniform"\nlow = 0.9\nhigh = 1.1\n',
    '[vary."initial.position"]\ndistribution = "normal"\nscale = "offset"\nmean = 0.0\nstd = [0.5, 0.5]\n',
    '[grid]\n"controller.k4" = [1.0, 2.0]\n',
    '[grid]\n"controller.k4" = []\n',
    "",
])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                HealthCheck.too_slow])
@given(keys=st.dictionaries(st.sampled_from(sorted(CAMPAIGN_KEYS)), st.just(None), max_size=6), vary=VARY,
       workers=st.sampled_from(["1", "2", "0", "-1", "x"]),
       executor=st.sampled_from(["threads", "processes", "gpu"]), data=st.data())
def test_generated_campaign_command_lines_end_cleanly(tmp_path_factory, capsys, keys, vary, workers, executor, data):
    folder = tmp_path_factory.mktemp("campaign")
    lines = ["[campaign]", 'base = "on_spiral"']
    values = {key: data.draw(CAMPAIGN_KEYS[key], label=key) for key in keys}
    values.setdefault("samples", "2")
    values.setdefault("t_final", "2.0")
    if "design" not in values:
        values["design"] = '"grid"' if vary.startswith("[grid]") else '"random"'
    for key, value in values.items():
        lines.append(f"{key} = {value}" if value != "" else f"{key} = ''")
    path = folder / "c.toml"
    path.write_text("\n".join(lines) + "\n" + vary)
    argv = ["campaign", str(path), "--out", str(folder / "out"), "--workers", workers, "--executor", executor,
            "--no-progress"]
    try:
        status = cli.main(argv)
    except SystemExit as exc:
        status = exc.code
    captured = capsys.readouterr()
    event(f"exit {status}")
    assert status in (0, 2), (path.read_text(), argv, captured.err)
    if status == 2:
        _one_line_or_usage(captured.err)
        return
    ds = auvsim.campaign.load_result(folder / "out")
    assert ds.sizes["run"] >= 1 and len(set(ds["run"].values.tolist())) == ds.sizes["run"]
