"""Before timing: every contender computes the same states as auvsim, and so does the C harness."""

from __future__ import annotations

import common
import numpy as np
import settings
from contenders import (
    bare_rollout,
    buffer_loop,
    c1_rollout,
    c2_naive,
    c2_tuned,
    c3_mapaccum,
    c5_buffer,
    c5_external,
    sim,
)
from native import run_harness

import auvsim
from auvsim import manifest


def run(ctx, jobs, harness_inputs):
    n = settings.EQUALITY_STEPS
    _, x1, rec = c1_rollout(ctx, n)
    checks = {}
    for key, fn in (("c2", c2_tuned), ("c2naive", c2_naive), ("c2buf", buffer_loop), ("c3", c3_mapaccum),
                    ("c5", c5_external), ("c5buf", c5_buffer)):
        _, x = fn(ctx, n)
        checks[key] = float(np.max(np.abs(x - x1)))
    _, xs = sim(ctx, n)
    checks["simulate"] = float(np.max(np.abs(xs - x1)))
    # contender 1's record is simulate's record (states at every step; the dataset holds views of it)
    ds = auvsim.simulate(ctx.sc, t_final=n * ctx.h, record_every=1, progress=False)
    record = {"states_max_abs_diff_c1_vs_simulate": float(np.max(np.abs(
        np.column_stack([ds[v].values for v in manifest.STATE_NAMES])[:len(rec)] - rec))),
        "rows_c1": int(len(rec)), "rows_simulate": int(ds.sizes["time"])}
    # recording (step_record) does not change the trajectory: final state with and without recording
    _, xb = bare_rollout(ctx, settings.HARNESS_STEPS, k=settings.NEVER)
    _, xb_rec = bare_rollout(ctx, settings.HARNESS_STEPS, k=1)
    record["final_state_recording_vs_not_bitwise_equal"] = bool(np.array_equal(xb, xb_rec))
    record["final_state_recording_vs_not_max_abs_diff"] = float(np.max(np.abs(xb - xb_rec)))
    harness = {}
    runs = [(label, 0, 0) for label in settings.FLAG_SETS] + [(label, 0, 1) for label in settings.FLAG_SETS]
    runs += [(settings.HARNESS_BASE, v, mode) for v, mode in settings.HARNESS_PREVIOUS]
    for label, variant, mode in runs:
        _, xh = run_harness(jobs[label][0], harness_inputs, mode, variant)
        harness[f"{label} v{variant} mode{mode}"] = {"flags": label, "variant": variant, "mode": mode,
                                                     "bitwise_equal": bool(np.array_equal(xh, xb)),
                                                     "max_abs_diff": float(np.max(np.abs(xh - xb)))}
    common.log(f"equality checks (max abs diff of the state after {n} steps):", checks, record)
    common.log("harness vs extension:", {k: v["bitwise_equal"] for k, v in harness.items()})
    return {"steps": n, "max_abs_diff_final_state_vs_c1": checks, "record": record,
            "harness_vs_extension": harness, "harness_steps": settings.HARNESS_STEPS}
