"""The campaign store proves what it holds (docs/campaigns.md §1): every stored task names the campaign's
fingerprint, its index and run ids and carries a checksum of its records; a rerun verifies every task,
runs again those that fail and says so; a folder of another campaign is refused with or without
campaign.json; the consolidation never joins a missing or duplicated run."""

import hashlib
import json
import shutil

import pytest
import xarray as xr

from auvsim import campaign
from auvsim.campaign import design, execute, spec, store

from .test_campaign import SMALL


def _load(tmp_path, seed=7, keep=None):
    text = SMALL.format(design="random", samples=4, seed=seed)
    if keep:
        text = text.replace("t_final = 4.0", f't_final = 4.0\nkeep = "{keep}"\nrecord_every = 200')
    path = tmp_path / f"c-{seed}-{keep}.toml"
    path.write_text(text)
    return spec.load(path)


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """An uninterrupted campaign of 8 runs in 3 tasks (3, 3, 2 runs), and its folder."""
    tmp = tmp_path_factory.mktemp("whole")
    c = _load(tmp)
    return c, campaign.run(c, tmp / "out", workers=1, progress=False, log=lambda line: None), tmp / "out"


def _task(folder, index):
    return folder / "tasks" / f"task-{index:05d}.json"


def _rerun(c, folder, monkeypatch):
    """Rerun into ``folder``; return (dataset, the tasks that ran, the lines said)."""
    lines, ran = [], []
    real = execute.run_task

    def counting(payload):
        ran.append([r["run"] for r in payload["runs"]])
        return real(payload)

    monkeypatch.setattr(execute, "run_task", counting)
    ds = campaign.run(c, folder, workers=1, progress=False, log=lines.append)
    monkeypatch.undo()
    return ds, ran, lines


def _tamper_empty(folder):
    _task(folder, 1).write_text('{"records": []}')


def _tamper_copy(folder):
    shutil.copy(_task(folder, 0), _task(folder, 2))


def _tamper_truncate(folder):
    stored = json.loads(_task(folder, 0).read_text())
    stored["records"] = stored["records"][:-1]
    _task(folder, 0).write_text(json.dumps(stored))


def _tamper_value(folder):
    stored = json.loads(_task(folder, 1).read_text())
    stored["records"][0]["metrics"]["E_max"] *= 0.5
    _task(folder, 1).write_text(json.dumps(stored))


def _tamper_bytes(folder):
    _task(folder, 2).write_bytes(_task(folder, 2).read_bytes()[:-40])


@pytest.mark.parametrize("tamper, task, why", [
    (_tamper_empty, 1, "no fingerprint of this campaign"),
    (_tamper_copy, 2, "holds task 0, not task 2"),
    (_tamper_truncate, 0, "holds 2 records for runs 0..2"),
    (_tamper_value, 1, "its records do not match its checksum"),
    (_tamper_bytes, 2, "unreadable"),
])
def test_a_tampered_task_is_run_again_and_the_result_is_the_uninterrupted_one(whole, tmp_path, monkeypatch,
                                                                              tamper, task, why):
    c, ds, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    tamper(copy)
    resumed, ran, lines = _rerun(c, copy, monkeypatch)
    runs = [[0, 1, 2], [3, 4, 5], [6, 7]][task]
    assert ran == [runs]
    assert any("1 stored task failed its checks and is run again" in line and f"task {task}: {why}" in line
               for line in lines), lines
    assert any("2 of 3 tasks are stored and verified" in line for line in lines), lines
    xr.testing.assert_identical(resumed, ds)
    assert resumed.sizes["run"] == 8 and sorted(resumed["run"].values.tolist()) == list(range(8))


def test_a_complete_folder_is_reused_and_says_so(whole, tmp_path, monkeypatch):
    c, ds, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    resumed, ran, lines = _rerun(c, copy, monkeypatch)
    assert ran == [] and lines == [f"resuming {copy}: 3 of 3 tasks are stored and verified; running 0"]
    xr.testing.assert_identical(resumed, ds)


def test_tasks_of_another_campaign_are_refused_without_campaign_json(whole, tmp_path):
    """Deleting campaign.json and changing the seed (7 to 9) must not reuse the old tasks."""
    _, _, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    (copy / "campaign.json").unlink()
    with pytest.raises(store.CampaignFolderError, match="task-00000.json holds a task of another campaign"):
        campaign.run(_load(tmp_path, seed=9), copy, workers=1, progress=False, log=lambda line: None)


def test_a_damaged_campaign_json_is_not_another_campaign(whole, tmp_path, monkeypatch):
    c, ds, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    (copy / "campaign.json").write_text('{"fingerprint": "abc')  # cut short by a full disk
    resumed, ran, _ = _rerun(c, copy, monkeypatch)
    assert ran == []
    xr.testing.assert_identical(resumed, ds)
    assert json.loads((copy / "campaign.json").read_text())["fingerprint"] == ds.attrs["fingerprint"]


def test_the_consolidation_refuses_a_duplicated_run_even_with_a_forged_checksum(whole, tmp_path):
    """A task forged to pass its own checks (fingerprint, index, checksum) but holding another task's runs:
    the store that knows the plan runs it again; one that does not still never consolidates it."""
    c, _, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    stored = json.loads(_task(copy, 0).read_text())
    stored["task"] = 2
    text = json.dumps(stored["records"], sort_keys=True)
    assert stored["checksum"] == hashlib.sha256(text.encode()).hexdigest()  # the checksum is what it says
    _task(copy, 2).write_text(json.dumps(stored))
    plan = design.plan(c)
    tasks = execute.tasks_of(plan, c)
    with store.Store(copy, c, 3, 8, task_runs=[[r.run for r in t] for t in tasks]) as knowing:
        assert knowing.check_task(2) == (None, "holds other run ids")
    with store.Store(copy, c, 3, 8) as blind, pytest.raises(
            store.CampaignFolderError, match=r"hold 9 runs, not the 8 .*more than once: 0, 1, 2; missing: 6, 7"):
        blind.consolidate(3, plan, c, ("b", "c"))


def test_a_folder_in_use_is_refused_and_stale_temporary_files_are_removed(whole, tmp_path):
    c, ds, folder = whole
    copy = tmp_path / "copy"
    shutil.copytree(folder, copy)
    stale = copy / "tasks" / f".task-00001.json.{'0' * 32}.tmp"  # a writer killed by SIGKILL
    stale.write_text("{")
    with store.Store(copy, c, 3, 8):
        assert not stale.exists()
        with pytest.raises(store.CampaignFolderError, match="another auvsim process is running a campaign"):
            campaign.run(c, copy, workers=1, progress=False, log=lambda line: None)
    xr.testing.assert_identical(campaign.run(c, copy, workers=1, progress=False, log=lambda line: None), ds)


def test_trajectories_are_verified_too(tmp_path, monkeypatch):
    c = _load(tmp_path, keep="trajectories")
    folder = tmp_path / "out"
    ds = campaign.run(c, folder, workers=1, progress=False, log=lambda line: None)
    whole = xr.open_dataset(folder / "trajectories.nc", engine="h5netcdf").load()
    traj = folder / "trajectories"
    shutil.copy(traj / "task-00000.nc", traj / "task-00001.nc")  # another task's trajectories
    (traj / "task-00002.nc").write_bytes((traj / "task-00002.nc").read_bytes()[:-100])  # cut short
    resumed, ran, lines = _rerun(c, folder, monkeypatch)
    assert ran == [[3, 4, 5], [6, 7]]
    assert any("2 stored tasks failed their checks" in line and "trajectories" in line for line in lines), lines
    xr.testing.assert_identical(resumed, ds)
    with xr.open_dataset(folder / "trajectories.nc", engine="h5netcdf") as again:
        xr.testing.assert_identical(again.load(), whole)
