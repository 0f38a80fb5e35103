"""Suite A: the contenders at several horizons, simulate against the bare rollout and its pieces,
the default scenario's contenders, the C harness; all interleaved in the same rounds."""

from __future__ import annotations

import time
from collections import defaultdict

import common
import numpy as np
import settings
import suite_scenario
from contenders import (
    NHOLD,
    NX,
    NY,
    bare_rollout,
    buffer_loop,
    build_mapaccum,
    c1_rollout,
    c2_naive,
    c2_tuned,
    c3_mapaccum,
    c4_compiled_rhs,
    c4_task,
    c5_buffer,
    c5_external,
    dataset_cost,
    exo_cost,
    sim,
)
from native import run_harness

perf = time.perf_counter


def run(ctx, dflt, jobs, harness_inputs, rounds, full=False):
    """Everything suite A puts in performance.json (raw per-round numbers and the one-off runs)."""
    N, H, never, K = settings.N_FULL, settings.HORIZONS, settings.NEVER, settings.SPARSE_EVERY
    sc_paper, exo, p_paper, corners_paper = suite_scenario.paper_reference()
    paper_rows = {"exo": exo}  # released before the full-horizon runs below
    del exo
    n_paper = settings.PAPER_REFERENCE["steps"]
    # the paper's corners with the decoupling checks off (the bare rollout runs through det(I - G) = 0)
    settings_paper = sc_paper.run_inputs.settings.copy()
    for name, value in (("det_threshold", 0.0), ("det_sign_change", 0.0), ("hold_every", 0.0)):
        settings_paper[sc_paper.layouts.loop.index(name)] = value

    def bare_paper():
        x = sc_paper.initial_state()
        t0 = perf()
        done, code, _ = ctx.rollout(x, paper_rows["exo"], n_paper, 0, never, np.empty((0, NX)), np.empty((0, NY)),
                                    np.zeros(NHOLD), np.zeros(1), settings=settings_paper, p=p_paper)
        assert done == n_paper and code == 0
        return perf() - t0

    for n in H["c3"]:
        build_mapaccum(ctx, n)
    out = {"mapaccum_build_s": {str(n): s for n, s in ctx.mapaccum_build_s.items()}}

    A = defaultdict(list)
    tasks = [(f"c1@{n}", lambda n=n: c1_rollout(ctx, n)[0]) for n in H["c1"]]
    tasks += [
        (f"c1k{K}@{N}", lambda: c1_rollout(ctx, N, k=K)[0]),
        (f"bare@{N}", lambda: bare_rollout(ctx, N)[0]),
        (f"barefresh@{N}", lambda: bare_rollout(ctx, N, touched=False)[0]),
        (f"barek{K}@{N}", lambda: bare_rollout(ctx, N, k=K)[0]),
        (f"barenorec@{n_paper}", lambda: bare_rollout(ctx, n_paper, k=never)[0]),
        (f"barepaper@{n_paper}", bare_paper),
        (f"sim@{N}", lambda: sim(ctx, N)[0]),
        (f"simprogress@{N}", lambda: sim(ctx, N, progress=True)[0]),
        (f"simk{K}@{N}", lambda: sim(ctx, N, k=K, progress=True)[0]),
    ]
    if dflt is not None:
        D = settings.DEFAULT_HORIZONS
        tasks += [
            (f"d:c1@{N}", lambda: c1_rollout(dflt, N)[0]),
            (f"d:bare@{N}", lambda: bare_rollout(dflt, N)[0]),
            (f"d:simprogress@{N}", lambda: sim(dflt, N, progress=True)[0]),
            (f"d:exo@{N}", lambda: exo_cost(dflt, N)),
            (f"d:c2@{D['c2']}", lambda: c2_tuned(dflt, D["c2"])[0]),
            (f"d:c3@{D['c3']}", lambda: c3_mapaccum(dflt, D["c3"])[0]),
        ]
    tasks += [
        (f"exo@{N}", lambda: exo_cost(ctx, N)),
        (f"dataset@{N}", lambda: dataset_cost(ctx, N)),
    ]
    for key, fn in (("c2", c2_tuned), ("c2naive", c2_naive), ("c3", c3_mapaccum), ("c5", c5_external),
                    ("c2buf", buffer_loop), ("c5buf", c5_buffer)):
        tasks += [(f"{key}@{n}", lambda n=n, fn=fn: fn(ctx, n)[0]) for n in H[key]]
    tasks += [(f"c4@{T}", lambda T=T: c4_task(ctx, T)) for T in settings.C4_SECONDS]
    tasks.append((f"c4cb@{settings.C4CB_SECONDS}", lambda: c4_compiled_rhs(ctx, settings.C4CB_SECONDS)))
    for label in settings.FLAG_SETS:
        exe = jobs[label][0]
        for mode in (0, 1):  # step only; step_record at every step (the extension's recording loop)
            tasks.append((f"harness[{label}]rec{mode}",
                          lambda exe=exe, mode=mode: run_harness(exe, harness_inputs, mode)[0]))
    # the previous runtime, same harness, the extension's flags: the step with the smooth
    # virtual-velocity limit compiled in (variant 1), and recording by outputs + step (mode 2)
    exe = jobs[settings.HARNESS_BASE][0]
    for variant, mode in settings.HARNESS_PREVIOUS:
        tasks.append((f"harness[{settings.HARNESS_BASE}]v{variant}rec{mode}",
                      lambda variant=variant, mode=mode: run_harness(exe, harness_inputs, mode, variant)[0]))
    common.run_rounds("A contenders", tasks, rounds, A)

    out["suite_A_raw"] = {k: [v if not isinstance(v, tuple) else v[0] for v in vals] for k, vals in A.items()}
    out["paper_reference_check"] = {
        "attempt": settings.PAPER_REFERENCE["attempt"], "steps": n_paper, "corners": corners_paper,
        "us_per_step_paper_reference": common.median(A[f"barepaper@{n_paper}"]) / n_paper * 1e6,
        "us_per_step_benchmark": common.median(A[f"barenorec@{n_paper}"]) / n_paper * 1e6}
    out["c4_runs"] = {k: [{"seconds": v[0], **v[2]} for v in vals] for k, vals in A.items() if k.startswith("c4")}
    paper_rows.clear()
    out["full_horizon_single"] = full_horizon(ctx, full)
    return out


def full_horizon(ctx, full):
    """One run of mapaccum over the whole horizon (checks the linear scaling of 3); with ``full``
    also contenders 2 and 5."""
    N = settings.N_FULL
    _, x1, _ = c1_rollout(ctx, N, k=N)
    single = {}
    if not settings.SMOKE:
        common.log("contender 3 over the full horizon (one run)")
        dt, x3 = c3_mapaccum(ctx, N)
        single["c3"] = {"seconds": dt, "build_s": ctx.mapaccum_build_s[N],
                        "max_abs_diff_vs_c1": float(np.abs(x3 - x1).max())}
        del ctx.mapaccum[N]
    if full:
        for key, fn in (("c2", c2_tuned), ("c5", c5_external)):
            common.log(f"contender {key[1]} over the full horizon (one run)")
            dt, xk = fn(ctx, N)
            single[key] = {"seconds": dt, "max_abs_diff_vs_c1": float(np.abs(xk - x1).max())}
    return single
