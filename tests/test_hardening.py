"""The hardening pass: no user text runs as code, nothing is lost, nothing explodes.

One test (or a parametrised family) per class of failure found by trying about 150 bad or
extreme inputs; each failed before its fix.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.commands import cli
from auvsim.core import results
from auvsim.exceptions import AuvsimError, ScenarioError
from auvsim.signals import expressions

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"


# --- 1. user text never runs as code ---------------------------------------------
INJECTIONS = {
    "import": "t + 0*__import__('os').system('touch {marker}')",
    "attribute": "t.__class__.__mro__",
    "subscript": "[t][0]",
    "lambda": "(lambda: __import__('os').system('touch {marker}'))()",
    "comprehension": "[__import__('os').system('touch {marker}') for _ in (1,)]",
    "keyword": "sin(x=t)",
    "string": "'touch {marker}'",
    "other_name": "open('{marker}', 'w')",
    "walrus": "(y := t)",
    "starred": "sin(*[t])",
    "dunder_name": "__builtins__",
}


@pytest.mark.parametrize("kind", sorted(INJECTIONS))
def test_expression_text_never_runs(tmp_path, kind):
    marker = tmp_path / "owned"
    text = INJECTIONS[kind].format(marker=marker)
    scenario = tmp_path / "evil.toml"
    scenario.write_text(f'[reference]\ntype = "expression"\nx = "{text}"\ny = "t"\nz = "0"\n'.replace("\\", "/"))
    with pytest.raises(ScenarioError, match="reference.x: .* not allowed|reference.x: .* not a valid"):
        auvsim.load_scenario(scenario)
    with pytest.raises(ScenarioError, match="not allowed|not a valid"):
        auvsim.load_scenario("paper_exact").updated(
            {"reference": {"type": "expression", "x": text, "y": "t", "z": "0"}})
    with pytest.raises(expressions.ExpressionError):
        expressions.parse(text)
    assert not marker.exists()


@pytest.mark.parametrize("text, words", [
    ("t**100", "exponent 100 is beyond"),
    ("2**8**8", "exponent"),
    ("t**t", "exponent that depends on a variable"),
    ("+".join(["t"] * 300), "characters long"),
    ("*".join(["(t+1)"] * 50), "syntax nodes"),
    ("1e400*t", "beyond"),
    ("1/0", "not finite"),
    ("acos(2)*t", "not real"),
    ("atan2(sqrt(-2), t)", "not real"),
    ("t < 1", "a comparison"),
    ("True*t", "literal True"),
    ("1j*t", "literal 1j"),
    ("t // 2", "operator '//'"),
])
def test_expression_size_and_exponents_are_bounded(text, words):
    with pytest.raises(expressions.ExpressionError, match=words.replace("(", r"\(").replace("*", r"\*")):
        expressions.parse(text)


def test_allowed_expressions_parse_and_differentiate():
    import sympy as sp  # noqa: PLC0415

    t = sp.Symbol("t", real=True)
    expr = expressions.parse("100*sin(0.01*t) + atan2(1, 2)**2 - pi*sqrt(t**2 + 1)/exp(-t/50)")
    assert expr.free_symbols == {t}
    assert float(expr.subs(t, 0)) == pytest.approx(math.atan2(1, 2) ** 2 - math.pi)


# --- 2. Ctrl-C: the state and the step count advance together --------------------------
def test_ctrl_c_saves_a_consistent_state_and_exits_130(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvsim", "run", str(EXAMPLES / "helix.toml"), "--t-final", "200000",
         "--record-every", "100", "--out", str(out), "--no-figures", "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    proc.stdout.readline()  # the law line: the simulation starts now
    time.sleep(1.5)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    ds = results.load(out / "result.nc")
    metrics = json.loads((out / "metrics.json").read_text())
    assert ds.attrs["event"] == metrics["event"]["name"] == "interrupted"
    steps = ds.attrs["steps_done"]
    assert 0 < steps < 20_000_000
    t_last = ds["time"].values[-1]
    assert t_last == pytest.approx(steps * 0.01)
    assert metrics["event"]["time"] == pytest.approx(t_last)
    # the saved last state is the state at its time: the same run stopped there by t_final gives it
    # (a state one chunk ahead of its time would be metres away on the helix)
    sc = auvsim.load_scenario(EXAMPLES / "helix.toml").updated({"integrator": {"t_final": float(t_last)}})
    ref = auvsim.simulate(sc, record_every=100)
    assert ref["time"].values[-1] == pytest.approx(t_last)
    for name in ("x", "y", "z", "psi", "u"):
        assert ds[name].values[-1] == pytest.approx(ref[name].values[-1], rel=1e-9, abs=1e-9), name
    assert metrics["tracking"]["E_final"] == pytest.approx(float(ref["E"].values[-1]), rel=1e-6, abs=1e-12)
    assert ds["x"].values[-1] == pytest.approx(metrics["event"]["state"]["x"])


# --- 3. memory and disk ----------------------------------------------------------------
def test_a_record_too_large_is_refused_before_the_run(tmp_path, capsys):
    started = time.perf_counter()
    status = cli.main(["run", str(EXAMPLES / "helix.toml"), "--t-final", "1000000", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 2 and time.perf_counter() - started < 30
    assert "GB of memory (limit 1.0 GB" in err and "--record-every" in err and "Traceback" not in err
    proposal = int(err.split("--record-every ")[1].split(")")[0])
    sc = auvsim.load_scenario(EXAMPLES / "helix.toml").updated({"integrator": {"t_final": 1e6}})
    assert auvsim.core.simulation.record_bytes(sc, proposal) <= sc.output.max_record_mb * 1e6
    assert not (tmp_path / "o" / "result.nc").exists()
    with pytest.raises(auvsim.core.simulation.RecordTooLarge):
        auvsim.simulate(sc)


def test_the_result_file_is_compressed(on_spiral, tmp_path):
    ds = auvsim.simulate(on_spiral.updated({"integrator": {"t_final": 100.0}}))
    raw = sum(ds[n].values.nbytes for n in ds.data_vars)
    size = results.save(ds, tmp_path / "r.nc").stat().st_size
    assert size < 0.7 * raw
    back = results.load(tmp_path / "r.nc")
    np.testing.assert_array_equal(back["x"].values, ds["x"].values)  # lossless


# --- 4. saving is atomic; stale outputs go -------------------------------------------------
def test_a_failed_save_leaves_the_previous_result(tmp_path, monkeypatch, capsys):
    out = tmp_path / "o"
    args = ["run", "on_spiral", "--t-final", "2", "--out", str(out), "--no-progress"]
    assert cli.main(args + ["--csv"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert "result.csv" in before and "path_xy.png" in before

    def killed(*a, **k):
        raise KeyboardInterrupt  # a kill while the file is written

    monkeypatch.setattr(results, "to_csv", killed)
    assert cli.main(args + ["--csv"]) == 130
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before  # nothing changed, nothing half-written
    assert not [p for p in out.iterdir() if p.name.startswith(".auvsim-staging")]
    monkeypatch.undo()
    capsys.readouterr()
    assert cli.main(args + ["--no-figures"]) == 0
    text = capsys.readouterr().out
    left = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert left == ["metrics.json", "result.nc"]
    assert "removed" in text and "path_xy.png" in text and "result.csv" in text


# --- 5. output locations are checked before the work ---------------------------------------
def _read_only_folder(tmp_path):
    if os.geteuid() == 0:
        return Path("/sys")  # read-only even for root
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    return folder


@pytest.mark.parametrize("command", ["run", "reproduce", "verify"])
@pytest.mark.parametrize("where", ["existing_file", "read_only", "under_a_file"])
def test_bad_output_locations_fail_first(tmp_path, capsys, command, where):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    target = {"existing_file": blocker, "read_only": _read_only_folder(tmp_path) / "sub",
              "under_a_file": blocker / "sub"}[where]
    if command == "verify" and where == "existing_file":
        target = tmp_path  # a folder where a file is expected
    args = {"run": ["run", "paper_exact", "--out", str(target), "--no-progress"],
            "reproduce": ["reproduce", "--out", str(target), "--no-progress"],
            "verify": ["verify", "--out", str(target / "errata.md" if where != "existing_file" else target),
                       "--no-progress"]}[command]
    started = time.perf_counter()
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - started < 10  # nothing ran
    assert err.startswith("auvsim: error: --out") and "Traceback" not in err
    assert err.count("\n") == 1


# --- 6. one line, not a traceback or a hang ---------------------------------------------------
@pytest.mark.parametrize("call, words", [
    (lambda sc: auvsim.simulate(sc, chunk_steps=0), "chunk_steps"),
    (lambda sc: auvsim.simulate(sc, record_every=0), "record_every"),
    (lambda sc: auvsim.simulate(sc, record_every=2.7), "record_every"),
    (lambda sc: auvsim.simulate(sc, record_every="3"), "record_every"),
    (lambda sc: auvsim.simulate(sc, record_every=2**63), "record_every"),
    (lambda sc: sc.updated({"integrator": 5}), "integrator: expected a table"),
    (lambda sc: sc.updated({"integrator": {"h": 1e-17}}), "integrator.h"),
    (lambda sc: auvsim.simulate(sc.updated({"integrator": {"h": 1e-8}})), "GB of memory"),
    (lambda sc: sc.updated({"integrator": {"h": 1e-12}}), "at most 1e\\+09 steps"),
    (lambda sc: sc.updated({"output": {"record_every": 2**63}}), "output.record_every"),
    (lambda sc: sc.updated({"output": {"record_every": 2.0}}), "output.record_every"),
    (lambda sc: auvsim.evaluate(sc, 0.0, {**dict(zip(auvsim.STATE_NAMES, sc.initial_state())), "tehta": 0.1}),
     "tehta"),
])
def test_bad_arguments_give_one_clear_error(on_spiral, call, words):
    with pytest.raises(AuvsimError, match=words):
        call(on_spiral.updated({"integrator": {"t_final": 1.0}}))


def test_cli_record_every_beyond_int64(tmp_path, capsys):
    assert cli.main(["run", "on_spiral", "--record-every", str(2**63), "--out", str(tmp_path)]) == 2
    assert "record_every" in capsys.readouterr().err


def test_a_scenario_name_with_mathtext_draws(tmp_path):
    path = tmp_path / "dollar.toml"
    path.write_text('[scenario]\nbase = "on_spiral"\nname = "run $x^2$ and $\\\\alpha"\n[integrator]\nt_final = 2.0\n')
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    assert (tmp_path / "o" / "path_3d.png").stat().st_size > 10_000


# --- 7. nonsense is not success ---------------------------------------------------------------
@pytest.mark.parametrize("changes, key", [
    ({"integrator": {"h": 20.0, "t_final": 10.0}}, "integrator.h"),
    ({"integrator": {"t_final": -5.0}}, "integrator.t_final"),
    ({"integrator": {"t_final": 10.005}}, "integrator.t_final"),
    ({"events": {"theta_limit_deg": 90.0}}, "events.theta_limit_deg"),
])
def test_nonsense_horizons_and_limits_are_rejected(on_spiral, changes, key):
    with pytest.raises(ScenarioError, match=key):
        on_spiral.updated(changes)
    if list(changes.get("integrator", {})) == ["t_final"]:  # the API's override goes the same way
        with pytest.raises(ScenarioError, match=key):
            auvsim.simulate(on_spiral, t_final=changes["integrator"]["t_final"])


def test_whole_number_horizon_message_proposes_both_neighbours(on_spiral):
    with pytest.raises(ScenarioError, match="t_final = 10 or 10.01"):
        on_spiral.updated({"integrator": {"t_final": 10.005}})


def test_tuples_and_numpy_scalars_are_accepted(on_spiral):
    a = on_spiral.updated({"limits": {"tau_max": (500.0, np.float64(100.0), 100)},
                           "controller": {"k": np.array([2.0, 0.5, 1.0, 0.5, 0.5])},
                           "integrator": {"t_final": np.float32(2.0)}})
    assert a.limits.tau_max == (500.0, 100.0, 100.0) and a.integrator.t_final == 2.0
    assert isinstance(a.controller.k, tuple)


def test_model_errors_name_the_model_key(paper_exact):
    with pytest.raises(ScenarioError, match=r"controller\.model\.m11: is -3"):
        paper_exact.updated({"controller": {"model": {"m11": -3.0}}})
    with pytest.raises(ScenarioError, match=r"controller\.model\.m111: unknown key"):
        paper_exact.updated({"controller": {"model": {"m111": 3.0}}})


# --- 8. figures --------------------------------------------------------------------------------
def test_figures_show_the_reference_the_corners_and_no_flat_det(tmp_path):
    from auvsim.outputs import plots  # noqa: PLC0415

    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 1300.0}})
    ds = auvsim.simulate(sc, record_every=10)
    figs = plots.path_figures(ds, sc)
    for name, fig in figs.items():
        ax = fig.axes[0]
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert lines["reference (drawn on top)"].get_zorder() > lines["AUV"].get_zorder(), name
        texts = [t.get_text() for t in ax.texts]
        assert {"a", "b", "c"} <= set("/".join(texts).split("/")) | {t.strip() for t in texts}, (name, texts)
    series = plots.time_figures(ds, sc)
    reg = series["regulation"]
    # no flat det line and no panel holding one sentence (issue 22): three panels, the title says det = 1
    assert len(reg.axes) == 3 and all("det(I - G)" not in [line.get_label() for line in ax.get_lines()]
                                      for ax in reg.axes)
    assert "no implicit loop" in reg.get_suptitle()
    velocities = series["velocities"]  # q apart from r, which hid it
    assert [[line.get_label() for line in ax.get_lines()][:1] for ax in velocities.axes[1:]] == [["q"], ["r"]]
    for fig in series.values():  # corner letters above the panels, legends beside them
        for ax in fig.axes:
            for t in ax.texts:
                if t.get_text() in "abcdef" and t.get_text():
                    assert t.get_position()[1] >= 1.0
            legend = ax.get_legend()
            if legend is not None:
                assert legend.get_bbox_to_anchor().x0 >= ax.get_window_extent().x1 - 1
    for fig in {**figs, **series}.values():
        plots.plt.close(fig)


def test_thousands_of_corners_are_not_labelled_one_by_one():
    from auvsim.outputs import plots  # noqa: PLC0415

    rng = np.random.default_rng(3)
    points = np.cumsum(np.c_[np.full(5000, 2.0), rng.uniform(-1, 1, 5000), np.zeros(5000)], axis=0)
    sc = auvsim.load_scenario("paper_exact").updated({
        "reference": {"type": "waypoints", "points": points.tolist()},
        "initial": {"position": points[0].tolist()}, "integrator": {"t_final": 20.0},
        "events": {"det_threshold": 0.0, "det_sign_change": False}})
    ds = auvsim.simulate(sc)
    figs = {**plots.path_figures(ds, sc), **plots.time_figures(ds, sc)}
    for fig in figs.values():
        assert sum(len(ax.texts) for ax in fig.axes) <= plots.MAX_CORNER_MARKS + 2
        plots.plt.close(fig)
    assert len(sc.trajectory.corners) == 4998


def test_a_step_that_diverges_is_rejected_and_named(paper_exact):
    """The exact law with the decoupling events off throws the pitch past 90 deg in one step; the
    run keeps the last meaningful state (it used to keep theta = 1e25 deg as a 'theta_limit')."""
    sc = paper_exact.updated({"events": {"det_threshold": 0.0, "det_sign_change": False},
                              "integrator": {"t_final": 5.0}})
    for backend in ("compiled", auvsim.core.backend.CasadiBackend()):
        ds = auvsim.simulate(sc, backend=backend)
        assert ds.attrs["event"] == "diverged", ds.attrs["event_message"]
        assert "the step diverged" in ds.attrs["event_message"]
        theta = np.degrees(ds["theta"].values)
        assert np.all(np.abs(theta) < 90.0) and ds["E"].values.max() < 50.0
        assert ds["time"].values[-1] == pytest.approx(0.87)
