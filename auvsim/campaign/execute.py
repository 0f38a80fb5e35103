"""Running a campaign: tasks of runs on threads, processes or a Dask cluster, resumable.

Tasks carry only small picklable data (each run's scenario table and seed),
never extension handles; a worker builds the scenario and runs it with the
compiled extension it imports itself.  Runs are grouped into tasks of
``runs_per_task`` so that scheduling costs little next to the simulation.
A run that raises or ends with an event is a recorded outcome (``status``,
``event``), not a crash of the campaign.

Executors (:func:`run`):

``"threads"``
    a thread pool; the rollout releases the GIL, so threads scale.
``"processes"``
    a pool of ``spawn``-ed processes.
``"dask"``
    Dask distributed: ``scheduler="tcp://host:port"`` connects to a running
    cluster (on SLURM or Kubernetes, start it with dask-jobqueue or
    dask-kubernetes; the campaign file does not change); without an address a
    ``LocalCluster`` of ``workers`` processes on 127.0.0.1 (:func:`local_cluster`).
an ``concurrent.futures.Executor``
    anything with ``submit`` returning futures.
"""

from __future__ import annotations

import contextlib
import os
import time
from concurrent.futures import (
    FIRST_COMPLETED,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from multiprocessing import get_context

from tqdm import tqdm

from ..exceptions import ArgumentError, AuvsimError
from . import design as campaign_design
from . import store as campaign_store

EXECUTORS = ("threads", "processes", "dask")

#: Dask settings of the LocalCluster that :func:`local_cluster` starts.  By default every worker runs a
#: statistical profiler (a thread that takes the GIL every 10 ms to sample the task's stack), and the
#: workers, nannies and scheduler wake every 20 ms to time their event loops and every 100-500 ms to
#: sample memory and CPU.  On 2 cores that work is taken from the runs: a 200-run campaign ran 4-8 %
#: faster without it, in 3 alternating pairs (docs/campaigns.md §2).  Workers keep a memory check,
#: once a second.
QUIET_DASK = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
}
#: Recorded variables kept per run when a campaign keeps trajectories.
TRAJECTORY_VARIABLES = ("x", "y", "z", "theta", "psi", "u", "v", "w", "q", "r", "x_d", "y_d", "z_d", "E",
                        "tau_u", "tau_q", "tau_r", "tau_u_cmd", "tau_q_cmd", "tau_r_cmd", "e_u", "e_q", "e_r",
                        "S_u", "S_q", "S_r")


class CampaignInterrupted(AuvsimError):
    """The campaign was interrupted; what finished is saved and a rerun resumes it."""


def _failure(exc):
    """The recorded status of a run that raised: a user error by its message, anything else with its type."""
    return f"error: {exc}" if isinstance(exc, AuvsimError) else f"error: {type(exc).__name__}: {exc}"


def build_scenario(table, source):
    """(the scenario of one run's table, None), or (None, the status of the error that refused it)."""
    from .. import scenario  # noqa: PLC0415

    try:
        return scenario.from_dict(table, source=source), None
    except Exception as exc:  # noqa: BLE001  (a run that raises is an outcome of the campaign, recorded)
        return None, _failure(exc)


def run_one(table, source, keep, record_every, built=None):
    """Run one scenario table; return (flat metrics or None, status, trajectory or None).

    ``built`` is :func:`build_scenario`'s result for the table, when the caller built it already.
    """
    from ..core import metrics, simulation  # noqa: PLC0415

    sc, error = build_scenario(table, source) if built is None else built
    if error is not None:
        return None, error, None
    try:
        if keep == "trajectories":
            ds, summary = simulation.simulate_with_metrics(sc, record_every=record_every, progress=False)
        else:  # the monitor gives the metrics of every step: no dataset, nothing recorded between the ends
            ds, summary = None, simulation.simulate_metrics(sc)
    except Exception as exc:  # noqa: BLE001  (a run that raises is an outcome of the campaign, recorded)
        return None, _failure(exc), None
    trajectory = None
    if keep == "trajectories":
        trajectory = {"time": ds["time"].values.tolist(),
                      **{n: ds[n].values.tolist() for n in TRAJECTORY_VARIABLES if n in ds}}
    return metrics.flatten(summary), "ok", trajectory


def run_task(payload):
    """Run the runs of one task (a top-level function: it is pickled to workers).

    The task's scenarios are built first, one after the other, then run: Python code that follows
    a long rollout finds the caches cold (the rollout streams the reference jet through them), and
    building the scenarios together saves about 0.5 ms a run (docs/campaigns.md §2).  A run's
    ``wall`` is its build and its run.
    """
    source = payload["source"]
    built = []
    for item in payload["runs"]:
        started = time.perf_counter()
        built.append((build_scenario(item["scenario"], source), time.perf_counter() - started))
    records = []
    for item, (scenario_or_failure, build_s) in zip(payload["runs"], built):
        started = time.perf_counter()
        flat, status, trajectory = run_one(item["scenario"], source, payload["keep"], payload["record_every"],
                                           built=scenario_or_failure)
        records.append({"run": item["run"], "metrics": flat, "status": status, "trajectory": trajectory,
                        "wall": build_s + time.perf_counter() - started})
    return records


def tasks_of(plan, campaign):
    """The runs of each task, in run order."""
    size = campaign.runs_per_task
    return [plan.runs[i:i + size] for i in range(0, len(plan.runs), size)]


def _payload(campaign, runs):
    return {"source": campaign.base_source, "keep": campaign.keep, "record_every": campaign.record_every,
            "runs": [{"run": r.run, "scenario": campaign_design.scenario_table(campaign, r)} for r in runs]}


@contextlib.contextmanager
def _pool(executor, workers, scheduler):
    """A concurrent.futures executor for ``executor`` (a name or an executor object)."""
    if not isinstance(executor, str):
        yield executor
        return
    if scheduler is not None:
        executor = "dask"
    if executor not in EXECUTORS:
        raise ArgumentError(f"executor {executor!r}; allowed: {', '.join(EXECUTORS)} or a concurrent.futures "
                            "executor")
    if executor == "threads":
        with ThreadPoolExecutor(max_workers=workers) as pool:
            yield pool
    elif executor == "processes":
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            yield pool
    else:
        from distributed import Client  # noqa: PLC0415

        if scheduler is not None:
            with Client(scheduler, timeout="30s") as client:
                yield client.get_executor(pure=False)
        else:
            with local_cluster(workers) as client:
                yield client.get_executor(pure=False)


@contextlib.contextmanager
def local_cluster(workers):
    """A Dask ``LocalCluster`` of ``workers`` single-threaded worker processes on 127.0.0.1 (no
    dashboard, :data:`QUIET_DASK`), and a client of it; both closed on exit."""
    import dask  # noqa: PLC0415
    from distributed import Client, LocalCluster  # noqa: PLC0415

    # the nannies hand the configuration of their start to their workers
    with dask.config.set(QUIET_DASK), LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                   host="127.0.0.1", dashboard_address=None) as cluster, \
            Client(cluster) as client:
        yield client


def default_workers():
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def run(campaign, out, executor="threads", workers=None, scheduler=None, progress=None, log=None):
    """Run (or resume) a campaign into the folder ``out``; return its consolidated Dataset.

    Parameters
    ----------
    campaign : Campaign or str or Path
        A validated campaign (:func:`auvsim.campaign.load`) or a campaign file.
    out : str or Path
        The campaign's folder (:mod:`auvsim.campaign.store`); a rerun into the
        same folder runs only what is missing.
    executor : {"threads", "processes", "dask"} or concurrent.futures.Executor
    workers : int, optional
        Threads, processes or LocalCluster workers (default: the usable cores).
    scheduler : str, optional
        Address of a running Dask scheduler (implies ``executor="dask"``).
    progress : bool, optional
        A progress bar over runs with the estimated time left (default: when
        standard error is a terminal).
    log : callable, optional
        Called with one line of text when the folder already holds tasks: how
        many are reused and which stored tasks failed their checks (and are
        run again, :meth:`Store.check_task`).  Default: standard error.

    Returns
    -------
    xarray.Dataset
        Dimension ``run`` (and ``corner``): every metric of a run as a
        variable, the run's condition, setting, seed and varied values as
        coordinates, units and descriptions as attributes.

    Raises
    ------
    CampaignInterrupted
        On Ctrl-C; the finished tasks are kept.
    """
    import sys  # noqa: PLC0415

    from . import spec as campaign_spec  # noqa: PLC0415

    if not hasattr(campaign, "design"):
        campaign = campaign_spec.load(campaign)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ArgumentError(f"workers must be >= 1, got {workers}")
    plan = campaign_design.plan(campaign)
    tasks = tasks_of(plan, campaign)
    folder = campaign_store.Store(out, campaign, len(tasks), len(plan.runs),
                                  task_runs=[[r.run for r in task] for task in tasks])
    corners = tuple(label for label, _ in campaign.base_scenario().trajectory.corners)
    trajectories = campaign.keep == "trajectories"
    todo = [i for i in range(len(tasks)) if not folder.done(i, trajectories)]
    done_runs = sum(len(tasks[i]) for i in range(len(tasks)) if i not in set(todo))
    _say_resumed(folder, tasks, todo, log or (lambda line: print(line, file=sys.stderr)))
    bar = tqdm(total=len(plan.runs), initial=done_runs, unit="run", desc=campaign.name,
               disable=not (sys.stderr.isatty() if progress is None else progress), smoothing=0.1)
    try:
        if todo:
            with _pool(executor, workers, scheduler) as pool:
                pending = {pool.submit(run_task, _payload(campaign, tasks[i])): i for i in todo}
                try:
                    while pending:
                        finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                        for future in finished:
                            index = pending.pop(future)
                            records = future.result()
                            folder.write_task(index, records, corners)
                            bar.update(len(records))
                except KeyboardInterrupt:
                    for future in pending:
                        future.cancel()
                    raise CampaignInterrupted(
                        f"interrupted: {len(tasks) - len(todo) + sum(1 for i in todo if folder.done(i, trajectories))}"
                        f" of {len(tasks)} tasks are saved in {folder.folder}; the same command resumes") from None
    finally:
        bar.close()
    return folder.consolidate(len(tasks), plan, campaign, corners)



def _say_resumed(folder, tasks, todo, log):
    """One line when the folder held tasks already: how many are reused, and which stored tasks failed their
    checks and run again (a task that is simply missing is not a failure)."""
    failed = {}
    for index in todo:
        if folder.task_path(index).exists():
            reason = folder.check_task(index)[1] or "its trajectories are missing or unreadable"
            failed.setdefault(reason, []).append(index)
    reused = len(tasks) - len(todo)
    if reused:
        log(f"resuming {folder.folder}: {reused} of {len(tasks)} tasks are stored and verified; "
            f"running {len(todo)}")
    if failed:
        n = sum(len(v) for v in failed.values())
        reasons = "; ".join(f"task{'s' if len(v) > 1 else ''} {_ranges(v)}: {why}" for why, v in failed.items())
        log(f"{n} stored task{'s' if n > 1 else ''} failed {'their' if n > 1 else 'its'} checks and "
            f"{'are' if n > 1 else 'is'} run again ({reasons})")


def _ranges(indices):
    """'0-2, 5' for [0, 1, 2, 5]."""
    parts, start = [], None
    for a, b in zip(indices, indices[1:] + [None]):
        start = a if start is None else start
        if b != a + 1:
            parts.append(f"{start}" if start == a else f"{start}-{a}")
            start = None
    return ", ".join(parts)
