#!/usr/bin/env python
"""Tuning benchmarks (issue 13): the cost of an exact gradient against plain runs, threads, finite
differences and CasADi's in-process AD; the compile time of the sensitivity kernels. Every ratio is
measured in this run, side by side; nothing here is a test.

    python benchmarks/tuning.py            # about 6 minutes on 2 cores
    python benchmarks/tuning.py --report-only

Writes docs/tuning_performance.json (the measurements, the settings and the targets) and renders
docs/tuning_performance.md from that file alone.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent

import common  # noqa: E402
import numpy as np  # noqa: E402

import auvsim  # noqa: E402
from auvsim import manifest  # noqa: E402
from auvsim.tune import objectives, sensitivity  # noqa: E402

SETTINGS = {
    "scenario": "paper_remedied",     # the default scenario, 1600 s at h = 0.01 s
    "params": ["k1", "k2", "k3", "k4", "k5", "c_u", "A_u", "A_q", "A_r", "filter_omega"],
    "objective": "corner_pnorm=1,input_energy=1,beyond_limits=0.01",
    "rounds": 3,                      # each configuration once per round, the order rotating
    "single_runs": 5,                 # plain and bare runs timed in a row, their mean per round
    "thread_pairs": 3,                # per round: the gradient on 1 and on 2 threads, alternating, this many times
    "fd_relative_step": 1e-6,         # forward differences: theta_i (1 + step)
    "casadi_steps": [2000, 20000, 160000],  # horizons of CasADi's in-process AD (fresh processes; 160000 = all)
    "casadi_memory_limit_gb": 4.0,    # what a process may take on this shared machine
}
TARGETS = {
    "gradient_ratio": {"at_most": 12.0,
                       "text": "gradient wrt 10 parameters (forward mode, 1 thread) <= 12x one plain run"},
    "threads_speedup": {"at_least": 1.8, "text": "directions on 2 threads >= 1.8x faster than on 1"},
    "adjoint_ratio": {"at_most": 12.0,
                      "text": "the same gradient by the adjoint sweep (reverse mode, 1 thread) <= 12x one plain run"},
}
OUT = REPO / "docs"


def log(*a):
    print(f"[{time.strftime('%H:%M:%S')}]", *a, flush=True)


def timed(fn):
    started = time.perf_counter()
    fn()
    return time.perf_counter() - started


def fd_gradient(sc, objective, names):
    """Forward differences of the objective (11 runs of the objective), and their wall time."""
    p0 = sc.param_vector()
    theta = np.array([p0[manifest.PARAM.index(n)] for n in names])
    started = time.perf_counter()
    f0 = objectives.value_and_gradient(objective, sc, names[:1]).value
    grad = np.empty(len(names))
    for i in range(len(names)):
        t = theta.copy()
        step = SETTINGS["fd_relative_step"] * theta[i]
        t[i] += step
        p = sensitivity.apply_parameters(p0, names, t)
        grad[i] = (objectives.value_and_gradient(objective, sc, names[:1], p=p).value - f0) / step
    return grad, time.perf_counter() - started


CASADI_CHILD = r"""
import json, resource, sys, time
n, names, text, limit = int(sys.argv[1]), sys.argv[2].split(","), sys.argv[3], int(float(sys.argv[4]))
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))  # what a process may take on this shared machine
import casadi as ca, numpy as np, auvsim
from auvsim import exogenous, manifest, objectives, sensitivity
sc = auvsim.load_scenario("paper_remedied")
sc = sc.updated({"integrator": {"t_final": n * sc.integrator.h}})
cp = objectives.cost_parameters(objectives.parse(text), sc)
started = time.perf_counter()
step = sensitivity.casadi_functions(sc.variant)["cost_step"]
p0 = sc.param_vector()
theta0 = np.array([p0[manifest.PARAM.index(k)] for k in names])
theta = ca.MX.sym("theta", len(names))
p = ca.DM(p0) + ca.mtimes(ca.DM(sensitivity.seed_matrix(names).T), theta - theta0)
rows = exogenous.ExoRows(sc, n).rows(0, n)
xa = ca.DM(np.r_[sc.initial_state(), np.zeros(len(sensitivity.COST))])
hold = ca.DM.zeros(len(manifest.HOLD))
for i in range(n):
    xa = step(xa, rows[2 * i], rows[2 * i + 1], rows[2 * i + 2], p, hold, sc.integrator.h, cp)
f = ca.Function("chain", [theta], [xa[len(manifest.STATE):], ca.jacobian(xa[len(manifest.STATE):], theta)])
built = time.perf_counter()
value, jac = f(theta0)
done = time.perf_counter()
ours = sensitivity.run(sc, names, cp)
rel = float(np.max(np.abs(np.asarray(jac) - ours.dcosts[-1])) / np.max(np.abs(np.asarray(jac))))
print(json.dumps({"steps": n, "build_s": built - started, "evaluate_s": done - built,
                  "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "relative_difference_to_ours": rel}))
"""


def casadi_ad(n):
    """CasADi's own AD of an n-step chain of the augmented step, in a fresh process whose address
    space is limited to ``casadi_memory_limit_gb``; a horizon that does not fit is recorded as failed."""
    limit = SETTINGS["casadi_memory_limit_gb"] * 2**30
    out = subprocess.run([sys.executable, "-c", CASADI_CHILD, str(n), ",".join(SETTINGS["params"]),
                          SETTINGS["objective"], str(limit)], capture_output=True, text=True)
    if out.returncode != 0:
        last = (out.stderr.strip().splitlines() or ["(no message)"])[-1]
        return {"steps": n, "failed": f"exit status {out.returncode}: {last[:200]}"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def compile_seconds():
    """CPU seconds to compile each generated file with the extension's flags (-O2, hidden symbols)."""
    include = sysconfig.get_paths()["include"]
    files = sorted(p.name for p in (REPO / "generated").glob("*.c"))  # every family's and the tuning's
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name in files:
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(["cc", "-O2", "-fPIC", "-fvisibility=hidden", "-std=c99", "-w", f"-I{include}",
                            f"-I{REPO / 'generated'}", "-c", str(REPO / "generated" / name), "-o",
                            str(Path(tmp) / "x.o")], check=True)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            out[name] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            log("compile", name, f"{out[name]:.1f} s")
    return out


def generic_gradient(objective, sc, names):
    """The 1-thread gradient with the baseline build of the tangent kernels (docs/tuning.md §9)."""
    kernels = sensitivity.get_kernels("compiled")
    previous = kernels.tangent_build("generic")
    try:
        return objectives.value_and_gradient(objective, sc, names, threads=1)
    finally:
        kernels.tangent_build(previous)


def measure():
    R = {"settings": SETTINGS, "targets": TARGETS,
         "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0], "load_average_start": os.getloadavg(),
                     "tangent_build": sensitivity.get_kernels("compiled").tangent_build()},
         "rounds": []}
    sc = auvsim.load_scenario(SETTINGS["scenario"])
    objective = objectives.parse(SETTINGS["objective"])
    names = SETTINGS["params"]
    auvsim.simulate(sc.updated({"integrator": {"t_final": 10.0}}), record_every=10**9)  # warm-up (imports, jet)
    # (10 s hold no corner, so the warm-up gradient is of the tracking term)
    objectives.value_and_gradient(objectives.parse("tracking"), sc.updated({"integrator": {"t_final": 10.0}}), names)
    bare = common.prepared_rollout(sc)
    pair = common.machine_ceiling_tasks(sc, 2)
    configs = [
        # one run of 0.15 s timed once is at the mercy of the shared machine: the mean of a few in a row
        ("plain", lambda: timed(lambda: [auvsim.simulate(sc, record_every=10**9, progress=False)
                                         for _ in range(SETTINGS["single_runs"])]) / SETTINGS["single_runs"]),
        ("bare", lambda: sum(bare() for _ in range(SETTINGS["single_runs"])) / SETTINGS["single_runs"]),
        ("gradient_1_thread", lambda: objectives.value_and_gradient(objective, sc, names, threads=1)),
        ("gradient_2_threads", lambda: objectives.value_and_gradient(objective, sc, names, threads=2)),
        ("gradient_adjoint", lambda: objectives.value_and_gradient(objective, sc, names, mode="adjoint")),
        ("gradient_generic", lambda: generic_gradient(objective, sc, names)),
        ("value_1_direction", lambda: objectives.value_and_gradient(objective, sc, names[:1])),
        ("plain_x11", lambda: [auvsim.simulate(sc, record_every=10**9, progress=False) for _ in range(11)]),
        # the thread speed-up from pairs a few seconds apart (the machine's speed drifts within a round),
        # 1 thread first in even pairs and second in odd ones; each pair is stored as (1 thread, 2 threads)
        ("thread_pairs", lambda: [[timed(lambda: objectives.value_and_gradient(objective, sc, names, threads=k))
                                   for k in ((1, 2) if i % 2 == 0 else (2, 1))][::1 if i % 2 == 0 else -1]
                                  for i in range(SETTINGS["thread_pairs"])]),
        # the machine's ceiling: two bare rollouts (no GIL) one after the other, and on two threads
        ("bare_pair_1_thread", lambda: common.on_threads(pair, 1)),
        ("bare_pair_2_threads", lambda: common.on_threads(pair, 2)),
    ]
    for r in range(SETTINGS["rounds"]):
        row = {}
        for name, task in configs[r % len(configs):] + configs[:r % len(configs)]:
            row[name] = task() if name in ("plain", "bare", "thread_pairs") else timed(task)
            log(f"round {r}: {name} {row[name]}")
        R["rounds"].append(row)
    exact = objectives.value_and_gradient(objective, sc, names)
    adjoint = objectives.value_and_gradient(objective, sc, names, mode="adjoint")
    fd, fd_s = fd_gradient(sc, objective, names)
    R["gradient"] = {"exact": exact.gradient.tolist(), "adjoint": adjoint.gradient.tolist(),
                     "forward_differences": fd.tolist(), "fd_wall_s": fd_s, "value": exact.value}
    log("fd done", fd_s)
    R["casadi_ad"] = []
    for n in SETTINGS["casadi_steps"]:
        R["casadi_ad"].append(casadi_ad(n))
        log("casadi", R["casadi_ad"][-1])
    R["compile_cpu_s"] = compile_seconds()
    R["machine"]["load_average_end"] = os.getloadavg()
    return R


def summary(R):
    rounds = R["rounds"]
    med = lambda k: float(np.median([r[k] for r in rounds]))  # noqa: E731
    # Ratios are medians of the per-round ratios (both sides timed in the same round).
    per_round = lambda f: float(np.median([f(r) for r in rounds]))  # noqa: E731
    plain_of = lambda r: r["plain"]  # noqa: E731
    plain, g1, g2 = med("plain"), med("gradient_1_thread"), med("gradient_2_threads")
    # the median over every alternating pair of all rounds (earlier records: the per-round ratio)
    pairs = [a / b for r in rounds for a, b in r.get("thread_pairs", [])]
    threads = float(np.median(pairs)) if pairs else per_round(
        lambda r: r["gradient_1_thread"] / r["gradient_2_threads"])
    ceiling = per_round(lambda r: r["bare_pair_1_thread"] / r["bare_pair_2_threads"])
    exact, fd = np.array(R["gradient"]["exact"]), np.array(R["gradient"]["forward_differences"])
    ad = [a for a in R["casadi_ad"] if "failed" not in a]
    longest = max(ad, key=lambda a: a["steps"]) if ad else None
    compile_sens = sum(v for k, v in R["compile_cpu_s"].items() if k.startswith("auvsim_sensitivity_"))
    # 10 directions are 3 vectors of 4 lanes, 1 direction one vector: a tangent call costs half the
    # difference, the nominal step (with its partials) what remains of the 1-direction run
    tangent = per_round(lambda r: (r["gradient_1_thread"] - r["value_1_direction"]) / 2 / plain_of(r))
    nominal = per_round(lambda r: r["value_1_direction"] / plain_of(r)) - tangent
    return {
        "tangent_call_ratio": tangent, "nominal_ratio": nominal,
        "threads_bound": (nominal + 3 * tangent) / (nominal + 2 * tangent),
        "gradient_generic_s": med("gradient_generic") if "gradient_generic" in rounds[0] else float("nan"),
        "gradient_generic_ratio": per_round(lambda r: r["gradient_generic"] / plain_of(r))
        if "gradient_generic" in rounds[0] else float("nan"),
        "plain_s": plain, "bare_s": med("bare"), "gradient_1_thread_s": g1,
        "gradient_2_threads_s": g2, "value_1_direction_s": med("value_1_direction"), "plain_x11_s": med("plain_x11"),
        "value_1_direction_ratio": per_round(lambda r: r["value_1_direction"] / plain_of(r)),
        "plain_x11_ratio": per_round(lambda r: r["plain_x11"] / plain_of(r)),
        "bare_ratio": per_round(lambda r: r["bare"] / plain_of(r)),
        "machine_ceiling": ceiling, "threads_over_ceiling": threads / ceiling,
        "gradient_ratio": per_round(lambda r: r["gradient_1_thread"] / plain_of(r)),
        "gradient_ratio_bare": per_round(lambda r: r["gradient_1_thread"] / r["bare"]),
        "gradient_2_ratio": per_round(lambda r: r["gradient_2_threads"] / plain_of(r)),
        "gradient_adjoint_s": med("gradient_adjoint"),
        "adjoint_ratio": per_round(lambda r: r["gradient_adjoint"] / plain_of(r)),
        "adjoint_relative_difference": float(np.max(np.abs(np.array(R["gradient"]["adjoint"]) - exact))
                                             / np.max(np.abs(exact))),
        "thread_pairs": len(pairs) or len(rounds), "threads_speedup": threads, "fd_ratio": per_round(lambda r: r["plain_x11"] / r["gradient_1_thread"]),
        "fd_relative_difference": float(np.max(np.abs(fd - exact)) / np.max(np.abs(exact))),
        "fd_wall_s": R["gradient"]["fd_wall_s"],
        "casadi_longest_steps": longest["steps"] if longest else 0,
        "casadi_longest_s": longest["build_s"] + longest["evaluate_s"] if longest else float("nan"),
        "casadi_longest_rss_mb": longest["max_rss_mb"] if longest else float("nan"),
        "compile_sensitivity_cpu_s": compile_sens, "compile_core_cpu_s": R["compile_cpu_s"]["auvsim_generated.c"],
    }


def render(R):
    S = summary(R)
    st = R["settings"]
    lines = ["<!-- Generated by benchmarks/tuning.py from docs/tuning_performance.json; do not edit. -->", "",
             "# Tuning performance", "",
             f"The gradient of the objective `{st['objective']}` of the 1600-s `{st['scenario']}` run (160 000 RK4 "
             f"steps) with respect to {len(st['params'])} parameters ({', '.join(st['params'])}); every "
             f"configuration timed once per round in {st['rounds']} rounds (order rotating), medians; "
             f"{R['machine']['cpus']} cores, load average {R['machine']['load_average_start'][0]:.2f} at the start and "
             f"{R['machine']['load_average_end'][0]:.2f} at the end (a shared machine: other work ran beside it).", "",
             "| what | wall time [s] | / one plain run |", "|---|---|---|",
             f"| one plain run (`auvsim.simulate`, nothing recorded; the mean of {st['single_runs']} in a row) | "
             f"{S['plain_s']:.3f} | 1 |",
             f"| the bare compiled rollout (inputs prepared; the mean of {st['single_runs']}) | {S['bare_s']:.3f} | "
             f"{S['bare_ratio']:.2f} |",
             f"| objective and gradient, 10 directions, 1 thread (tangent build: "
             f"{R['machine'].get('tangent_build', '?')}) | {S['gradient_1_thread_s']:.3f} | "
             f"{S['gradient_ratio']:.2f} |",
             f"| the same with the baseline tangent build (2-lane halves) | {S['gradient_generic_s']:.3f} | "
             f"{S['gradient_generic_ratio']:.2f} |",
             f"| the same, directions on 2 threads (groups of 8 and 2) | {S['gradient_2_threads_s']:.3f} | "
             f"{S['gradient_2_ratio']:.2f} |",
             f"| the same gradient by the adjoint sweep (reverse mode, 1 thread) | {S['gradient_adjoint_s']:.3f} | "
             f"{S['adjoint_ratio']:.2f} |",
             f"| objective and gradient for 1 parameter (the nominal step and one tangent call) | "
             f"{S['value_1_direction_s']:.3f} | {S['value_1_direction_ratio']:.2f} |",
             f"| 11 plain runs (the cost of forward differences) | {S['plain_x11_s']:.3f} | "
             f"{S['plain_x11_ratio']:.2f} |", "",
             f"The 2-thread speed-up of the gradient is {S['threads_speedup']:.2f}x (the median over "
             f"{S['thread_pairs']} pairs of runs on 1 and on 2 threads, a few seconds apart); two bare compiled rollouts "
             f"(separate inputs, no GIL) gained {S['machine_ceiling']:.2f}x in the same rounds, a noisy reference on "
             "this shared machine (1.4x to 2.2x in the runs of 2026-12-16).", "",
             f"Against the bare rollout the gradient costs {S['gradient_ratio_bare']:.1f}x. At each step the loop "
             "computes the nominal step with the partials the tangents read once, then one tangent call per 4 "
             f"directions (docs/tuning.md §9): over the run these cost about {S['nominal_ratio']:.2f} and "
             f"{S['tangent_call_ratio']:.2f} plain runs (from the 1- and 10-parameter gradients; 10 directions are "
             "3 calls). Split over 2 threads, the 3 calls go 2 and 1 and each thread computes the nominal step: "
             f"at most ({S['nominal_ratio']:.2f} + 3 x {S['tangent_call_ratio']:.2f}) / ({S['nominal_ratio']:.2f} "
             f"+ 2 x {S['tangent_call_ratio']:.2f}) = {S['threads_bound']:.2f}x. The adjoint sweep (docs/tuning.md §8: a forward pass that keeps every step's state, then the "
             "transposed Jacobians of the same steps, last to first) gives the gradient with respect to every "
             f"parameter at once in {S['adjoint_ratio']:.1f} plain runs; it differs from the forward-mode gradient "
             f"by {S['adjoint_relative_difference']:.1e} of its largest component.", "",
             "Forward differences "
             f"(step {st['fd_relative_step']:g} relative, 11 runs of the objective, {S['fd_wall_s']:.1f} s) "
             "differ from "
             f"the exact gradient by {S['fd_relative_difference']:.2g} of its largest component on this run (the "
             "projection of the estimates and the input limits switch along it: docs/tuning.md §2).", "",
             "CasADi's own AD of the chain of augmented steps, built and evaluated in-process (an MX graph of "
             "n calls of the step, `ca.jacobian`), in a fresh process per horizon limited to "
             f"{st['casadi_memory_limit_gb']:g} GB of address space:", "",
             "| steps | build [s] | evaluate [s] | peak RSS [MB] | max difference to ours (relative) |",
             "|---|---|---|---|---|"]
    for a in R["casadi_ad"]:
        if "failed" in a:
            lines.append(f"| {a['steps']} | failed: {a['failed']} | | | |")
        else:
            lines.append(f"| {a['steps']} | {a['build_s']:.2f} | {a['evaluate_s']:.2f} | {a['max_rss_mb']:.0f} | "
                         f"{a['relative_difference_to_ours']:.1e} |")
    if S["casadi_longest_steps"]:
        lines += ["", f"The longest horizon that ran, {S['casadi_longest_steps']:,} steps, took "
                  f"{S['casadi_longest_s']:.1f} s (build and evaluate) and {S['casadi_longest_rss_mb']:.0f} MB, "
                  f"against {S['gradient_1_thread_s']:.2f} s for the compiled forward sensitivities of the whole "
                  "160 000-step run on one thread.", ""]
    lines += [
              "Compile time (CPU seconds, `cc -O2`, one file at a time): the sensitivity kernels "
              + ", ".join(f"`{k}` {v:.1f} s" for k, v in R["compile_cpu_s"].items() if k.startswith("auvsim_sens"))
              + f" (total {S['compile_sensitivity_cpu_s']:.1f} s), against "
              + ", ".join(f"{v:.1f} s for `{k}`" for k, v in R["compile_cpu_s"].items() if not k.startswith("auvsim_sens"))
              + " (the plain kernels of the paper's vehicle, 11 variants, and of the REMUS 100, 4 variants); meson "
              "compiles the files in parallel.", "",
              *common.targets_table(R["targets"], S)]
    return "\n".join(lines) + "\n"


def main(argv=None):
    return common.standalone_main(argv, __doc__, OUT, "tuning_performance", measure, render)


if __name__ == "__main__":
    sys.exit(main())
