"""The campaign's folder: one small file per finished task, consolidated into NetCDF at the end.

Results are written as they arrive, by the coordinating process only (never
several processes writing one HDF5 file), each through a temporary file and
a rename (:func:`auvsim.files.atomic_path`).  A campaign started again with
the same command finds the tasks already written and runs only the others;
since every run is seeded from the campaign file, the consolidated result is
the same as that of an uninterrupted campaign.  The folder remembers which
campaign it holds (a fingerprint of the file's content and of the auvsim
version), and refuses to mix two.

Layout of ``DIR``::

    campaign.json        the fingerprint, the campaign as given, the plan's size
    tasks/task-00012.json  flat metrics of the runs of task 12, as JSON (floats round-trip exactly;
                         trajectories/task-00012.nc for keep = "trajectories")
    campaign.nc          all runs, consolidated (dimension ``run``)
    timings.nc           wall time of every run (kept apart: it is not a result)
"""

from __future__ import annotations

import hashlib
import json
from importlib import metadata
from pathlib import Path

import numpy as np
import xarray as xr

from .. import files
from ..core import metrics, results
from ..exceptions import AuvsimError


class CampaignFolderError(AuvsimError):
    """The output folder holds another campaign's results."""


def fingerprint(campaign):
    """Identity of what a campaign computes: its content, its base scenario and the auvsim version."""
    try:
        version = metadata.version("auvsim")
    except metadata.PackageNotFoundError:
        version = "unknown"
    text = json.dumps({"campaign": campaign.raw, "base": campaign.base_raw, "auvsim": version}, sort_keys=True,
                      default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class Store:
    """The folder of one campaign."""

    def __init__(self, folder, campaign, n_tasks, n_runs):
        self.folder = files.check_folder(folder)
        self.tasks = self.folder / "tasks"
        self.trajectories = self.folder / "trajectories"
        self.fingerprint = fingerprint(campaign)
        header = self.folder / "campaign.json"
        if header.exists():
            try:
                previous = json.loads(header.read_text()).get("fingerprint")
            except ValueError:
                previous = None
            if previous != self.fingerprint:
                raise CampaignFolderError(
                    f"--out {self.folder}: holds the results of another campaign (or of another auvsim version); "
                    "use another folder, or remove this one to start again")
        self.tasks.mkdir(exist_ok=True)
        if campaign.keep == "trajectories":
            self.trajectories.mkdir(exist_ok=True)
        files.write_text_atomic(header, json.dumps(
            {"fingerprint": self.fingerprint, "name": campaign.name, "source": campaign.source,
             "tasks": n_tasks, "runs": n_runs, "campaign": campaign.raw}, indent=1, default=str) + "\n")

    def task_path(self, index, kind="tasks"):
        return getattr(self, kind) / f"task-{index:05d}.{'json' if kind == 'tasks' else 'nc'}"

    def read_task(self, index):
        """The records of a written task (without trajectories), or None if it is missing or unreadable."""
        try:
            return json.loads(self.task_path(index).read_text())["records"]
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def done(self, index, with_trajectories):
        """True if task ``index`` is written (and readable)."""
        if self.read_task(index) is None:
            return False
        if with_trajectories:
            path = self.task_path(index, "trajectories")
            if not path.is_file():
                return False
            try:
                with xr.open_dataset(path, engine="h5netcdf"):
                    pass
            except (OSError, ValueError):
                return False
        return True

    def write_task(self, index, records, corners):
        """Write the metrics (and trajectories) of one task's runs.

        The metrics go to a JSON file (a NetCDF file per task cost about 40 ms per run to write:
        benchmarks/campaigns.py); ``campaign.nc`` is built from all of them at the end.
        """
        kept = [{k: v for k, v in r.items() if k != "trajectory"} for r in records]
        files.write_text_atomic(self.task_path(index), json.dumps({"records": kept}, default=_plain) + "\n")
        if any(r.get("trajectory") is not None for r in records) or self.trajectories.is_dir():
            traj = trajectory_dataset(records)
            if traj is not None:
                with files.atomic_path(self.task_path(index, "trajectories")) as tmp:
                    traj.to_netcdf(tmp, engine="h5netcdf",
                                   encoding={v: dict(results.COMPRESSION) for v in traj.data_vars})

    def consolidate(self, n_tasks, plan, campaign, corners):
        """All tasks in run order, with the design's coordinates; written to campaign.nc and returned."""
        records = []
        for index in range(n_tasks):
            part = self.read_task(index)
            if part is None:
                raise CampaignFolderError(f"{self.task_path(index)}: missing or unreadable; run the campaign again "
                                          "into this folder to redo that task")
            records.extend(part)
        ds = metrics_dataset(sorted(records, key=lambda r: r["run"]), corners)
        timings = ds[["wall_time_s"]]
        ds = ds.drop_vars("wall_time_s")
        add_design_coordinates(ds, plan)
        ds.attrs.update(campaign_attributes(campaign, plan, self.fingerprint))
        with files.atomic_path(self.folder / "campaign.nc") as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf")
        with files.atomic_path(self.folder / "timings.nc") as tmp:
            timings.to_netcdf(tmp, engine="h5netcdf")
        if self.trajectories.is_dir() and campaign.keep == "trajectories":
            traj = [xr.open_dataset(self.task_path(i, "trajectories"), engine="h5netcdf").load()
                    for i in range(n_tasks)]
            joined = xr.concat(traj, dim="run", join="outer").sortby("run")
            with files.atomic_path(self.folder / "trajectories.nc") as tmp:
                joined.to_netcdf(tmp, engine="h5netcdf",
                                 encoding={v: dict(results.COMPRESSION) for v in joined.data_vars})
        return ds


def _plain(value):
    """NumPy scalars as the Python numbers JSON writes (json.dumps' ``default``)."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def metrics_dataset(records, corners):
    """A Dataset (dimension ``run``) of the flat metrics of some runs; failed runs hold NaN and their status."""
    runs = np.array([r["run"] for r in records], dtype=np.int64)
    data = {}
    names = [n for n in metrics.METRIC_INFO if n != "corner_E_max"]
    for name in names:
        units, doc = metrics.METRIC_INFO[name]
        values = [r["metrics"].get(name) if r["metrics"] else None for r in records]
        if name == "event":
            column = np.array(["" if v is None else v for v in values], dtype=object)
        elif name == "completed":
            column = np.array([bool(v) if v is not None else False for v in values], dtype=np.int8)
        else:
            column = np.array([np.nan if v is None else float(v) for v in values], dtype=float)
        data[name] = ("run", column, {"units": units, "long_name": doc})
    corner_values = np.full((len(records), len(corners)), np.nan)
    for i, r in enumerate(records):
        for j, label in enumerate(corners):
            if r["metrics"]:
                corner_values[i, j] = r["metrics"]["corner_E_max"].get(label, np.nan)
    units, doc = metrics.METRIC_INFO["corner_E_max"]
    data["corner_E_max"] = (("run", "corner"), corner_values, {"units": units, "long_name": doc})
    data["status"] = ("run", np.array([r["status"] for r in records], dtype=object),
                      {"long_name": "'ok', or the error that stopped the run before it could start or finish"})
    data["wall_time_s"] = ("run", np.array([r["wall"] for r in records]), {"units": "s", "long_name": "wall time"})
    return xr.Dataset(data, coords={"run": runs, "corner": np.array(list(corners), dtype=object)})


def trajectory_dataset(records):
    """The decimated trajectories of some runs: (run, sample), padded with NaN where a run ended early."""
    kept = [r for r in records if r.get("trajectory") is not None]
    if not kept:
        return None
    n = max(len(r["trajectory"]["time"]) for r in kept)
    names = [k for k in kept[0]["trajectory"] if k != "time"]
    data = {}
    for name in ["time"] + names:
        block = np.full((len(kept), n), np.nan)
        for i, r in enumerate(kept):
            values = np.asarray(r["trajectory"][name], dtype=float)
            block[i, :values.size] = values
        units, doc = results.VARIABLES.get(name, ("s", "simulated time"))
        data[name] = (("run", "sample"), block, {"units": units, "long_name": doc})
    return xr.Dataset(data, coords={"run": np.array([r["run"] for r in kept], dtype=np.int64)})


def add_design_coordinates(ds, plan):
    """The run's condition, setting, seed and every varied, grid and compare value, as coordinates on ``run``."""
    order = [plan.runs[int(r)] for r in ds["run"].values]
    ds.coords["condition"] = ("run", np.array([r.condition for r in order], dtype=np.int64))
    ds.coords["setting"] = ("run", np.array([r.setting for r in order], dtype=np.int64))
    ds.coords["seed"] = ("run", np.array([r.seed for r in order], dtype=np.int64))
    ds.coords["condition"].attrs = {"units": "1", "long_name": "index of the sampled or grid condition"}
    ds.coords["setting"].attrs = {"units": "1", "long_name": "index of the [compare] setting"}
    ds.coords["seed"].attrs = {"units": "1", "long_name": "seed of the run's random processes (SeedSequence child)"}
    names = list(dict.fromkeys(k for r in plan.runs for k in r.coords))
    for name in names:
        values = [r.coords.get(name) for r in order]
        if all(isinstance(v, float) for v in values):
            ds.coords[name] = ("run", np.array(values, dtype=float))
        else:
            ds.coords[name] = ("run", np.array([str(v) for v in values], dtype=object))
        ds.coords[name].attrs = _key_attributes(name)


def _key_attributes(name):
    """Units and description of a varied scenario key (``section.key`` or ``section.key[i]``), from its setting."""
    import dataclasses  # noqa: PLC0415

    from .. import scenario  # noqa: PLC0415

    section, _, key = name.partition(".")
    key = key.split("[")[0]
    classes = [c for c in scenario.SECTIONS if c.SECTION == section]
    tagged = {scenario.ReferenceSettings: scenario.REFERENCE_TYPES, scenario.CurrentSettings: scenario.CURRENT_TYPES}
    classes += [t for c in classes if c in tagged for t in tagged[c].values()]
    for cls in classes:
        for f in dataclasses.fields(cls):
            if f.name == key and "unit" in f.metadata:
                return {"units": f.metadata["unit"] or "1", "long_name": f"{name}: {f.metadata['doc']}"}
    return {"long_name": name}


def campaign_attributes(campaign, plan, fingerprint_text):
    return {
        "title": f"auvsim campaign {campaign.name!r}",
        "campaign": campaign.name,
        "description": campaign.description,
        "source": campaign.source,
        "design": campaign.design,
        "samples": campaign.samples,
        "seed": campaign.seed,
        "conditions": plan.n_conditions,
        "settings": plan.n_settings,
        "settings_json": json.dumps(list(campaign.settings), default=str),
        "varied": json.dumps(list(plan.dimension_names)),
        "keep": campaign.keep,
        "fingerprint": fingerprint_text,
        "campaign_json": json.dumps(campaign.raw, default=str),
        "base_scenario_json": json.dumps(campaign.base_raw, default=str),
    }


def load(folder):
    """The consolidated result of a campaign folder."""
    path = Path(folder) / "campaign.nc"
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()
