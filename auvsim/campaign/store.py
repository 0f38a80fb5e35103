"""The campaign's folder: one small file per finished task, consolidated into NetCDF at the end.

Results are written as they arrive, by the coordinating process only (never
several processes writing one HDF5 file), each through a temporary file and
a rename (:func:`auvsim.files.atomic_path`).  A campaign started again with
the same command finds the tasks already written and runs only the others;
since every run is seeded from the campaign file, the consolidated result is
the same as that of an uninterrupted campaign.  The folder remembers which
campaign it holds (a fingerprint of the file's content and of the auvsim
version), and refuses to mix two.  Every stored task proves what it holds: it names the campaign's
fingerprint, its index and its run ids, and carries a checksum of its records; a rerun verifies
every stored task, runs again those that fail (and says so), refuses the folder when a task is
another campaign's (whether or not ``campaign.json`` is there), and the consolidation never joins a
missing or duplicated run.

Layout of ``DIR``::

    campaign.json        the fingerprint, the campaign as given, the plan's size
    .auvsim-campaign.lock  held by the process running the campaign (a second one is refused)
    tasks/task-00012.json  the fingerprint, the task's index and run ids, the SHA-256 of its records, and
                         the flat metrics of its runs, as JSON (floats round-trip exactly;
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

#: Held by the process that runs a campaign into the folder.
LOCK_NAME = ".auvsim-campaign.lock"


class CampaignFolderError(AuvsimError):
    """The output folder holds another campaign's results, or results that do not prove what they are."""


def _records_text(records):
    """The canonical text of a task's records, whose SHA-256 the task file carries."""
    return json.dumps(records, sort_keys=True, default=_plain)


def _some(ids, shown=8):
    """'0, 1, 2' or '0, 1, ... (12)' or 'none'."""
    if not ids:
        return "none"
    return ", ".join(map(str, ids[:shown])) + (f", ... ({len(ids)})" if len(ids) > shown else "")


def _checksum(records):
    return hashlib.sha256(_records_text(records).encode()).hexdigest()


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

    def __init__(self, folder, campaign, n_tasks, n_runs, task_runs=None):
        self.folder = files.check_folder(folder)
        self._lock = self._take_lock()
        try:
            self._open(campaign, n_tasks, n_runs, task_runs)
        except BaseException:
            self.close()
            raise

    def _take_lock(self):
        """Hold the folder for this process (until :meth:`close` or the process ends, kill -9 included): two
        campaigns running into one folder would overwrite each other's tasks."""
        try:
            return files.exclusive_lock(self.folder / LOCK_NAME)
        except BlockingIOError:
            raise CampaignFolderError(f"--out {self.folder}: another auvsim process is running a campaign into this "
                                      "folder; wait for it, or use another folder") from None

    def close(self):
        """Let the folder go."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def _open(self, campaign, n_tasks, n_runs, task_runs):
        #: the run ids of every task, in order (what each stored task must hold)
        self.task_runs = task_runs
        self.tasks = self.folder / "tasks"
        self.trajectories = self.folder / "trajectories"
        self.fingerprint = fingerprint(campaign)
        header = self.folder / "campaign.json"
        if header.exists():
            try:
                previous = json.loads(header.read_text())
            except (OSError, ValueError):
                previous = None  # damaged: the tasks say whose they are (below), and the header is written again
            if isinstance(previous, dict) and previous.get("fingerprint") != self.fingerprint:
                raise CampaignFolderError(
                    f"--out {self.folder}: holds the results of another campaign (or of another auvsim version); "
                    "use another folder, or remove this one to start again")
        self.tasks.mkdir(exist_ok=True)
        self._refuse_other_campaigns()
        # the folder is ours (locked): temporary files in it are those of a writer that was killed
        for tmp in [*self.folder.glob(".*.tmp"), *self.tasks.glob(".*.tmp"), *self.trajectories.glob(".*.tmp")]:
            if files.TEMPORARY.fullmatch(tmp.name) and tmp.is_file():
                tmp.unlink()
        if campaign.keep == "trajectories":
            self.trajectories.mkdir(exist_ok=True)
        files.write_text_atomic(header, json.dumps(
            {"fingerprint": self.fingerprint, "name": campaign.name, "source": campaign.source,
             "tasks": n_tasks, "runs": n_runs, "campaign": campaign.raw}, indent=1, default=str) + "\n")

    def task_path(self, index, kind="tasks"):
        return getattr(self, kind) / f"task-{index:05d}.{'json' if kind == 'tasks' else 'nc'}"

    def _refuse_other_campaigns(self):
        """Refuse the folder when a stored task names another campaign's fingerprint (``campaign.json`` may be
        gone: the tasks themselves say whose they are)."""
        for path in sorted(self.tasks.glob("task-*.json")):
            try:
                stored = json.loads(path.read_text()).get("fingerprint")
            except (OSError, ValueError, AttributeError):
                continue  # unreadable: verified (and run again) as the campaign's own
            if stored is not None and stored != self.fingerprint:
                raise CampaignFolderError(
                    f"--out {self.folder}: {path.name} holds a task of another campaign (or of another auvsim "
                    "version); use another folder, or remove this one to start again")

    def check_task(self, index):
        """(records, None) of a stored task that proves what it holds, or (None, why not): it must parse, name
        this campaign's fingerprint, its own index and its run ids, and match its checksum."""
        path = self.task_path(index)
        if not path.exists():
            return None, "missing"
        try:
            stored = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            return None, f"unreadable ({type(exc).__name__})"
        if not isinstance(stored, dict) or not isinstance(stored.get("records"), list):
            return None, "not a task file"
        records = stored["records"]
        if stored.get("fingerprint") != self.fingerprint:
            return None, "no fingerprint of this campaign"
        if stored.get("task") != index:
            return None, f"holds task {stored.get('task')!r}, not task {index}"
        runs = list(self.task_runs[index]) if self.task_runs is not None else stored.get("runs")
        if stored.get("runs") != runs:
            return None, "holds other run ids"
        if not all(isinstance(r, dict) for r in records) or [r.get("run") for r in records] != runs:
            return None, f"holds {len(records)} records for runs {runs[0]}..{runs[-1]}" if runs else "no runs"
        if stored.get("checksum") != _checksum(records):
            return None, "its records do not match its checksum"
        return records, None

    def read_task(self, index):
        """The records of a written task that proves what it holds (without trajectories), or None."""
        return self.check_task(index)[0]

    def done(self, index, with_trajectories):
        """True if task ``index`` is written and proves what it holds."""
        records = self.read_task(index)
        if records is None:
            return False
        return not with_trajectories or self._trajectories_ok(index, records)

    def _trajectories_ok(self, index, records):
        """The task's trajectory file names this campaign and task, holds the runs that completed, and its data
        pass their HDF5 checksums (Fletcher-32, read in full)."""
        path = self.task_path(index, "trajectories")
        if not path.is_file():
            return False
        try:
            with xr.open_dataset(path, engine="h5netcdf") as ds:
                ds.load()
                return (ds.attrs.get("fingerprint") == self.fingerprint and int(ds.attrs.get("task", -1)) == index
                        and ds["run"].values.tolist() == [r["run"] for r in records if r["status"] == "ok"])
        except (OSError, ValueError, KeyError, TypeError):
            return False

    def write_task(self, index, records, corners):
        """Write the metrics (and trajectories) of one task's runs.

        The metrics go to a JSON file (a NetCDF file per task cost about 40 ms per run to write:
        benchmarks/campaigns.py); ``campaign.nc`` is built from all of them at the end.
        """
        kept = json.loads(_records_text([{k: v for k, v in r.items() if k != "trajectory"} for r in records]))
        stored = {"fingerprint": self.fingerprint, "task": index, "runs": [r["run"] for r in kept],
                  "checksum": _checksum(kept), "records": kept}
        files.write_text_atomic(self.task_path(index), json.dumps(stored, default=_plain) + "\n")
        if any(r.get("trajectory") is not None for r in records) or self.trajectories.is_dir():
            traj = trajectory_dataset(records)
            if traj is not None:
                traj.attrs.update(fingerprint=self.fingerprint, task=index)
                with files.atomic_path(self.task_path(index, "trajectories")) as tmp:
                    traj.to_netcdf(tmp, engine="h5netcdf",
                                   encoding={v: {**results.COMPRESSION, "fletcher32": True} for v in traj.data_vars})

    def consolidate(self, n_tasks, plan, campaign, corners):
        """All tasks in run order, with the design's coordinates; written to campaign.nc and returned."""
        records = []
        for index in range(n_tasks):
            part, problem = self.check_task(index)
            if part is None:
                raise CampaignFolderError(f"{self.task_path(index)}: {problem}; run the campaign again into this "
                                          "folder to redo that task")
            records.extend(part)
        ids = sorted(r["run"] for r in records)
        if ids != list(range(len(plan.runs))):
            twice = sorted({i for i in ids if ids.count(i) > 1})
            missing = sorted(set(range(len(plan.runs))) - set(ids))
            raise CampaignFolderError(
                f"--out {self.folder}: the tasks hold {len(ids)} runs, not the {len(plan.runs)} of the campaign "
                f"(more than once: {_some(twice)}; missing: {_some(missing)}); it is not consolidated")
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
            n = max(t.sizes["sample"] for t in traj)  # tasks whose runs all ended early hold fewer samples
            traj = [t.pad(sample=(0, n - t.sizes["sample"])) for t in traj]
            joined = xr.concat(traj, dim="run", join="outer").sortby("run")
            joined.attrs = {"fingerprint": self.fingerprint}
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
    per_corner = metrics.CORNER_METRICS
    for name in (n for n in metrics.METRIC_INFO if n not in per_corner):
        units, doc = metrics.METRIC_INFO[name]
        values = [r["metrics"].get(name) if r["metrics"] else None for r in records]
        if name == "event":
            column = np.array(["" if v is None else v for v in values], dtype=object)
        elif name == "completed":
            column = np.array([bool(v) if v is not None else False for v in values], dtype=np.int8)
        else:
            column = np.array([np.nan if v is None else float(v) for v in values], dtype=float)
        data[name] = ("run", column, {"units": units, "long_name": doc})
    for name in per_corner:
        corner_values = np.full((len(records), len(corners)), np.nan)
        for i, r in enumerate(records):
            if r["metrics"] and name in r["metrics"]:
                for j, label in enumerate(corners):
                    corner_values[i, j] = r["metrics"][name].get(label, np.nan)
        units, doc = metrics.METRIC_INFO[name]
        data[name] = (("run", "corner"), corner_values, {"units": units, "long_name": doc})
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
    """The consolidated result of a campaign folder.

    Parameters
    ----------
    folder : str or Path
        The folder a campaign ran into (``out`` of :func:`auvsim.campaign.run`); its ``campaign.nc`` is read
        (fully into memory).  The kept trajectories (``keep = "trajectories"``) are apart, in its
        ``trajectories.nc``.

    Returns
    -------
    xarray.Dataset
        The dataset :func:`auvsim.campaign.run` returned: dimension ``run`` (and ``corner``).

    Raises
    ------
    AuvsimError
        When the folder holds no ``campaign.nc`` (a campaign not run, or not finished, into it), or it cannot
        be read: one line naming the file.
    """
    path = Path(folder) / "campaign.nc"
    if not path.is_file():
        raise AuvsimError(f"{path}: no such file (the folder of a finished campaign holds it; a campaign run again "
                          "into the folder resumes and writes it)")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except OSError as exc:
        raise AuvsimError(f"{path}: cannot be read as a campaign result: {exc}") from None
    if "run" not in ds.dims:
        raise AuvsimError(f"{path}: is not a campaign result (no run dimension: a run's result.nc?)")
    return ds
