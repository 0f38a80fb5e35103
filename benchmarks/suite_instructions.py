"""Instruction counts: CasADi's of every generated kind (with and without CSE, the law now and the
previous structure), and the machine's per RK4 step by valgrind --tool=callgrind."""

from __future__ import annotations

import dataclasses
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import common
import numpy as np
import settings
from contenders import bare_rollout
from native import write_inputs

from auvsim.core import _core
from derivation.closed_loop import build_functions

HERE = Path(__file__).resolve().parent
KINDS = ("rhs", "step", "outputs", "step_record", "control")
perf = time.perf_counter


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
                          for kind in KINDS}
    out["options_now"] = dataclasses.asdict(ctx.options)
    return out


def callgrind(ctx, tmp):
    if shutil.which("valgrind") is None:
        return {"available": False}
    n_steps = settings.CALLGRIND_STEPS
    inputs = tmp / "callgrind_inputs.bin"
    write_inputs(ctx, inputs, n_steps)
    so = Path(_core.__file__)

    def count(n, k):
        out = tmp / f"callgrind.{n}.{k}.out"
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable, "-S",
               str(HERE / "callgrind_child.py"), str(so), str(inputs), str(n), str(k), repr(ctx.settings.tolist())]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode:
            raise RuntimeError(proc.stderr[-2000:])
        text = out.read_text(errors="replace")
        m = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.M)
        return int(m.group(1)), proc.stdout.split()

    common.log("callgrind: 3 runs")
    t0 = perf()
    base, _ = count(0, settings.NEVER)
    step_only, out_a = count(n_steps, settings.NEVER)
    with_rec, out_b = count(n_steps, 1)
    x_cg = np.array([float(v) for v in out_a[2:]])
    _, x_ref = bare_rollout(ctx, n_steps, k=settings.NEVER)
    return {
        "available": True, "steps": n_steps, "ir_zero_steps": base, "ir_step_only": step_only,
        "ir_record_every_step": with_rec,
        "instructions_per_step": (step_only - base) / n_steps,
        "instructions_per_step_recording": (with_rec - base) / n_steps,
        "final_state_equal_to_in_process": bool(np.array_equal(x_cg, x_ref)),
        "seconds": perf() - t0,
    }
