"""What a benchmark run measures, declared once: horizons, counts, compiler flags, targets.

The suites read these names; run.py writes :func:`as_dict` into ``performance.json["settings"]``,
and report.py reads them from there (never from this module), so that a report rendered again
from an old JSON shows that run's settings, not today's.

``AUVSIM_BENCH_SMOKE=1``: tiny horizons, to try the script (its numbers mean nothing).
"""

from __future__ import annotations

import os

import common

from auvsim.core import simulation

SMOKE = os.environ.get("AUVSIM_BENCH_SMOKE") == "1"

#: The benchmark horizon: the workload scenario's own h and t_final (1600 s at h = 0.01 s).
_WORKLOAD = common.scenario()
H = _WORKLOAD.integrator.h
T_START = _WORKLOAD.integrator.t_start
T_FINAL = _WORKLOAD.integrator.t_final
N_FULL = int(round((T_FINAL - T_START) / H))

#: The chunk size auvsim.simulate uses (contender 1 and the exo cost copy its chunk loop).
CHUNK_STEPS = simulation.DEFAULT_CHUNK_STEPS

#: Horizons (steps) at which each contender is timed in every round; the slow contenders are
#: scaled linearly from the longest.
HORIZONS = {
    "c1": (20_000, 40_000, 80_000, N_FULL),
    "c2": (2_000, 4_000, 8_000),
    "c2naive": (1_000, 2_000, 4_000),
    "c2buf": (2_000, 4_000, 8_000),
    "c3": (4_000, 8_000, 16_000),
    "c5": (2_000, 4_000, 8_000),
    "c5buf": (8_000, 16_000, 32_000),
}
#: Contender 4 (adaptive steps): simulated seconds; and the compiled-rhs callback's horizon.
C4_SECONDS = (2.5, 5.0, 10.0)
C4CB_SECONDS = 100.0
#: The default built-in scenario: horizons of contenders 2 and 3.
DEFAULT_HORIZONS = {"c2": 4_000, "c3": 8_000}
#: "Never record" for the bare rollout: a record interval longer than any horizon.
NEVER = 10**9
#: The sparse recording interval timed next to "every step" (contender 1, simulate, batches).
SPARSE_EVERY = 100

#: Suite B: recording intervals.
RECORD_EVERY = (1, 2, 5, 10, 100, 1000)
#: Suite C: batch sizes of the sweep, its horizon (s), the batch of the target, thread counts.
BATCH = {"sizes": (1, 2, 4, 8), "sweep_t_final": 400.0, "target_scenarios": 4, "threads": (1, 2)}

#: Before timing: steps over which every contender's state is compared with auvsim's.
EQUALITY_STEPS = 2_000
#: The paper's own reference: the corner attempt and the steps the bare rollout is timed over.
PAPER_REFERENCE = {"attempt": "tau_max 500/100/100", "steps": 120_000}

#: Contender 4's matched accuracy: the RK4 reference (h, record interval), the intermediate step,
#: the trajectory check, the tolerance search (err_RK4 x factor^j for j in exponents, the loosest
#: whose error is not larger) and the pointwise rhs comparison (every n-th recorded state,
#: perturbations).
ACCURACY = {
    "reference_h": 0.001, "reference_record_every": 1000, "intermediate_h": 0.002,
    "intermediate_record_every": 500, "record_every": 100,
    "check_seconds": 20.0, "check_grid_s": 1.0,
    "tolerance_factor": 1.5, "tolerance_exponents": tuple(range(1, -6, -1)),
    "rhs_points_every": 20, "rhs_perturbations": (0.0, 0.05, 0.5),
    "steps_before_t": (20.0, 100.0, 400.0, 800.0, 1600.0),
}

#: The stand-alone C harness (benchmarks/kernel_loop.c) and callgrind.
HARNESS_STEPS = 20_000
CALLGRIND_STEPS = 2_000
HARNESS_BASE = "-O2 (the extension's flags)"
FLAG_SETS = {
    HARNESS_BASE: ("-O2",),
    "-O2 -fno-math-errno": ("-O2", "-fno-math-errno"),
    "-O3 -march=native": ("-O3", "-march=native"),
    "-O3 -march=native -fno-math-errno": ("-O3", "-march=native", "-fno-math-errno"),
}
#: Harness runs of the previous runtime's kernels and loop: (variant, mode). Variant 0: the
#: benchmark variant as generated now; 1: the same law with the smooth virtual-velocity limit
#: compiled in (the structure before commit 8ee1a7d). Mode 0: step only; 1: step_record on every
#: step (the extension's loop now); 2: outputs, then step (the extension's loop before).
HARNESS_PREVIOUS = ((1, 0), (1, 2), (0, 2))

#: The brief's targets. ``measure`` names the summary number (summary.py) compared with
#: ``target``; ``at_most``: the measurement must not exceed the target (else: reach it).
#: The label (the key in performance.json and in benchmarks/previous_run.json) is written from
#: the target's own value.
TARGETS = (
    {"id": "vs2", "label": "1 >= {target:g}x faster than 2", "target": 100.0, "at_most": False},
    {"id": "vs4", "label": "1 >= {target:g}x faster than 4", "target": 30.0, "at_most": False},
    {"id": "vs3", "label": "1 >= {target:g}x faster than 3", "target": 3.0, "at_most": False},
    {"id": "overhead", "label": "simulate <= {target:g}x bare rollout", "target": 1.15, "at_most": True},
    {"id": "memory", "label": "peak RSS <= baseline + {target:g}x recorded", "target": 1.5, "at_most": True},
    {"id": "batch", "label": "2 threads >= {target:g}x throughput of 1", "target": 1.8, "at_most": False},
)

if SMOKE:
    HORIZONS = {"c1": (20_000, N_FULL), "c2": (200, 400), "c2naive": (100, 200), "c2buf": (200, 400),
                "c3": (400, 800), "c5": (200, 400), "c5buf": (400, 800)}
    C4_SECONDS, C4CB_SECONDS, DEFAULT_HORIZONS = (0.5, 1.0), 10.0, {"c2": 200, "c3": 400}
    RECORD_EVERY = (1, 100)
    BATCH = {**BATCH, "sizes": (1, 2), "sweep_t_final": 50.0}


def as_dict():
    """Every setting above, for ``performance.json["settings"]``."""
    return {
        "smoke": SMOKE, "h": H, "t_start": T_START, "t_final": T_FINAL, "n_full": N_FULL,
        "chunk_steps": CHUNK_STEPS, "horizons": HORIZONS, "c4_seconds": C4_SECONDS,
        "c4cb_seconds": C4CB_SECONDS, "default_horizons": DEFAULT_HORIZONS, "never": NEVER,
        "sparse_every": SPARSE_EVERY,
        "record_every": RECORD_EVERY, "batch": BATCH, "equality_steps": EQUALITY_STEPS,
        "paper_reference": PAPER_REFERENCE, "accuracy": ACCURACY,
        "harness": {"steps": HARNESS_STEPS, "callgrind_steps": CALLGRIND_STEPS, "base": HARNESS_BASE,
                    "flag_sets": FLAG_SETS, "previous": HARNESS_PREVIOUS},
        "targets": [{**t, "label": t["label"].format(target=t["target"])} for t in TARGETS],
    }
