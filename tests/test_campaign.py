"""Campaigns: designs, seeds, executors, resuming, recorded failures, bad files, a real Dask cluster."""

import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import auvsim
from auvsim import campaign
from auvsim.campaign import design, execute, spec, store
from auvsim.commands import cli
from auvsim.core import metrics
from auvsim.exceptions import ScenarioError

SMALL = """
[campaign]
name = "small"
base = "on_spiral"
design = "{design}"
samples = {samples}
seed = {seed}
runs_per_task = 3
t_final = 4.0

[vary."vehicle.m11"]
distribution = "uniform"
scale = "relative"
low = 0.8
high = 1.2

[vary."initial.position"]
distribution = "normal"
scale = "offset"
mean = 0.0
std = [0.5, 0.5, 0.2]

[compare]
"controller.regulator" = ["bio", "linear"]
"""


def _campaign(tmp_path, design_name="random", samples=4, seed=7, text=SMALL):
    path = tmp_path / f"{design_name}-{seed}.toml"
    path.write_text(text.format(design=design_name, samples=samples, seed=seed))
    return spec.load(path)


def _values(plan):
    return np.array([[v for v in r.coords.values() if isinstance(v, float)] for r in plan.runs])


@pytest.mark.parametrize("design_name, samples", [("random", 4), ("lhs", 4), ("sobol", 4), ("saltelli", 4)])
def test_designs_reproduce_with_the_seed_and_differ_with_another(tmp_path, design_name, samples):
    a = design.plan(_campaign(tmp_path, design_name, samples, seed=7))
    b = design.plan(_campaign(tmp_path, design_name, samples, seed=7))
    c = design.plan(_campaign(tmp_path, design_name, samples, seed=8))
    np.testing.assert_array_equal(_values(a), _values(b))
    assert [r.seed for r in a.runs] == [r.seed for r in b.runs]
    assert not np.array_equal(_values(a), _values(c))
    # paired: both settings of a condition share its draws and its seed
    for r0, r1 in zip(a.runs[0::2], a.runs[1::2]):
        assert r0.condition == r1.condition and r0.seed == r1.seed
        assert r0.changes[:-1] == r1.changes[:-1] and r0.coords["controller.regulator"] != r1.coords[
            "controller.regulator"]
    expected = {"random": 4, "lhs": 4, "sobol": 4, "saltelli": 4 * (4 + 2)}[design_name]  # D = 4 varied elements
    assert a.n_conditions == expected and len(a.runs) == 2 * expected


def test_grid_is_a_full_factorial(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\nt_final = 2.0\n[grid]\n"limits.tau_max" = [[500.0, 100.0, '
                    '100.0], [1000.0, 300.0, 300.0]]\n"controller.k" = [[2.0, 0.5, 1.0, 0.5, 0.5], [1.0, 0.5, 1.0, '
                    '0.5, 0.5], [3.0, 0.5, 1.0, 0.5, 0.5]]\n')
    p = design.plan(spec.load(path))
    assert p.n_conditions == 6 and p.n_settings == 1
    assert len({(r.coords["limits.tau_max"], r.coords["controller.k"]) for r in p.runs}) == 6


def test_replicates_repeat_a_condition_with_their_own_seeds(tmp_path):
    path = tmp_path / "rep.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\nt_final = 2.0\nreplicates = 3\n[grid]\n'
                    '"controller.regulator" = ["bio", "linear"]\n')
    p = design.plan(spec.load(path))
    assert p.n_conditions == 6 and len(p.runs) == 6
    assert len({r.seed for r in p.runs}) == 6
    assert [r.coords["controller.regulator"] for r in p.runs] == ["bio"] * 3 + ["linear"] * 3


def test_keys_of_one_tagged_section_are_checked_together(tmp_path):
    # current.speed alone is no key of the base's (still) current; with current.type it is.
    path = tmp_path / "cur.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\nt_final = 2.0\n[grid]\n"current.type" = ["constant"]\n'
                    '"current.speed" = [0.1, 0.3]\n"current.direction_deg" = [0.0, 90.0]\n')
    p = design.plan(spec.load(path))
    assert p.n_conditions == 4
    path.write_text('[campaign]\nbase = "on_spiral"\nsamples = 2\n[vary."current.speed"]\n'
                    'distribution = "uniform"\nlow = 0.1\nhigh = 0.3\n')
    with pytest.raises(ScenarioError, match="set the type in the base scenario"):
        spec.load(path)


EXAMPLE_CAMPAIGNS = sorted((Path(__file__).resolve().parent.parent / "examples" / "campaigns").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLE_CAMPAIGNS, ids=lambda p: p.name)
def test_example_campaigns_load_and_plan(path):
    c = spec.load(path)
    p = design.plan(c)
    assert len(p.runs) == p.n_conditions * p.n_settings > 0
    auvsim.scenario.from_dict(design.scenario_table(c, p.runs[-1]))  # the last run's scenario is valid too


def test_the_on_spiral_example_starts_on_the_reference():
    sc = auvsim.load_scenario(EXAMPLE_CAMPAIGNS[0].parent.parent / "remedied_on_spiral.toml")
    ds, summary = auvsim.core.simulation.simulate_with_metrics(sc.updated({"integrator": {"t_final": 1.0}}))
    assert summary["variant"] == auvsim.load_scenario("paper_remedied").variant
    assert float(ds["E"].values[0]) < 1e-12


def _direct(c, run):
    table = design.scenario_table(c, run)
    ds, summary = auvsim.core.simulation.simulate_with_metrics(auvsim.scenario.from_dict(table))
    return metrics.flatten(summary)


@pytest.mark.parametrize("executor", ["threads", "processes", "dask"])
def test_each_run_equals_simulate_of_its_scenario(tmp_path, executor):
    c = _campaign(tmp_path, samples=3)
    ds = campaign.run(c, tmp_path / f"out-{executor}", executor=executor, workers=2, progress=False)
    p = design.plan(c)
    assert ds.sizes["run"] == len(p.runs) == 6
    for run in p.runs:
        want = _direct(c, run)
        got = ds.sel(run=run.run)
        for name, value in want.items():
            if name in metrics.CORNER_METRICS:  # bitwise, corner by corner
                for label, v in value.items():
                    np.testing.assert_array_equal(float(got[name].sel(corner=label)), v, err_msg=f"{name} {label}")
                continue
            if isinstance(value, str):
                assert str(got[name].values) == value, name
            else:  # bitwise
                np.testing.assert_array_equal(float(got[name].values), float(value), err_msg=name)
        assert got["vehicle.m11"].values == pytest.approx(run.coords["vehicle.m11"])
    assert set(ds["status"].values) == {"ok"}


def test_local_cluster_workers_run_quiet():
    """The LocalCluster that `--executor dask` starts hands its settings to the worker processes (no
    profiler thread), binds 127.0.0.1 only, and gives the caller its own configuration back."""
    import dask

    from auvsim.campaign import execute

    before = dask.config.get("distributed.worker.profile.enabled")
    with execute.local_cluster(1) as client:
        seen = client.run(lambda: __import__("dask").config.get("distributed.worker.profile.enabled"))
        addresses = list(client.scheduler_info()["workers"]) + [client.scheduler.address]
    assert list(seen.values()) == [False]
    assert all(a.startswith("tcp://127.0.0.1:") for a in addresses), addresses
    assert dask.config.get("distributed.worker.profile.enabled") == before


def test_interrupted_then_resumed_equals_uninterrupted(tmp_path, monkeypatch):
    c = _campaign(tmp_path, samples=4)
    whole = campaign.run(c, tmp_path / "whole", workers=1, progress=False)
    calls = {"n": 0}
    real = store.Store.write_task

    def interrupting(self, index, records, corners):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(self, index, records, corners)

    monkeypatch.setattr(store.Store, "write_task", interrupting)
    with pytest.raises(campaign.CampaignInterrupted, match="resumes"):
        campaign.run(c, tmp_path / "part", workers=1, progress=False)
    monkeypatch.undo()
    done = sorted(p.name for p in (tmp_path / "part" / "tasks").iterdir())
    # the finished tasks are kept (the first, and any other that finished whole before the stop: the one whose
    # store was interrupted is not), nothing half-written
    assert "task-00000.json" in done and len(done) < 3
    stored = [int(name[5:10]) for name in done]
    missing = [r for i, task in enumerate(execute.tasks_of(design.plan(c), c)) if i not in stored
               for r in (run.run for run in task)]
    ran = []
    real_task = execute.run_task

    def counting(payload):
        ran.append([r["run"] for r in payload["runs"]])
        return real_task(payload)

    monkeypatch.setattr(execute, "run_task", counting)
    resumed = campaign.run(c, tmp_path / "part", workers=1, progress=False)
    assert sorted(sum(ran, [])) == missing  # only what was missing
    xr.testing.assert_identical(resumed, whole.assign_attrs(resumed.attrs))
    assert resumed.attrs["fingerprint"] == whole.attrs["fingerprint"]
    # the varied keys are coordinates with their units and meaning
    assert whole.coords["vehicle.m11"].attrs["units"] == "kg"
    assert "surge mass" in whole.coords["vehicle.m11"].attrs["long_name"]
    assert whole.coords["initial.position[0]"].attrs["units"] == "m"


def test_a_folder_of_another_campaign_is_refused(tmp_path):
    campaign.run(_campaign(tmp_path, samples=2), tmp_path / "out", workers=1, progress=False)
    with pytest.raises(store.CampaignFolderError, match="another campaign"):
        campaign.run(_campaign(tmp_path, samples=2, seed=99), tmp_path / "out", workers=1, progress=False)


def test_failing_runs_are_recorded_outcomes(tmp_path):
    path = tmp_path / "fail.toml"
    path.write_text('[campaign]\nbase = "paper_exact"\nt_final = 3.0\nruns_per_task = 1\n'
                    '[grid]\n"limits.tau_max" = [[500.0, 100.0, 100.0], [1e9, 1e9, 1e9]]\n'
                    '[compare]\n"events.det_sign_change" = [true, false]\n')
    ds = campaign.run(spec.load(path), tmp_path / "out", workers=2, progress=False)
    events = list(ds["event"].values)
    assert "decoupling_singularity" in events and "" in events or "theta_limit" in events
    ended = ds["completed"].values == 0
    assert ended.any() and np.all(np.isfinite(ds["event_time"].values[ended]))
    assert set(ds["status"].values) == {"ok"}


def test_event_names_survive_consolidation_after_a_task_without_events(tmp_path):
    # the first task completes (empty event), the second ends early: its event name must stay whole
    path = tmp_path / "late.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\nt_final = 2.0\nruns_per_task = 1\n'
                    '[grid]\n"events.theta_limit_deg" = [85.0, 1.0]\n')
    ds = campaign.run(spec.load(path), tmp_path / "out", workers=1, progress=False)
    assert list(ds["event"].values) == ["", "theta_limit"]
    with xr.open_dataset(tmp_path / "out" / "campaign.nc") as stored:
        assert list(stored["event"].values) == ["", "theta_limit"]


def test_a_run_that_raises_is_recorded(tmp_path):
    c = _campaign(tmp_path, samples=2)
    runs = design.plan(c).runs
    payload = execute._payload(c, runs[:2])
    payload["runs"][1]["scenario"]["vehicle"] = {"m11": -1.0}  # invalid: the worker's scenario check refuses it
    records = execute.run_task(payload)
    assert records[0]["status"] == "ok" and records[1]["status"].startswith("error:")
    assert "vehicle.m11" in records[1]["status"] and records[1]["metrics"] is None
    # the task builds its scenarios first: a refused one ahead of a good one changes neither
    payload["runs"].reverse()
    swapped = execute.run_task(payload)
    assert [r["run"] for r in swapped] == [r["run"] for r in reversed(records)]
    assert swapped[0]["status"] == records[1]["status"] and swapped[1]["status"] == "ok"
    assert swapped[1]["metrics"] == records[0]["metrics"]
    alone = execute.run_one(payload["runs"][1]["scenario"], payload["source"], payload["keep"],
                            payload["record_every"])
    assert alone == (records[0]["metrics"], "ok", None)


BAD = {
    "unknown_dotted_key": ('[vary."vehicle.m12"]\ndistribution = "uniform"\nlow = 1.0\nhigh = 2.0\n',
                           'vary."vehicle.m12"', "unknown key 'm12'"),
    "unknown_section": ('[vary."vessel.m11"]\ndistribution = "uniform"\nlow = 1.0\nhigh = 2.0\n',
                        'vary."vessel.m11"', "unknown section"),
    "bad_distribution_parameters": ('[vary."vehicle.m11"]\ndistribution = "uniform"\nlow = 2.0\nhigh = 1.0\n',
                                    'vary."vehicle.m11".high', "above low"),
    "negative_std": ('[vary."vehicle.m11"]\ndistribution = "normal"\nmean = 2.0\nstd = -1.0\n',
                     'vary."vehicle.m11".std', "> 0"),
    "unknown_distribution": ('[vary."vehicle.m11"]\ndistribution = "cauchy"\nlow = 2.0\n',
                             'vary."vehicle.m11".distribution', "uniform, normal"),
    "empty_grid": ('[grid]\n"limits.tau_max" = []\n', 'grid."limits.tau_max"', "non-empty list"),
    "wrong_length_vector": ('[grid]\n"limits.tau_max" = [[500.0, 100.0]]\n', 'grid."limits.tau_max"[0]',
                            "list of 3 numbers"),
    "wrong_length_parameters": ('[vary."initial.position"]\ndistribution = "normal"\nmean = [0.0, 0.0]\nstd = 1.0\n',
                                'vary."initial.position".mean', "2 values for 3"),
    "bad_choice_in_compare": ('[compare]\n"controller.regulator" = ["bio", "neural"]\n',
                              'compare."controller.regulator"[1]', "bio, linear"),
    "sobol_not_power_of_two": ('[campaign]\ndesign = "sobol"\nsamples = 6\n[vary."vehicle.m11"]\n'
                               'distribution = "uniform"\nlow = 200.0\nhigh = 230.0\n', "campaign.samples", "power of 2"),
    "nothing_to_run": ("[campaign]\nname = 'x'\n", "", "nothing to run"),
    "random_without_samples": ('[vary."vehicle.m11"]\ndistribution = "uniform"\nlow = 200.0\nhigh = 230.0\n',
                               "campaign.samples", "missing"),
    "key_twice": ('[campaign]\nsamples = 2\n[vary."vehicle.m11"]\ndistribution = "uniform"\nlow = 200.0\n'
                  'high = 230.0\n[compare]\n"vehicle.m11" = [200.0]\n', "", "more than one"),
    "non_numeric_vary": ('[campaign]\nsamples = 2\n[vary."controller.regulator"]\ndistribution = "uniform"\n'
                         'low = 0.0\nhigh = 1.0\n', 'vary."controller.regulator"', "not numeric"),
    "unknown_plant_parameter": ('[grid]\n"plant.parameters.m11" = [1.0]\n', 'grid."plant.parameters.m11"',
                                "takes a REMUS 100 parameter"),
    "plant_parameter_on_a_paper_base": ('[campaign]\nsamples = 2\n[vary."plant.parameters.munk_factor"]\n'
                                        'distribution = "uniform"\nlow = 0.0\nhigh = 1.0\n',
                                        'vary."plant.parameters.munk_factor"', "takes no [plant.parameters]"),
    "expression_injection": ('[grid]\n"reference.type" = ["expression"]\n"reference.x" = ["__import__(\'os\')"]\n',
                             'grid."reference', "invalid scenario"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_campaign_files_give_one_clear_error(tmp_path, capsys, case):
    text, key, words = BAD[case]
    if "[campaign]" not in text:
        text = '[campaign]\nbase = "on_spiral"\n' + text
    else:
        text = text.replace("[campaign]\n", '[campaign]\nbase = "on_spiral"\n', 1)
    path = tmp_path / f"{case}.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as info:
        spec.load(path)
    message = str(info.value)
    assert message.startswith(str(path)) and key in message and words in message, message
    assert cli.main(["campaign", str(path), "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_real_dask_scheduler_and_workers_on_loopback(tmp_path):
    dask = shutil.which("dask") or str(__import__("pathlib").Path(sys.executable).with_name("dask"))
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", ":0", "--no-show"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(2.0)
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                           "--host", "127.0.0.1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        c = _campaign(tmp_path, samples=2)
        path = tmp_path / "cluster.toml"
        path.write_text(SMALL.format(design="random", samples=2, seed=7))
        status = cli.main(["campaign", str(path), "--out", str(tmp_path / "out"), "--scheduler", address,
                                  "--no-progress"])
        assert status == 0
        ds = campaign.load_result(tmp_path / "out")
        local = campaign.run(c, tmp_path / "local", workers=1, progress=False)
        for name in ("E_max", "tau_u_peak_commanded", "e_r_peak", "completed"):
            np.testing.assert_array_equal(ds[name].values, local[name].values)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_run_files_runs_each_file_into_its_folder(tmp_path):
    """campaign.run_files (the study scripts' loop): each folder/<name>.toml into out/<name>, in order, saying how
    many runs each has; a rerun resumes from the stores."""
    for name, seed in (("first", 7), ("second", 8)):
        (tmp_path / f"{name}.toml").write_text(SMALL.format(design="random", samples=2, seed=seed))
    lines = []
    data = campaign.run_files(tmp_path, ("first", "second"), tmp_path / "out", workers=1, log=lines.append)
    assert list(data) == ["first", "second"]
    assert lines[0] == "first: 4 runs" and "second: 4 runs" in lines
    for name, ds in data.items():
        assert ds.sizes["run"] == 4 and (tmp_path / "out" / name).is_dir()
        direct = campaign.load_result(tmp_path / "out" / name)
        np.testing.assert_array_equal(direct["E_max"].values, ds["E_max"].values)
    assert not np.array_equal(data["first"]["E_max"].values, data["second"]["E_max"].values)
    again = campaign.run_files(tmp_path, ("first",), tmp_path / "out", workers=1, log=lines.append)
    assert any(line.startswith("resuming") for line in lines)
    np.testing.assert_array_equal(again["first"]["E_max"].values, data["first"]["E_max"].values)
