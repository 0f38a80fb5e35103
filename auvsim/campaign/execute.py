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
import functools
import os
import time
import uuid
from concurrent.futures import (
    FIRST_COMPLETED,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from multiprocessing import get_context
from pathlib import Path

from tqdm import tqdm

from .. import interrupts
from ..exceptions import ArgumentError, AuvsimError
from . import design as campaign_design
from . import store as campaign_store

EXECUTORS = ("threads", "processes", "dask")
#: The status of a run that a stop request cut short (never stored).
INTERRUPTED = "interrupted"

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

    def __init__(self, message, signum=2):
        super().__init__(message)
        self.signum = signum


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
    building the scenarios together saves about 0.5 ms a run (docs/campaigns.md §2).  A task that keeps
    metrics only runs them in SIMD lanes (:func:`_run_in_lanes`; docs/performance.md, "Runs in SIMD lanes"),
    each run's metrics those of the run alone.  A run's ``wall`` is its build and its run.  When a stop
    is requested (:mod:`auvsim.interrupts`: a signal, or the coordinating process through the task's
    ``stop_token``), the run in progress ends within a chunk and the task returns at once, its last record
    of status ``"interrupted"``: the coordinating process never stores such a task.
    """
    source = payload["source"]
    with interrupts.scope(payload.get("stop_token")):
        if interrupts.requested() is not None:  # the campaign stopped before this task started
            return [_interrupted_record(payload["runs"][0]["run"])]
        built = []
        for item in payload["runs"]:
            started = time.perf_counter()
            built.append((build_scenario(item["scenario"], source), time.perf_counter() - started))
        if payload["keep"] != "trajectories" and payload.get("lanes", True):
            return _run_in_lanes(payload, built)
        records = []
        for item, (scenario_or_failure, build_s) in zip(payload["runs"], built):
            started = time.perf_counter()
            if interrupts.requested() is None:
                flat, status, trajectory = run_one(item["scenario"], source, payload["keep"],
                                                   payload["record_every"], built=scenario_or_failure)
            if interrupts.requested() is not None:  # this run was cut short, or never started
                records.append(_interrupted_record(item["run"]))
                break
            records.append({"run": item["run"], "metrics": flat, "status": status, "trajectory": trajectory,
                            "wall": build_s + time.perf_counter() - started})
    return records


def _run_in_lanes(payload, built):
    """The records of a metrics-only task whose runs go through :func:`auvsim.core.lanes.simulate_metrics_lanes`
    (several runs of one variant in the SIMD lanes of one step, each run's metrics those of the run alone; a run's
    ``wall`` is its build and the time from its start to its end, which it shares with the runs beside it)."""
    from ..core import lanes, metrics  # noqa: PLC0415

    scenarios = [sc for (sc, _), _ in built if sc is not None]
    outcomes = iter(lanes.simulate_metrics_lanes(scenarios))
    records = []
    for item, ((sc, error), build_s) in zip(payload["runs"], built):
        flat, status = None, error
        if sc is not None:
            outcome = next(outcomes)
            if outcome.interrupted:
                records.append(_interrupted_record(item["run"]))
                break
            build_s += outcome.wall
            flat, status = (None, _failure(outcome.error)) if outcome.error is not None else (
                metrics.flatten(outcome.metrics), "ok")
        records.append({"run": item["run"], "metrics": flat, "status": status, "trajectory": None, "wall": build_s})
    return records


def _interrupted_record(run):
    return {"run": run, "metrics": None, "status": INTERRUPTED, "trajectory": None, "wall": 0.0}


def tasks_of(plan, campaign):
    """The runs of each task, in run order."""
    size = campaign.runs_per_task
    return [plan.runs[i:i + size] for i in range(0, len(plan.runs), size)]


def _payload(campaign, runs, stop_token=None, lanes=True):
    return {"source": campaign.base_source, "keep": campaign.keep, "record_every": campaign.record_every,
            "stop_token": stop_token, "lanes": lanes,
            "runs": [{"run": r.run, "scenario": campaign_design.scenario_table(campaign, r)} for r in runs]}


@contextlib.contextmanager
def _pool(executor, workers, scheduler):
    """(a concurrent.futures executor for ``executor`` (a name or an executor object), a function that tells
    its workers to stop the tasks of a token)."""
    if not isinstance(executor, str):
        yield executor, interrupts.stop
        return
    if scheduler is not None:
        executor = "dask"
    if executor not in EXECUTORS:
        raise ArgumentError(f"executor {executor!r}; allowed: {', '.join(EXECUTORS)} or a concurrent.futures "
                            "executor")
    if executor == "threads":
        with ThreadPoolExecutor(max_workers=workers) as pool:
            yield pool, interrupts.stop
    elif executor == "processes":
        context = get_context("spawn")
        stop = context.Event()
        with ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=interrupts.worker_init,
                                 initargs=(stop,)) as pool:
            yield pool, lambda token: stop.set()
    else:
        from distributed import Client  # noqa: PLC0415

        with contextlib.ExitStack() as stack:
            if scheduler is not None:
                client = stack.enter_context(_connect(Client, scheduler))
            else:
                client = stack.enter_context(local_cluster(workers))
            yield client.get_executor(pure=False), lambda token: _stop_dask_tasks(client, token)


@contextlib.contextmanager
def _connect(client_type, scheduler):
    """A client of the scheduler at ``scheduler``, or one line saying why not."""
    try:
        # not the default client: one that failed to connect would stay registered, and xarray would then
        # take a lock of that scheduler for every NetCDF file this process writes
        client = client_type(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, ValueError, TypeError) as exc:
        raise ArgumentError(f"--scheduler {scheduler}: cannot connect ({type(exc).__name__}: {exc})") from None
    with client:
        yield client


def _stop_dask_tasks(client, token):
    """Tell every worker to stop the tasks of ``token``: a run in progress ends within a chunk."""
    with contextlib.suppress(Exception):  # a worker that is gone has nothing to stop
        client.run(interrupts.stop, token, wait=True)


@contextlib.contextmanager
def local_cluster(workers):
    """A Dask ``LocalCluster`` of ``workers`` single-threaded worker processes on 127.0.0.1 (no
    dashboard, :data:`QUIET_DASK`), and a client of it; both closed on exit.

    Its processes start with SIGINT ignored (:func:`_children_ignore_sigint`): a Ctrl-C at the terminal
    reaches the whole process group, and the workers would stop with tracebacks; the coordinating process
    tells them to stop instead (:func:`_stop_dask_tasks`) and closes the cluster.
    """
    import dask  # noqa: PLC0415
    from distributed import Client, LocalCluster  # noqa: PLC0415

    with _children_ignore_sigint(), dask.config.set(QUIET_DASK):
        # the nannies hand the configuration of their start to their workers
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
    with cluster, Client(cluster, set_as_default=False) as client:
        yield client


@contextlib.contextmanager
def _children_ignore_sigint():
    """Worker processes started in the block (a process pool's, a LocalCluster's) ignore SIGINT.

    A Ctrl-C at the terminal reaches the whole process group, and the workers would stop with tracebacks;
    the coordinating process tells them to stop instead.  Ignoring SIGINT here as well would have them
    inherit it, but would lose a Ctrl-C of the block (a thread of the process, of OpenBLAS or tqdm, may
    take it and discard it), and a blocked signal mask is not inherited by spawned Python processes.  So
    they start through a two-line shell script that ignores SIGINT and executes the interpreter (an
    ignored signal stays ignored across exec): :func:`multiprocessing.set_executable`, restored at the end.
    """
    from multiprocessing import spawn  # noqa: PLC0415

    if os.name != "posix" or not os.path.exists("/bin/sh"):
        yield
        return
    previous = spawn.get_executable()
    wrapper = _sigint_ignoring_python(previous)
    if wrapper is None or not os.path.exists(wrapper):  # no executable script here: tracebacks, no lost Ctrl-C
        yield
        return
    spawn.set_executable(wrapper)
    try:
        yield
    finally:
        spawn.set_executable(previous)


@functools.cache
def _sigint_ignoring_python(python):
    """The path of a script that runs ``python`` with SIGINT ignored (removed when this process exits), or
    None where it cannot run (a temporary folder mounted noexec): it is tried once, and must start a Python
    that sees SIGINT ignored."""
    import atexit  # noqa: PLC0415
    import shlex  # noqa: PLC0415
    import shutil  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    folder = tempfile.mkdtemp(prefix="auvsim-workers-")
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    path = os.path.join(folder, "python")
    with open(path, "w") as script:
        script.write(f"#!/bin/sh\n# a campaign worker: SIGINT ignored (auvsim.campaign.execute)\ntrap '' INT\n"
                     f"exec {shlex.quote(os.fsdecode(python))} \"$@\"\n")
    os.chmod(path, 0o700)
    probe = "import signal, sys; sys.exit(0 if signal.getsignal(signal.SIGINT) is signal.SIG_IGN else 3)"
    try:
        ok = subprocess.run([path, "-S", "-c", probe], capture_output=True, timeout=60).returncode == 0
    except (OSError, subprocess.SubprocessError):
        ok = False
    return path if ok else None


#: Bytes per kept value of a trajectory: 8 each in the tasks' datasets loaded for the consolidation, in their
#: concatenation and in the file's write buffers (a 160-run campaign of 11 GB by 8-byte values was killed for
#: memory on a 24 GB machine), and about 40 while a worker holds it as a Python float in a list.
TRAJECTORY_VALUE_BYTES, LISTED_VALUE_BYTES = 24, 40


def memory_allowed():
    """Bytes this process may use: the smaller of the physical memory and the address-space limit (ulimit -v)."""
    import resource  # noqa: PLC0415

    allowed = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return min(allowed, soft) if soft != resource.RLIM_INFINITY else allowed


def check_trajectory_memory(campaign, plan, workers, allowed=None):
    """Refuse, before any run, a ``keep = "trajectories"`` campaign whose trajectories would not fit in memory:
    the consolidated trajectories.nc is built in memory (every run's decimated samples), and every worker holds
    a task's runs as lists.  Proposes a ``record_every`` that fits.  ``allowed``: bytes (default
    :func:`memory_allowed`, of which half is granted: Python, NumPy and the extension take the rest)."""
    if campaign.keep != "trajectories":
        return
    sc = campaign.base_scenario()
    steps = max([sc.integrator.steps] + [int(round((r.coords["integrator.t_final"] - sc.integrator.t_start)
                                                   / sc.integrator.h)) for r in plan.runs
                                         if "integrator.t_final" in r.coords])
    values = len(TRAJECTORY_VARIABLES) + 1

    def need(k):
        samples = steps // k + 2
        whole = len(plan.runs) * samples * values * TRAJECTORY_VALUE_BYTES
        held = min(workers, len(plan.runs)) * campaign.runs_per_task * samples * values * LISTED_VALUE_BYTES
        return whole + held

    granted = (memory_allowed() if allowed is None else allowed) / 2
    k = campaign.record_every
    if need(k) <= granted:
        return
    proposal = k
    while need(proposal) > granted and proposal < steps:
        proposal = min(steps, proposal * 2)
    fits = need(proposal) <= granted
    raise ArgumentError(
        f'keep = "trajectories" with record_every = {k}: {len(plan.runs)} runs of up to {steps:,} steps need about '
        f"{need(k) / 1e9:,.1f} GB of memory (the consolidated trajectories and {min(workers, len(plan.runs))} "
        f"worker(s) holding {campaign.runs_per_task} runs each); {granted / 1e9:,.1f} GB is half of what this "
        "process may use" + (f": record_every = {proposal} or more fits" if fits else
                             ': keep = "metrics", or fewer runs'))


def default_workers():
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def run_files(folder, names, out, workers=None, log=None):
    """Run (or resume) the campaign files ``folder/<name>.toml`` in order, each into ``out/<name>``, without a
    progress bar; ``log`` (a function of a line, as :func:`run`'s; default: standard error) hears how many runs
    each has.  Returns ``{name: Dataset}``.

    Parameters
    ----------
    folder : str or Path
        The folder of the campaign files.
    names : iterable of str
        The campaigns to run, by file name without ``.toml``, in this order.
    out : str or Path
        The folder whose subfolder ``<name>`` is each campaign's folder (:func:`run`'s ``out``: a rerun
        runs only what is missing).
    workers : int, optional
        Worker threads of each campaign (default: the usable cores).
    log : callable, optional
        Called with one line of text: each campaign's number of runs, and what :func:`run` reports
        (default: print to standard error).

    Returns
    -------
    dict
        Name -> the campaign's consolidated ``xarray.Dataset`` (as :func:`run` returns it).

    Raises
    ------
    ScenarioError
        When a campaign file is missing or invalid (:func:`auvsim.campaign.load`); the campaigns before it
        have run.
    CampaignInterrupted
        On Ctrl-C; the finished tasks are kept.
    """
    import sys  # noqa: PLC0415

    from . import spec as campaign_spec  # noqa: PLC0415

    log = log or (lambda line: print(line, file=sys.stderr, flush=True))
    data = {}
    for name in names:
        spec = campaign_spec.load(Path(folder) / f"{name}.toml")
        log(f"{name}: {len(campaign_design.plan(spec).runs)} runs")
        data[name] = run(spec, Path(out) / name, workers=workers, progress=False, log=log)
    return data


def run(campaign, out, executor="threads", workers=None, scheduler=None, progress=None, log=None, lanes=True):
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
    lanes : bool
        Run the runs of a metrics-only campaign in SIMD lanes (:mod:`auvsim.core.lanes`: each run's metrics are
        those of the run alone, bit for bit); False runs them one after the other (for comparisons).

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
    log = log or (lambda line: print(line, file=sys.stderr))
    plan = campaign_design.plan(campaign)
    tasks = tasks_of(plan, campaign)
    check_trajectory_memory(campaign, plan, workers)
    with campaign_store.Store(out, campaign, len(tasks), len(plan.runs),
                              task_runs=[[r.run for r in task] for task in tasks]) as folder:
        corners = tuple(label for label, _ in campaign.base_scenario().trajectory.corners)
        trajectories = campaign.keep == "trajectories"
        todo = [i for i in range(len(tasks)) if not folder.done(i, trajectories)]
        _say_resumed(folder, tasks, todo, log)
        if scheduler is None and (1 < len(todo) < workers or len(todo) == 1 < workers):  # a cluster's own size
            log(f"{len(todo)} task{'s' if len(todo) > 1 else ''} to run on {workers} workers: at most {len(todo)} "
                f"at once (runs_per_task = {campaign.runs_per_task}; a smaller one spreads the runs)")
        def progress_bar():
            return tqdm(total=len(plan.runs), initial=sum(len(tasks[i]) for i in set(range(len(tasks))) - set(todo)),
                        unit="run", desc=campaign.name, smoothing=0.1,
                        disable=not (sys.stderr.isatty() if progress is None else progress))

        signum = _run_tasks(campaign, tasks, todo, folder, corners, (executor, workers, scheduler), progress_bar,
                            lanes) if todo else None
        if signum is not None:
            saved = sum(1 for i in range(len(tasks)) if folder.done(i, trajectories))
            raise CampaignInterrupted(f"interrupted ({interrupts.signal_name(signum)}): {saved} of {len(tasks)} tasks "
                                      f"are saved in {folder.folder}; the same command resumes", signum)
        return folder.consolidate(len(tasks), plan, campaign, corners)


#: How often the coordinating process looks for a stop request while it waits for tasks [s].
POLL_S = 0.1
#: How long a stopped campaign waits for its runs in progress to end (each ends within a chunk) [s].
GRACE_S = 10.0
#: How long connecting to a Dask scheduler may take [s].
CONNECT_TIMEOUT_S = 10


def _run_tasks(campaign, tasks, todo, folder, corners, where, progress_bar, lanes=True):
    """Run the tasks ``todo`` and store each as it finishes; on a stop request (a signal, checked every
    :data:`POLL_S`), tell the workers to stop, store what finished whole, cancel the rest.  Returns the
    signal number of the stop, or None.  The progress bar starts once the tasks are submitted."""
    token = uuid.uuid4().hex

    def store(future, index):
        records = future.result()
        if not any(r["status"] == INTERRUPTED for r in records):
            folder.write_task(index, records, corners)
            bar.update(len(records))

    with interrupts.deferred(raise_at_end=False), _pool(*where) as (pool, stop_workers):
        with _children_ignore_sigint():  # a process pool starts its processes here
            pending = {pool.submit(run_task, _payload(campaign, tasks[i], token, lanes)): i for i in todo}
        with progress_bar() as bar:
            try:
                while pending and interrupts.requested() is None:
                    finished, _ = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                    for future in finished:
                        store(future, pending.pop(future))
            except KeyboardInterrupt as exc:  # raised by code of the caller's (a store hook, a debugger)
                interrupts.request(getattr(exc, "signum", interrupts.SIGNALS[0]))
            if pending:  # the runs in progress end within a chunk, the tasks not started return at once
                stop_workers(token)
                finished, late = wait(pending, timeout=GRACE_S)
                for future in finished:
                    if future.exception() is None:  # a task that failed is run again by the rerun
                        store(future, pending[future])
                for future in late:
                    future.cancel()
        return interrupts.requested()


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
