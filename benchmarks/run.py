#!/usr/bin/env python
"""auvsim benchmarks (issue 5). One command runs everything and writes the report:

    python benchmarks/run.py            # about 6 min on 2 cores

It writes docs/performance.md, docs/performance.json and docs/performance_*.png.
Every ratio is measured in this run: the contenders take turns in each round
(the order rotates from round to round), and the report gives medians over
the rounds (default 5). Nothing here is a test: no timing decides whether
the test suite passes.

Options:
  --rounds R   rounds of every timed suite (at least 5; default 5)
  --full       also run contenders 2 and 5 once over the full 160 000 steps
               (about a minute more), to check the linear scaling
  --out DIR    where to write the report (default: docs/)

The contenders (paper_bio closed loop, 160 000 RK4 steps of h = 0.01 s):
  1  auvsim's compiled rollout (auvsim._core.rollout, which runs the fused
     step_record kernel on recorded steps), called as auvsim.simulate calls it
     (np.empty recorder, chunks, reference rows from the exo rows), and
     auvsim.simulate itself
  2  the same CasADi "step" Function, evaluated in-process once per step from Python
  3  the whole horizon as one step.mapaccum(N), evaluated in-process
  4  a NumPy right-hand side (benchmarks/numpy_closed_loop.py) with
     scipy.integrate.solve_ivp (RK45) at matched final-state accuracy
  5  casadi.external on generated/auvsim_generated.c compiled here, once per step
Slow contenders (2-5) are timed on shorter horizons and scaled linearly; the
report shows the cost per step at several horizons (linearity) and, for 3 (and
with --full for 2 and 5), one run over the full horizon.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import gc
import importlib
import json
import math
import os
import platform
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import auvsim  # noqa: E402
from auvsim import _core, manifest, results  # noqa: E402
from derivation.closed_loop import build_functions  # noqa: E402
from derivation.controller import LawOptions  # noqa: E402

import common  # noqa: E402
import numpy_closed_loop  # noqa: E402

SIM_MODULE = importlib.import_module("auvsim.simulate")
perf = time.perf_counter
N_FULL = common.N_FULL
NX, NY = len(manifest.STATE_NAMES), len(manifest.OUTPUT_NAMES)

# Horizons (steps) at which each contender is timed in every round.
C1_POINTS = (20_000, 40_000, 80_000, N_FULL)
C2_POINTS = (2_000, 4_000, 8_000)
C2N_POINTS = (1_000, 2_000, 4_000)
C3_POINTS = (4_000, 8_000, 16_000)
C5_POINTS = (2_000, 4_000, 8_000)
C4_HORIZONS = (2.5, 5.0, 10.0)  # s of simulated time (adaptive steps)
C4CB_T = 100.0
DFLT_C2, DFLT_C3 = 4_000, 8_000  # the shipped paper scenario: horizons of contenders 2 and 3
C2B_POINTS = (2_000, 4_000, 8_000)
C5B_POINTS = (8_000, 16_000, 32_000)
RECORD_EVERY = (1, 2, 5, 10, 100, 1000)
BATCH_SIZES = (1, 2, 4, 8)
BATCH_SWEEP_T = 400.0
BATCH_TARGET_N = 4
HARNESS_STEPS = 20_000
CALLGRIND_STEPS = 2_000
HARNESS_BASE = "-O2 (the extension's flags)"
FLAG_SETS = {
    HARNESS_BASE: ["-O2"],
    "-O2 -fno-math-errno": ["-O2", "-fno-math-errno"],
    "-O3 -march=native": ["-O3", "-march=native"],
    "-O3 -march=native -fno-math-errno": ["-O3", "-march=native", "-fno-math-errno"],
}
#: Harness runs of the previous runtime's kernels and loop: (variant, mode). Variant 0: the
#: benchmark variant as generated now; 1: the same law with the smooth virtual-velocity limit
#: compiled in (the structure before commit 8ee1a7d). Mode 0: step only; 1: step_record on every
#: step (the extension's loop now); 2: outputs, then step (the extension's loop before).
HARNESS_PREVIOUS = ((1, 0), (1, 2), (0, 2))
#: AUVSIM_BENCH_SMOKE=1: tiny horizons and one round, to try the script (never for the report).
SMOKE = os.environ.get("AUVSIM_BENCH_SMOKE") == "1"
if SMOKE:
    C1_POINTS, C2_POINTS, C2N_POINTS, C3_POINTS, C5_POINTS = (20_000, N_FULL), (200, 400), (100, 200), (400, 800), (200, 400)
    C4_HORIZONS, RECORD_EVERY, BATCH_SIZES, BATCH_SWEEP_T = (0.5, 1.0), (1, 100), (1, 2), 50.0
    C4CB_T, C2B_POINTS, C5B_POINTS, DFLT_C2, DFLT_C3 = 10.0, (200, 400), (400, 800), 200, 400
TARGETS = {"vs2": 100.0, "vs4": 30.0, "vs3": 3.0, "overhead": 1.15, "memory": 1.5, "batch": 1.8}


def log(*args):
    print(f"[{time.strftime('%H:%M:%S')}]", *args, flush=True)


def med(values):
    return float(np.median(values))


# --------------------------------------------------------------------------------------
# context: scenario, inputs, functions
# --------------------------------------------------------------------------------------
class Context:
    def __init__(self, sc):
        self.sc = sc
        self.vi = manifest.variant_index(sc.variant)
        self.h = sc.integrator.h
        self.x0 = sc.initial_state()
        self.p = sc.param_vector()
        self.theta_limit = math.radians(sc.events.theta_limit_deg)
        self.det_threshold = sc.events.det_threshold
        self.det_sign_change = bool(sc.events.det_sign_change)
        self.exo_full = sc.exo(np.arange(2 * N_FULL + 1) * (self.h / 2))
        options = manifest.load()["variants"][sc.variant]["options"]
        self.options = LawOptions(**options)
        self.funcs = build_functions(sc.variant, self.options)
        # the same law with the smooth virtual-velocity limit compiled in: the structure of every
        # variant before commit 8ee1a7d (identity at virtual_velocity_max = inf, as here)
        self.previous_options = dataclasses.replace(self.options, virtual_velocity_limit="smooth")
        self.previous_name = f"{sc.variant}_vlimit"
        self.step = self.funcs["step"]
        self.mapaccum = {}
        self.mapaccum_build_s = {}
        self.external = None
        self.numpy_tol = None

    def rollout(self, x, exo, n, step0, k, rec_x, rec_y, hold, det_prev):
        return _core.rollout(self.vi, x, exo, self.p, hold, 0, n, self.h, step0, k, rec_x, rec_y,
                             self.theta_limit, self.det_threshold, self.det_sign_change, det_prev)


# --------------------------------------------------------------------------------------
# contenders; each returns (seconds, final state[, extra])
# --------------------------------------------------------------------------------------
def c1_rollout(ctx, n, k=1, chunk=SIM_MODULE.DEFAULT_CHUNK_STEPS):
    """Contender 1: _core.rollout driven exactly as auvsim.simulate drives it, minus the dataset:
    the uninitialised recorder (np.empty, as simulate's _Recorder), the jet of every chunk, one
    _core.rollout call per chunk (which runs the fused step_record kernel on recorded steps), the
    recorded indices and the reference positions taken from the chunk's exo rows."""
    sc, h = ctx.sc, ctx.h
    t0 = perf()
    x = ctx.x0.copy()
    hold = np.zeros(len(manifest.HOLD_NAMES))
    det_prev = np.zeros(1)
    rows = n // k + 2
    rec_x = np.empty((rows, NX))
    rec_y = np.empty((rows, NY))
    index = np.empty(rows, dtype=np.int64)
    reference = np.empty((rows, 3))
    n_rec, step = 0, 0
    while step < n:
        m = min(chunk, n - step)
        exo = sc.exo(sc.integrator.t_start + (2 * step + np.arange(2 * m + 1)) * (h / 2))
        done, code, got = ctx.rollout(x, exo, m, step, k, rec_x[n_rec:], rec_y[n_rec:], hold, det_prev)
        recorded = (step + k - 1) // k * k + k * np.arange(got)
        index[n_rec:n_rec + got] = recorded
        reference[n_rec:n_rec + got] = exo[2 * (recorded - step), 0:3]
        n_rec += got
        step += done
        if code:
            raise RuntimeError(f"event {code} at step {step}")
    dt = perf() - t0
    return dt, x, rec_x[:n_rec]


def dataset_cost(ctx, n):
    """auvsim.results.make_dataset alone on a record of n + 1 rows (as simulate calls it: views)."""
    rows = n + 1
    rec_x, rec_y = np.random.default_rng(0).normal(size=(rows + 1, NX)), np.ones((rows + 1, NY))
    ref = np.zeros((rows + 1, 3))
    t = ctx.sc.integrator.t_start + np.arange(rows) * ctx.h
    t0 = perf()
    results.make_dataset(t, rec_x[:rows], rec_y[:rows], manifest.STATE_NAMES, manifest.OUTPUT_NAMES, ref[:rows], {})
    return perf() - t0


def exo_cost(ctx, n, chunk=SIM_MODULE.DEFAULT_CHUNK_STEPS):
    """Time of the reference jet alone, chunk by chunk as simulate computes it."""
    sc, h = ctx.sc, ctx.h
    t0 = perf()
    for step in range(0, n, chunk):
        m = min(chunk, n - step)
        sc.exo(sc.integrator.t_start + (2 * step + np.arange(2 * m + 1)) * (h / 2))
    return perf() - t0


def bare_rollout(ctx, n, k=1, touched=True):
    """The bare C rollout: one call over all n steps, inputs and record arrays prepared beforehand.
    touched=True: the record arrays are filled (np.full) before the clock starts, so the C loop
    pays no first-touch page faults (the strict reference of the overhead target); False: fresh
    np.empty arrays, whose pages are first touched inside the timed call, as in simulate."""
    x = ctx.x0.copy()
    hold = np.zeros(len(manifest.HOLD_NAMES))
    det_prev = np.zeros(1)
    rows = n // k + 2
    alloc = (lambda shape: np.full(shape, np.nan)) if touched else np.empty
    rec_x = alloc((rows, NX))
    rec_y = alloc((rows, NY))
    exo = ctx.exo_full[:2 * n + 1]
    t0 = perf()
    done, code, _ = ctx.rollout(x, exo, n, 0, k, rec_x, rec_y, hold, det_prev)
    dt = perf() - t0
    assert done == n and code == 0
    return dt, x


def sim(ctx, n, k=1, progress=False):
    """auvsim.simulate end to end."""
    with open(os.devnull, "w") as null, contextlib.redirect_stderr(null):
        t0 = perf()
        ds = auvsim.simulate(ctx.sc, t_final=n * ctx.h, record_every=k, progress=progress)
        dt = perf() - t0
    assert ds.attrs["completed"] == 1 and ds.attrs["steps_done"] == n
    x = np.array([ds[name].values[-1] for name in manifest.STATE_NAMES])
    return dt, x


def c2_tuned(ctx, n, fn=None):
    """Contender 2 (and 5 with fn=external): one Function call per step, state kept as a DM,
    constant inputs converted once, exo rows passed as NumPy rows."""
    fn = fn or ctx.step
    exo = ctx.exo_full
    p, hold, h = ca.DM(ctx.p), ca.DM.zeros(len(manifest.HOLD_NAMES)), ca.DM(ctx.h)
    t0 = perf()
    x = ca.DM(ctx.x0)
    states = [x]
    for i in range(n):
        x, aux = fn(x, exo[2 * i], exo[2 * i + 1], exo[2 * i + 2], p, hold, h)
        states.append(x)
    dt = perf() - t0
    return dt, np.asarray(x, dtype=float).ravel()


def buffer_loop(ctx, n, fn=None):
    """Contender 2 (or 5 with fn=external) through CasADi's low-overhead FunctionBuffer API:
    NumPy arrays bound once as argument/result memory, one eval() call per step."""
    fn = fn or ctx.step
    buf, evaluate = fn.buffer()
    exo = ctx.exo_full
    x, x_next, aux = ctx.x0.copy(), np.zeros(NX), np.zeros(len(manifest.load()["step_aux_names"]))
    e0, e1, e2 = (np.zeros(len(manifest.EXO_NAMES)) for _ in range(3))
    p, hold, h = ctx.p.copy(), np.zeros(len(manifest.HOLD_NAMES)), np.array([ctx.h])
    for i, a in enumerate((x, e0, e1, e2, p, hold, h)):
        buf.set_arg(i, memoryview(a))
    buf.set_res(0, memoryview(x_next))
    buf.set_res(1, memoryview(aux))
    t0 = perf()
    X = np.empty((n + 1, NX))
    X[0] = x
    for i in range(n):
        e0[:] = exo[2 * i]
        e1[:] = exo[2 * i + 1]
        e2[:] = exo[2 * i + 2]
        evaluate()
        x[:] = x_next
        X[i + 1] = x
    dt = perf() - t0
    return dt, x.copy()


def c2_naive(ctx, n):
    """Contender 2 called as auvsim.backend.CasadiBackend does: NumPy in, NumPy out, checks."""
    step, exo = ctx.step, ctx.exo_full
    p, hold, h = ctx.p, np.zeros(len(manifest.HOLD_NAMES)), ctx.h
    t0 = perf()
    x = ctx.x0.copy()
    X = np.empty((n + 1, NX))
    X[0] = x
    for i in range(n):
        x_next, aux = step(x, exo[2 * i], exo[2 * i + 1], exo[2 * i + 2], p, hold, h)
        x_next = np.asarray(x_next).ravel()
        if math.isnan(float(aux[0])) or not np.all(np.isfinite(x_next)):
            raise RuntimeError("non-finite")
        x = x_next
        X[i + 1] = x
    dt = perf() - t0
    return dt, x


def build_mapaccum(ctx, n):
    if n not in ctx.mapaccum:
        t0 = perf()
        ctx.mapaccum[n] = ctx.step.mapaccum("rollout", n)  # MX Function of n calls of the SX step
        ctx.mapaccum_build_s[n] = perf() - t0
    return ctx.mapaccum[n]


def c3_mapaccum(ctx, n):
    """Contender 3: the whole horizon as one mapaccum call (exo rows as 17 x n matrices)."""
    F = build_mapaccum(ctx, n)
    exo = ctx.exo_full
    t0 = perf()
    e0 = np.ascontiguousarray(exo[0:2 * n:2].T)
    e1 = np.ascontiguousarray(exo[1:2 * n:2].T)
    e2 = np.ascontiguousarray(exo[2:2 * n + 1:2].T)
    x_all, aux = F(ctx.x0, e0, e1, e2, ctx.p, np.zeros(len(manifest.HOLD_NAMES)), ctx.h)
    X = np.asarray(x_all)
    dt = perf() - t0
    return dt, X[:, -1].copy()


def c5_external(ctx, n):
    return c2_tuned(ctx, n, fn=ctx.external)


def c4_numpy(ctx, T, tol=None, t_eval=None):
    """Contender 4: hand-written NumPy right-hand side, solve_ivp RK45."""
    f = numpy_closed_loop.from_scenario(ctx.sc, manifest.STATE_NAMES)
    tol = tol or ctx.numpy_tol
    t0 = perf()
    sol = solve_ivp(f, (0.0, T), ctx.x0, method="RK45", rtol=tol, atol=tol, t_eval=t_eval)
    dt = perf() - t0
    assert sol.success
    return dt, sol.y[:, -1].copy(), {"nfev": int(sol.nfev), "steps": int(sol.t.size - 1), "sol": sol}


def c4_task(ctx, T):
    dt, x, info = c4_numpy(ctx, T)
    return dt, x, {"nfev": info["nfev"], "steps": info["steps"]}


def c4_compiled_rhs(ctx, T):
    """SciPy RK45 at the same tolerance with auvsim's compiled rhs as the callback (SciPy's own cost)."""
    rhs = compiled_rhs_callback(ctx)
    t0 = perf()
    sol = solve_ivp(rhs, (0.0, T), ctx.x0, method="RK45", rtol=ctx.numpy_tol, atol=ctx.numpy_tol)
    dt = perf() - t0
    return dt, sol.y[:, -1].copy(), {"nfev": int(sol.nfev), "steps": int(sol.t.size - 1)}


def compiled_rhs_callback(ctx):
    """solve_ivp right-hand side calling auvsim's compiled rhs (for calibrating the tolerance)."""
    f = numpy_closed_loop.from_scenario(ctx.sc, manifest.STATE_NAMES)
    omega = np.asarray(ctx.sc.disturbance.constant, dtype=float)
    p, hold, vi, kind = ctx.p, np.zeros(len(manifest.HOLD_NAMES)), ctx.vi, manifest.KIND_INDEX["rhs"]
    exo = np.empty(len(manifest.EXO_NAMES))

    def rhs(t, x):
        exo[:12] = np.ravel(f.jet(t))
        exo[12:] = omega
        out = np.empty(NX)
        _core.evaluate(vi, kind, [np.ascontiguousarray(x, dtype=float), exo, p, hold], [out])
        return out

    return rhs


# --------------------------------------------------------------------------------------
# compiling: the shared library for contender 5 and the compiler-flag harness
# --------------------------------------------------------------------------------------
def write_inputs(ctx, path, n, variant_index=None):
    """Inputs of kernel_loop.c and callgrind_child.py (variant index into *their* variant table)."""
    with open(path, "wb") as f:
        f.write(struct.pack("qqd", ctx.vi if variant_index is None else variant_index, n, ctx.h))
        f.write(np.ascontiguousarray(ctx.x0).tobytes())
        f.write(np.ascontiguousarray(ctx.p).tobytes())
        f.write(np.ascontiguousarray(ctx.exo_full[:2 * n + 1]).tobytes())


def kernel_sources(ctx, kdir):
    """C of the benchmark variant's step, outputs and step_record kernels alone, generated by the
    same CasADi from the same derivation (so that each flag set compiles in seconds), and the same
    three for the previous structure (smooth virtual-velocity limit compiled in), with a registry
    naming these two variants (0: now, 1: previous)."""
    cg = ca.CodeGenerator("auvsim_generated.c", {"with_header": True})
    previous = build_functions(ctx.previous_name, ctx.previous_options)
    for funcs in (ctx.funcs, previous):
        for kind in ("step", "outputs", "step_record"):
            cg.add(funcs[kind])
    cg.generate(str(kdir) + "/")
    registry = (REPO / "generated" / "auvsim_registry.h").read_text()
    registry = re.sub(r"#define AUVSIM_VARIANTS\(X\) \\\n(?:    X\(\w+\) \\\n)+",
                      f"#define AUVSIM_VARIANTS(X) \\\\\n    X({ctx.sc.variant}) \\\\\n    X({ctx.previous_name}) \\\\\n",
                      registry)
    assert f"X({ctx.previous_name})" in registry
    (kdir / "auvsim_registry.h").write_text(registry)


def kernel_ops(ctx, kdir):
    """Calls of the C library and divisions in the step kernel's generated C (per RK4 step)."""
    text = (kdir / "auvsim_generated.c").read_text()
    m = re.search(rf"int auvsim_{ctx.sc.variant}_step\(const casadi_real\*\* arg[^{{]*\{{\s*return (casadi_f\d+)\(", text)
    body = text.split(f"static int {m.group(1)}(", 1)[1].split("\n}\n", 1)[0]
    ops = {name: len(re.findall(rf"\b{name}\(", body)) for name in ("sin", "cos", "atan2", "atan", "sqrt", "fabs")}
    ops["divisions"] = body.count("/")
    return {k: v for k, v in ops.items() if v}


def start_compiles(ctx, tmp, pool):
    jobs = {}
    lib = tmp / "libauvsim_generated.so"
    cmd = ["gcc", "-O2", "-fPIC", "-shared", "-o", str(lib), str(REPO / "generated" / "auvsim_generated.c"), "-lm"]
    jobs["external"] = (lib, cmd, pool.submit(timed_run, cmd))
    kdir = tmp / "kernel"
    kdir.mkdir()
    kernel_sources(ctx, kdir)
    ctx.kernel_ops = kernel_ops(ctx, kdir)
    for label, flags in FLAG_SETS.items():
        exe = kdir / ("kernel_" + re.sub(r"[^A-Za-z0-9]+", "_", " ".join(flags)))
        cmd = ["gcc", *flags, "-std=c99", f"-I{kdir}", "-o", str(exe), str(HERE / "kernel_loop.c"),
               str(kdir / "auvsim_generated.c"), "-lm"]
        jobs[label] = (exe, cmd, pool.submit(timed_run, cmd))
    return jobs


def timed_run(cmd):
    t0 = perf()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return perf() - t0


def run_harness(exe, inputs, mode, variant=0):
    """One harness run: (seconds per step, final state). mode: see HARNESS_PREVIOUS."""
    out = subprocess.run([str(exe), str(inputs), "1", str(int(mode)), str(int(variant))], capture_output=True,
                         text=True, check=True)
    fields = out.stdout.split()
    return float(fields[0]) * 1e-9, np.array([float(v) for v in fields[2:]])


# --------------------------------------------------------------------------------------
# suites
# --------------------------------------------------------------------------------------
def run_rounds(name, tasks, rounds, store):
    """Run every task once per round, rotating the order; store[key] gets one value per round."""
    log(f"{name}: {len(tasks)} tasks x {rounds} rounds")
    for r in range(rounds):
        order = tasks[r % len(tasks):] + tasks[:r % len(tasks)]
        t_round = perf()
        for key, fn in order:
            gc.collect()
            out = fn()
            store[key].append(out)
        log(f"  {name} round {r + 1}/{rounds}: {perf() - t_round:.1f} s")


def load_average():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


def tree_state():
    """What the numbers belong to: the generated code's hash and the extension file's mtime."""
    manifest_path = REPO / "generated" / "manifest.json"
    return {"generated_source_sha256": json.loads(manifest_path.read_text()).get("source_sha256"),
            "extension": Path(_core.__file__).name, "extension_mtime": Path(_core.__file__).stat().st_mtime}


def machine_info():
    cpu = ""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    commit = ""
    with contextlib.suppress(Exception):
        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    return {
        "cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
        "platform": platform.platform(), "numpy": np.__version__, "scipy": scipy.__version__,
        "casadi": ca.__version__, "gcc": gcc, "commit": commit,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def callgrind(ctx, tmp):
    if shutil.which("valgrind") is None:
        return {"available": False}
    inputs = tmp / "callgrind_inputs.bin"
    write_inputs(ctx, inputs, CALLGRIND_STEPS)
    so = Path(_core.__file__)

    def count(n, k):
        out = tmp / f"callgrind.{n}.{k}.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-S",
               str(HERE / "callgrind_child.py"), str(so), str(inputs), str(n), str(k)]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode:
            raise RuntimeError(proc.stderr[-2000:])
        text = out.read_text(errors="replace")
        m = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.M)
        return int(m.group(1)), proc.stdout.split()

    log("callgrind: 3 runs")
    t0 = perf()
    base, _ = count(0, 10**9)
    step_only, out_a = count(CALLGRIND_STEPS, 10**9)
    with_rec, out_b = count(CALLGRIND_STEPS, 1)
    x_cg = np.array([float(v) for v in out_a[2:]])
    _, x_ref = bare_rollout(ctx, CALLGRIND_STEPS, k=10**9)
    return {
        "available": True, "steps": CALLGRIND_STEPS, "ir_zero_steps": base, "ir_step_only": step_only,
        "ir_record_every_step": with_rec,
        "instructions_per_step": (step_only - base) / CALLGRIND_STEPS,
        "instructions_per_step_recording": (with_rec - base) / CALLGRIND_STEPS,
        "final_state_equal_to_in_process": bool(np.array_equal(x_cg, x_ref)),
        "seconds": perf() - t0,
    }


# --------------------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------------------
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--out", default=str(REPO / "docs"))
    parser.add_argument("--report-only", action="store_true",
                        help="rewrite performance.md and the figures from an existing performance.json")
    args = parser.parse_args(argv)
    out_dir = Path(args.out)
    import report  # noqa: PLC0415

    if args.report_only:
        R = json.loads((out_dir / "performance.json").read_text())
        report.write(R, out_dir)
        print(report.summary_text(R))
        return
    if args.rounds < 5 and not SMOKE:
        parser.error("--rounds must be at least 5 (medians over at least 5 runs)")
    out_dir.mkdir(parents=True, exist_ok=True)
    started = perf()
    R = {"machine": machine_info(), "load_average_start": load_average(), "rounds": args.rounds,
         "tree_start": tree_state()}
    log("machine:", R["machine"]["cpu"], "cores:", R["machine"]["cores"], "load:", R["load_average_start"])

    ctx = Context(common.scenario())
    sc = ctx.sc
    R["layout"] = {"states": NX, "outputs": NY}
    R["scenario"] = {"base": common.base_name(), "changes": common.SCENARIO_CHANGES, "h": ctx.h,
                     "t_final": common.T_FINAL,
                     "steps": N_FULL, "variant": sc.variant}

    # ---- the scenario runs the whole horizon; the paper's corners do not ----------------
    ds = auvsim.simulate(sc, record_every=100, progress=False)
    X = np.column_stack([ds[n].values for n in manifest.STATE_NAMES])
    R["scenario"].update(completed=int(ds.attrs["completed"]), steps_done=int(ds.attrs["steps_done"]),
                         all_finite=bool(np.isfinite(X).all()), max_E_m=float(ds["E"].max()),
                         max_abs_theta_deg=float(np.degrees(np.abs(ds["theta"]).max())))
    assert R["scenario"]["completed"] and R["scenario"]["steps_done"] == N_FULL and R["scenario"]["all_finite"]
    corners = {}
    for label, extra in common.CORNER_ATTEMPTS.items():
        d = auvsim.simulate(common.corner_scenario(extra), record_every=1000, progress=False)
        corners[label] = {"completed": int(d.attrs["completed"]), "steps_done": int(d.attrs["steps_done"]),
                          "event": d.attrs["event"], "t_end_s": float(d["time"].values[-1])}
    R["corner_attempts"] = corners
    # the built-in "paper" scenario as shipped, if it is a different closed loop
    dflt = None
    sc_default = common.default_scenario()
    if sc_default.variant != sc.variant:
        d = auvsim.simulate(sc_default, record_every=100, progress=False)
        R["default_scenario"] = {"variant": sc_default.variant, "description": sc_default.description,
                                 "completed": int(d.attrs["completed"]), "steps_done": int(d.attrs["steps_done"]),
                                 "event": d.attrs["event"], "max_E_m": float(d["E"].max())}
        if d.attrs["completed"] and d.attrs["steps_done"] == N_FULL:
            dflt = Context(sc_default)
            _, xa, _ = c1_rollout(dflt, 2000)
            R["default_scenario"]["equality"] = {
                key: float(np.max(np.abs(fn(dflt, 2000)[1] - xa)))
                for key, fn in (("c2", c2_tuned), ("c3", c3_mapaccum), ("simulate", sim))}
            build_mapaccum(dflt, DFLT_C3)
        log("default paper scenario:", R["default_scenario"])
    log("scenario completes", N_FULL, "steps; corner attempts:",
        {k: (v["event"], round(v["t_end_s"], 1)) for k, v in corners.items()})

    tmp = Path(tempfile.mkdtemp(prefix="auvsim-bench-"))
    try:
        pool = ThreadPoolExecutor(2)
        jobs = start_compiles(ctx, tmp, pool)  # compiles overlap the untimed accuracy work below
        accuracy(ctx, R)
        compile_info = {}
        for label, (path, cmd, fut) in jobs.items():
            shown = [c if not c.startswith(("/", "-I/")) else Path(c.lstrip("-I")).name for c in cmd]
            compile_info[label] = {"command": " ".join(shown), "seconds": fut.result()}
        pool.shutdown()
        R["compile"] = compile_info
        R["kernel_ops"] = ctx.kernel_ops
        ctx.external = ca.external(f"auvsim_{sc.variant}_step", str(jobs["external"][0]))
        harness_inputs = tmp / "harness_inputs.bin"
        write_inputs(ctx, harness_inputs, HARNESS_STEPS, variant_index=0)  # the harness's own registry

        equality_checks(ctx, R, jobs, harness_inputs)
        # the paper's own reference (corners, limits 500/100/100) over its first 120 000 steps
        sc_paper = common.corner_scenario(common.CORNER_ATTEMPTS["tau_max 500/100/100"])
        n_paper = 120_000
        exo_paper = sc_paper.exo(np.arange(2 * n_paper + 1) * (ctx.h / 2))
        p_paper = sc_paper.param_vector()

        def bare_paper():
            x = sc_paper.initial_state()
            t0 = perf()
            done, code, _ = _core.rollout(ctx.vi, x, exo_paper, p_paper, np.zeros(4), 0, n_paper, ctx.h, 0, 10**9,
                                          np.empty((0, NX)), np.empty((0, NY)), ctx.theta_limit, 0.0, False,
                                          np.zeros(1))
            assert done == n_paper and code == 0
            return perf() - t0
        for n in C3_POINTS:
            build_mapaccum(ctx, n)
        R["mapaccum_build_s"] = {str(n): s for n, s in ctx.mapaccum_build_s.items()}

        # ---- suite A: contenders, horizons, overhead --------------------------------
        A = defaultdict(list)
        tasks = []
        for n in C1_POINTS:
            tasks.append((f"c1@{n}", lambda n=n: c1_rollout(ctx, n)[0]))
        tasks += [
            (f"c1k100@{N_FULL}", lambda: c1_rollout(ctx, N_FULL, k=100)[0]),
            (f"bare@{N_FULL}", lambda: bare_rollout(ctx, N_FULL)[0]),
            (f"barefresh@{N_FULL}", lambda: bare_rollout(ctx, N_FULL, touched=False)[0]),
            (f"barek100@{N_FULL}", lambda: bare_rollout(ctx, N_FULL, k=100)[0]),
            (f"barenorec@{n_paper}", lambda: bare_rollout(ctx, n_paper, k=10**9)[0]),
            (f"barepaper@{n_paper}", bare_paper),
            (f"sim@{N_FULL}", lambda: sim(ctx, N_FULL)[0]),
            (f"simprogress@{N_FULL}", lambda: sim(ctx, N_FULL, progress=True)[0]),
            (f"simk100@{N_FULL}", lambda: sim(ctx, N_FULL, k=100, progress=True)[0]),
        ]
        if dflt is not None:
            tasks += [
                (f"d:c1@{N_FULL}", lambda: c1_rollout(dflt, N_FULL)[0]),
                (f"d:bare@{N_FULL}", lambda: bare_rollout(dflt, N_FULL)[0]),
                (f"d:simprogress@{N_FULL}", lambda: sim(dflt, N_FULL, progress=True)[0]),
                (f"d:exo@{N_FULL}", lambda: exo_cost(dflt, N_FULL)),
                (f"d:c2@{DFLT_C2}", lambda: c2_tuned(dflt, DFLT_C2)[0]),
                (f"d:c3@{DFLT_C3}", lambda: c3_mapaccum(dflt, DFLT_C3)[0]),
            ]
        tasks += [
            (f"exo@{N_FULL}", lambda: exo_cost(ctx, N_FULL)),
            (f"dataset@{N_FULL}", lambda: dataset_cost(ctx, N_FULL)),
        ]
        tasks += [(f"c2@{n}", lambda n=n: c2_tuned(ctx, n)[0]) for n in C2_POINTS]
        tasks += [(f"c2naive@{n}", lambda n=n: c2_naive(ctx, n)[0]) for n in C2N_POINTS]
        tasks += [(f"c3@{n}", lambda n=n: c3_mapaccum(ctx, n)[0]) for n in C3_POINTS]
        tasks += [(f"c5@{n}", lambda n=n: c5_external(ctx, n)[0]) for n in C5_POINTS]
        tasks += [(f"c2buf@{n}", lambda n=n: buffer_loop(ctx, n)[0]) for n in C2B_POINTS]
        tasks += [(f"c5buf@{n}", lambda n=n: buffer_loop(ctx, n, ctx.external)[0]) for n in C5B_POINTS]
        for T in C4_HORIZONS:
            tasks.append((f"c4@{T}", lambda T=T: c4_task(ctx, T)))
        tasks.append((f"c4cb@{C4CB_T}", lambda: c4_compiled_rhs(ctx, C4CB_T)))
        for label in FLAG_SETS:
            exe = jobs[label][0]
            for mode in (0, 1):  # step only; step_record at every step (the extension's recording loop)
                tasks.append((f"harness[{label}]rec{mode}",
                              lambda exe=exe, mode=mode: run_harness(exe, harness_inputs, mode)[0]))
        # the previous runtime, same harness, the extension's flags: the step with the smooth
        # virtual-velocity limit compiled in (variant 1), and recording by outputs + step (mode 2)
        exe = jobs[HARNESS_BASE][0]
        for variant, mode in HARNESS_PREVIOUS:
            tasks.append((f"harness[{HARNESS_BASE}]v{variant}rec{mode}",
                          lambda variant=variant, mode=mode: run_harness(exe, harness_inputs, mode, variant)[0]))
        run_rounds("A contenders", tasks, args.rounds, A)
        R["suite_A_raw"] = {k: [v if not isinstance(v, tuple) else v[0] for v in vals] for k, vals in A.items()}
        R["paper_reference_check"] = {
            "steps": n_paper,
            "us_per_step_paper_reference": med(A[f"barepaper@{n_paper}"]) / n_paper * 1e6,
            "us_per_step_benchmark": med(A[f"barenorec@{n_paper}"]) / n_paper * 1e6}
        del exo_paper
        R["c4_runs"] = {k: [{"seconds": v[0], **v[2]} for v in vals] for k, vals in A.items() if k.startswith("c4")}

        # one run of mapaccum over the whole horizon (checks the linear scaling of 3)
        _, x1, _ = c1_rollout(ctx, N_FULL, k=N_FULL)
        R["full_horizon_single"] = {}
        if not SMOKE:
            log("contender 3 over the full horizon (one run)")
            dt, x3 = c3_mapaccum(ctx, N_FULL)
            R["full_horizon_single"]["c3"] = {"seconds": dt, "build_s": ctx.mapaccum_build_s[N_FULL],
                                              "max_abs_diff_vs_c1": float(np.abs(x3 - x1).max())}
            del ctx.mapaccum[N_FULL]
        if args.full:
            for key, fn in (("c2", c2_tuned), ("c5", c5_external)):
                log(f"contender {key[1]} over the full horizon (one run)")
                dt, xk = fn(ctx, N_FULL)
                R["full_horizon_single"][key] = {"seconds": dt, "max_abs_diff_vs_c1": float(np.abs(xk - x1).max())}

        # ---- suite B: recording interval ---------------------------------------------
        B = defaultdict(list)
        tasks = []
        for k in RECORD_EVERY:
            tasks.append((f"sim k={k}", lambda k=k: sim(ctx, N_FULL, k=k, progress=True)[0]))
            tasks.append((f"bare k={k}", lambda k=k: bare_rollout(ctx, N_FULL, k=k)[0]))
        run_rounds("B record interval", tasks, args.rounds, B)
        R["suite_B_raw"] = dict(B)

        # ---- suite C: batches on threads ---------------------------------------------
        R["batch"] = batch_suite(ctx, args.rounds)

        # ---- suite D: memory ---------------------------------------------------------
        R["memory"] = memory_suite(args.rounds)

        # ---- instruction counts --------------------------------------------------------
        R["casadi_instructions"] = casadi_instructions(ctx)
        R["callgrind"] = callgrind(ctx, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    R["load_average_end"] = load_average()
    R["tree_end"] = tree_state()
    if R["tree_end"] != R["tree_start"]:
        log("WARNING: generated/ or the compiled extension changed during the run:", R["tree_start"], R["tree_end"])
    R["total_seconds"] = perf() - started
    summarize(ctx, R)
    (out_dir / "performance.json").write_text(json.dumps(report._jsonable(R), indent=1) + "\n")
    report.write(R, out_dir)
    log(f"done in {R['total_seconds']:.0f} s; wrote {out_dir / 'performance.md'}")
    print(report.summary_text(R))


def accuracy(ctx, R):
    """Matched accuracy for contender 4: final-state errors against an h = 0.001 RK4 reference."""
    sc = ctx.sc
    log("accuracy: RK4 reference at h = 0.001 (1.6 million steps)")
    states = lambda ds: np.column_stack([ds[n].values for n in manifest.STATE_NAMES])  # noqa: E731
    t0 = perf()
    ref = auvsim.simulate(sc.updated({"integrator": {"h": 0.001}}), record_every=1000, progress=False)
    ref_s = perf() - t0
    X_ref = states(ref)
    t_ref = ref["time"].values
    x_ref = X_ref[-1]
    d1 = auvsim.simulate(sc, record_every=100, progress=False)
    X1 = states(d1)
    d2 = auvsim.simulate(sc.updated({"integrator": {"h": 0.002}}), record_every=500, progress=False)
    err_rk4 = float(np.linalg.norm(X1[-1] - x_ref))
    err_rk4_002 = float(np.linalg.norm(states(d2)[-1] - x_ref))
    acc = {"reference_seconds": ref_s, "err_rk4_h0.01": err_rk4, "err_rk4_h0.002": err_rk4_002,
           "err_rk4_h0.01_per_state": dict(zip(manifest.STATE_NAMES, np.abs(X1[-1] - x_ref).tolist())),
           "norm": f"Euclidean norm of the final-state difference over the {NX} states (mixed units)"}

    # pointwise: the NumPy right-hand side against auvsim's compiled one
    f = numpy_closed_loop.from_scenario(sc, manifest.STATE_NAMES)
    cb = compiled_rhs_callback(ctx)
    rng = np.random.default_rng(1)
    worst = {0.0: 0.0, 0.05: 0.0, 0.5: 0.0}
    n_points, worst_point = 0, None
    for i in range(0, len(X1), 20):
        for scale in worst:
            x = X1[i] + scale * rng.normal(size=NX)
            t = float(d1["time"].values[i]) + (rng.uniform(0, 1) if scale else 0.0)
            a, b = f(t, x), cb(t, x)
            rel = float(np.max(np.abs(a - b)) / np.max(np.abs(b)))
            if rel > max(worst.values()):
                tau, det, _ = f.control(t, x)
                worst_point = {"rel_diff": rel, "perturbation": scale, "det": float(det),
                               "max_abs_tau": float(np.max(np.abs(tau))), "max_abs_xdot": float(np.max(np.abs(b)))}
            worst[scale] = max(worst[scale], rel)
            n_points += 1
    acc["numpy_rhs_vs_compiled_rhs"] = {"points": n_points, "max_rel_diff": max(worst.values()),
                                        "max_rel_diff_by_perturbation": {str(k): v for k, v in worst.items()},
                                        "worst_point": worst_point}
    worst = max(worst.values())
    log(f"  NumPy rhs vs compiled rhs at {n_points} states: max relative difference {worst:.2e}")

    # calibrate the RK45 tolerance (rtol = atol) on the full horizon with the compiled rhs
    # as callback (same function to rounding, so the same steps, 30x cheaper than NumPy)
    cal = []
    chosen = None
    for j in range(1, -6, -1):
        tol = float(f"{err_rk4 * 1.5 ** j:.3g}")
        t0 = perf()
        sol = solve_ivp(cb, (0.0, common.T_FINAL), ctx.x0, method="RK45", rtol=tol, atol=tol)
        err = float(np.linalg.norm(sol.y[:, -1] - x_ref))
        steps_at = {str(T): int(np.searchsorted(sol.t, T)) for T in (*C4_HORIZONS, 20.0, 100.0, 400.0, 800.0, 1600.0)}
        cal.append({"tol": tol, "err": err, "nfev": int(sol.nfev), "steps": int(sol.t.size - 1),
                    "seconds": perf() - t0, "steps_before_t": steps_at})
        log(f"  RK45 tol {tol:.3g}: error {err:.3g} (RK4 h=0.01: {err_rk4:.3g}), nfev {sol.nfev}")
        if err <= err_rk4:
            chosen = cal[-1]
            break
    if chosen is None:
        raise RuntimeError("no tolerance matched the RK4 accuracy")
    ctx.numpy_tol = chosen["tol"]
    acc["calibration"] = cal
    acc["chosen"] = chosen

    # the NumPy contender computes the same trajectory: 20 s, states every second
    T_check = 20.0
    grid = np.arange(0.0, T_check + 0.5, 1.0)
    _, _, info = c4_numpy(ctx, T_check, t_eval=grid)
    Y = info["sol"].y.T
    i1 = np.searchsorted(d1["time"].values, grid)
    i_ref = np.searchsorted(t_ref, grid)
    acc["numpy_trajectory_check"] = {
        "T": T_check, "nfev": info["nfev"],
        "max_abs_diff_vs_auvsim_rk4": float(np.max(np.abs(Y - X1[i1]))),
        "max_abs_diff_vs_reference": float(np.max(np.abs(Y - X_ref[i_ref]))),
        "max_abs_diff_auvsim_rk4_vs_reference": float(np.max(np.abs(X1[i1] - X_ref[i_ref]))),
        "max_abs_state_change": float(np.max(np.abs(Y - Y[0]))),
    }
    log("  NumPy RK45 vs auvsim over 20 s:", acc["numpy_trajectory_check"])
    R["accuracy"] = acc


def equality_checks(ctx, R, jobs, harness_inputs):
    """Before timing: every contender computes the same states as auvsim."""
    n = 2000
    _, x1, rec = c1_rollout(ctx, n)
    checks = {}
    for key, fn in (("c2", c2_tuned), ("c2naive", c2_naive), ("c2buf", buffer_loop), ("c3", c3_mapaccum),
                    ("c5", c5_external), ("c5buf", lambda c, n: buffer_loop(c, n, c.external))):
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
    _, xb = bare_rollout(ctx, HARNESS_STEPS, k=10**9)
    _, xb_rec = bare_rollout(ctx, HARNESS_STEPS, k=1)
    record["final_state_recording_vs_not_bitwise_equal"] = bool(np.array_equal(xb, xb_rec))
    record["final_state_recording_vs_not_max_abs_diff"] = float(np.max(np.abs(xb - xb_rec)))
    harness = {}
    runs = [(label, 0, 0) for label in FLAG_SETS] + [(label, 0, 1) for label in FLAG_SETS]
    runs += [(HARNESS_BASE, v, mode) for v, mode in HARNESS_PREVIOUS]
    for label, variant, mode in runs:
        _, xh = run_harness(jobs[label][0], harness_inputs, mode, variant)
        harness[f"{label} v{variant} mode{mode}"] = {"flags": label, "variant": variant, "mode": mode,
                                                     "bitwise_equal": bool(np.array_equal(xh, xb)),
                                                     "max_abs_diff": float(np.max(np.abs(xh - xb)))}
    R["equality"] = {"steps": n, "max_abs_diff_final_state_vs_c1": checks, "record": record,
                     "harness_vs_extension": harness, "harness_steps": HARNESS_STEPS}
    log("equality checks (max abs diff of the state after 2000 steps):", checks, record)
    log("harness vs extension:", {k: v["bitwise_equal"] for k, v in harness.items()})


def batch_suite(ctx, rounds):
    def simulate_all(scs, threads, k=None):
        def one(s):
            ds = auvsim.simulate(s, progress=False, record_every=k)
            return int(ds.attrs["completed"])

        t0 = perf()
        with ThreadPoolExecutor(threads) as ex:
            done = list(ex.map(one, scs))
        dt = perf() - t0
        assert all(done)
        return dt

    def bare_pair(threads):
        t0 = perf()
        with ThreadPoolExecutor(threads) as ex:
            list(ex.map(lambda _: bare_rollout(ctx, N_FULL, k=10**9), range(2)))
        return perf() - t0

    target = common.batch_scenarios(BATCH_TARGET_N)
    sweep = common.batch_scenarios(max(BATCH_SIZES), t_final=BATCH_SWEEP_T)
    C = defaultdict(list)
    tasks = [(f"target threads={t}", lambda t=t: simulate_all(target, t)) for t in (1, 2)]
    tasks += [(f"target k=100 threads={t}", lambda t=t: simulate_all(target, t, k=100)) for t in (1, 2)]
    tasks += [(f"bare pair threads={t}", lambda t=t: bare_pair(t)) for t in (1, 2)]
    tasks += [(f"sweep n={n} threads={t}", lambda n=n, t=t: simulate_all(sweep[:n], t))
              for n in BATCH_SIZES for t in (1, 2)]
    run_rounds("C batch", tasks, rounds, C)
    return {"raw": dict(C), "target_scenarios": BATCH_TARGET_N, "sweep_t_final": BATCH_SWEEP_T}


def memory_suite(rounds):
    modes = ["baseline", "run"]
    log(f"D memory: {len(modes)} subprocesses x {rounds} rounds")
    raw = defaultdict(list)
    for r in range(rounds):
        for mode in modes[r % len(modes):] + modes[:r % len(modes)]:
            # Started through sh, which forks it: on Linux ru_maxrss survives execve, so a process
            # exec'd straight from this (large) one would report this process's peak as its own.
            cmd = f'"{sys.executable}" "{HERE / "memory_child.py"}" {mode}; exit $?'
            proc = subprocess.run(["/bin/sh", "-c", cmd], capture_output=True, text=True, cwd=str(REPO))
            if proc.returncode:
                raise RuntimeError(proc.stderr[-3000:])
            raw[mode].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    return {"raw": dict(raw)}


def casadi_instructions(ctx):
    """Function.n_instructions() of every generated kind, with and without CSE, for the law as
    generated now and with the smooth virtual-velocity limit compiled in (the structure before
    commit 8ee1a7d)."""
    out = {}
    for structure, name, options, funcs in (("now", ctx.sc.variant, ctx.options, ctx.funcs),
                                            ("previous", ctx.previous_name, ctx.previous_options, None)):
        funcs = funcs or build_functions(name, options)
        f_nocse = build_functions(name, options, cse=False)
        out[structure] = {kind: {"cse": int(funcs[kind].n_instructions()), "no_cse": int(f_nocse[kind].n_instructions())}
                          for kind in ("rhs", "step", "outputs", "step_record", "control")}
    out["options_now"] = dataclasses.asdict(ctx.options)
    return out


# --------------------------------------------------------------------------------------
# summary numbers
# --------------------------------------------------------------------------------------
def summarize(ctx, R):
    A = R["suite_A_raw"]
    rounds = R["rounds"]
    per_round = lambda key, scale=1.0: [v * scale for v in A[key]]  # noqa: E731
    c1 = per_round(f"c1@{N_FULL}")
    nfev_full = R["accuracy"]["chosen"]["nfev"]
    T4 = max(C4_HORIZONS)
    c4_runs = R["c4_runs"][f"c4@{T4}"]
    contenders = {
        "1": ("auvsim compiled rollout, as simulate calls it (record every step)", c1, N_FULL),
        "1 (record every 100th)": ("auvsim compiled rollout, record every 100th step",
                                   per_round(f"c1k100@{N_FULL}"), N_FULL),
        "1 simulate": ("auvsim.simulate, progress off (record every step)", per_round(f"sim@{N_FULL}"), N_FULL),
        "1 simulate, progress on": ("auvsim.simulate, progress bar on", per_round(f"simprogress@{N_FULL}"), N_FULL),
        "bare C rollout": ("one _core.rollout call over all steps (record every step)", per_round(f"bare@{N_FULL}"), N_FULL),
        "2": ("CasADi step Function per step from Python (DM state, constants converted once)",
              per_round(f"c2@{max(C2_POINTS)}", N_FULL / max(C2_POINTS)), max(C2_POINTS)),
        "2 (naive)": ("CasADi step per step, NumPy in/out (as auvsim.backend.CasadiBackend)",
                      per_round(f"c2naive@{max(C2N_POINTS)}", N_FULL / max(C2N_POINTS)), max(C2N_POINTS)),
        "3": ("step.mapaccum(N), one in-process evaluation", per_round(f"c3@{max(C3_POINTS)}", N_FULL / max(C3_POINTS)),
              max(C3_POINTS)),
        "4": ("NumPy rhs + scipy solve_ivp RK45, matched accuracy",
              [run["seconds"] / run["nfev"] * nfev_full for run in c4_runs], T4),
        "4 (compiled rhs)": ("SciPy RK45, same tolerance, auvsim's compiled rhs as callback",
                             [run["seconds"] / run["nfev"] * nfev_full for run in R["c4_runs"][f"c4cb@{C4CB_T}"]],
                             C4CB_T),
        "5": ("casadi.external of the compiled library, per step from Python",
              per_round(f"c5@{max(C5_POINTS)}", N_FULL / max(C5_POINTS)), max(C5_POINTS)),
        "2 (buffer API)": ("CasADi step per step through Function.buffer() (bound NumPy arrays)",
                           per_round(f"c2buf@{max(C2B_POINTS)}", N_FULL / max(C2B_POINTS)), max(C2B_POINTS)),
        "5 (buffer API)": ("casadi.external per step through Function.buffer()",
                           per_round(f"c5buf@{max(C5B_POINTS)}", N_FULL / max(C5B_POINTS)), max(C5B_POINTS)),
    }
    table = {}
    for key, (desc, vals, measured_on) in contenders.items():
        ratios = [v / c for v, c in zip(vals, c1)]
        table[key] = {"description": desc, "seconds_full": med(vals), "min": min(vals), "max": max(vals),
                      "us_per_step": med(vals) / N_FULL * 1e6, "measured_on": measured_on,
                      "ratio_vs_1_median_of_rounds": med(ratios),
                      "ratio_vs_1_of_medians": med(vals) / med(c1), "runs": len(vals)}
    R["table"] = table

    # linearity: cost per step at each horizon
    lin = {}
    for prefix, points in (("c1", C1_POINTS), ("c2", C2_POINTS), ("c2naive", C2N_POINTS), ("c2buf", C2B_POINTS),
                           ("c3", C3_POINTS), ("c5", C5_POINTS), ("c5buf", C5B_POINTS)):
        lin[prefix] = {str(n): med(A[f"{prefix}@{n}"]) / n * 1e6 for n in points}
    lin["c4_us_per_nfev"] = {str(T): med([r["seconds"] / r["nfev"] for r in R["c4_runs"][f"c4@{T}"]]) * 1e6
                             for T in C4_HORIZONS}
    lin["c4_nfev"] = {str(T): med([r["nfev"] for r in R["c4_runs"][f"c4@{T}"]]) for T in C4_HORIZONS}
    R["linearity_us_per_step"] = lin

    if f"d:c1@{N_FULL}" in A:
        d1 = per_round(f"d:c1@{N_FULL}")
        rows = {
            "1": ("compiled rollout as simulate calls it (record every step)", d1),
            "1 simulate, progress on": ("auvsim.simulate", per_round(f"d:simprogress@{N_FULL}")),
            "bare C rollout": ("one _core.rollout call", per_round(f"d:bare@{N_FULL}")),
            "2": ("CasADi step per step (tuned)", per_round(f"d:c2@{DFLT_C2}", N_FULL / DFLT_C2)),
            "3": ("step.mapaccum(N)", per_round(f"d:c3@{DFLT_C3}", N_FULL / DFLT_C3)),
        }
        R["default_table"] = {
            key: {"description": desc, "seconds_full": med(vals), "us_per_step": med(vals) / N_FULL * 1e6,
                  "ratio_vs_1_median_of_rounds": med([v / c for v, c in zip(vals, d1)])}
            for key, (desc, vals) in rows.items()}
        R["default_table"]["overhead"] = med([s / b for s, b in zip(rows["1 simulate, progress on"][1],
                                                                    rows["bare C rollout"][1])])
        R["default_table"]["exo_seconds"] = med(per_round(f"d:exo@{N_FULL}"))
    R["exo_seconds"] = med(per_round(f"exo@{N_FULL}"))
    # where simulate's extra time goes (record every step; medians of pieces timed in the same rounds)
    bare_m = med(per_round(f"bare@{N_FULL}"))
    P = {"bare": bare_m, "bare_fresh": med(per_round(f"barefresh@{N_FULL}")), "c1": med(c1),
         "simulate": med(per_round(f"simprogress@{N_FULL}")), "simulate_no_progress": med(per_round(f"sim@{N_FULL}")),
         "exo": R["exo_seconds"], "dataset": med(per_round(f"dataset@{N_FULL}"))}
    P["first_touch"] = P["bare_fresh"] - P["bare"]  # page faults of the fresh record inside the C loop
    P["c1_minus_bare_fresh"] = P["c1"] - P["bare_fresh"]  # jet of every chunk + Python chunk loop
    P["chunk_loop_rest"] = P["c1_minus_bare_fresh"] - P["exo"]
    P["simulate_minus_c1"] = P["simulate"] - P["c1"]  # dataset, progress bar, final outputs, attributes
    R["overhead_parts"] = P

    # targets
    sim_p = per_round(f"simprogress@{N_FULL}")
    bare = per_round(f"bare@{N_FULL}")
    overhead = [s / b for s, b in zip(sim_p, bare)]
    overhead_k100 = [s / b for s, b in zip(per_round(f"simk100@{N_FULL}"), per_round(f"barek100@{N_FULL}"))]
    mem = R["memory"]["raw"]
    base = med([m["maxrss_bytes"] for m in mem["baseline"]])
    run = med([m["maxrss_bytes"] for m in mem["run"]])
    recorded = mem["run"][0]["recorded_bytes"]
    rows = mem["run"][0]["rows"]
    C = R["batch"]["raw"]
    speedup = [a / b for a, b in zip(C["target threads=1"], C["target threads=2"])]
    speedup_k100 = [a / b for a, b in zip(C["target k=100 threads=1"], C["target k=100 threads=2"])]
    ceiling = [a / b for a, b in zip(C["bare pair threads=1"], C["bare pair threads=2"])]
    R["derived"] = {
        "overhead_per_round": overhead,
        "overhead_no_progress_per_round": [s / b for s, b in zip(per_round(f"sim@{N_FULL}"), bare)],
        "overhead_vs_fresh_per_round": [s / b for s, b in zip(sim_p, per_round(f"barefresh@{N_FULL}"))],
        "overhead_k100_per_round": overhead_k100,
        "memory": {"baseline_bytes": base, "run_bytes": run,
                   "recorded_bytes": recorded, "rows": rows,
                   "recorder_bytes": (NX + NY + 1 + 3) * (N_FULL + 2) * 8,  # x, y, index, reference
                   "run_over_recorded": (run - base) / recorded},
        "batch_speedup_per_round": speedup, "batch_speedup_k100_per_round": speedup_k100,
        "machine_ceiling_per_round": ceiling,
        "batch_over_ceiling_per_round": [a / c for a, c in zip(speedup, ceiling)],
    }
    t = table
    R["targets"] = {
        "1 >= 100x faster than 2": {"measured": t["2"]["ratio_vs_1_median_of_rounds"], "target": TARGETS["vs2"]},
        "1 >= 30x faster than 4": {"measured": t["4"]["ratio_vs_1_median_of_rounds"], "target": TARGETS["vs4"]},
        "1 >= 3x faster than 3": {"measured": t["3"]["ratio_vs_1_median_of_rounds"], "target": TARGETS["vs3"]},
        "simulate <= 1.15x bare rollout": {"measured": med(overhead), "target": TARGETS["overhead"], "upper": True},
        "peak RSS <= baseline + 1.5x recorded": {"measured": (run - base) / recorded, "target": TARGETS["memory"],
                                                 "upper": True},
        "2 threads >= 1.8x throughput of 1": {"measured": med(speedup), "target": TARGETS["batch"]},
    }
    for v in R["targets"].values():
        v["pass"] = bool(v["measured"] <= v["target"]) if v.get("upper") else bool(v["measured"] >= v["target"])
    R["rounds"] = rounds


if __name__ == "__main__":
    main()
