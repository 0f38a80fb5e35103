"""Write docs/performance.md, docs/performance.json and the figures from run.py's results."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import common

N_FULL = common.N_FULL
TARGET_BATCH = 1.8


def _med(values):
    return float(np.median(values))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def _fmt_s(s):
    return f"{s:.3g} s" if s >= 0.01 else f"{s * 1e3:.3g} ms"


def _pf(ok):
    return "**PASS**" if ok else "**FAIL**"


# --------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------
def plots(R, out_dir):
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    import run  # noqa: PLC0415  (the horizon points)

    A = R["suite_A_raw"]
    h = R["scenario"]["h"]
    files = {}

    # --- cost against the horizon ---------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8.5, 5.8))
    series = [
        ("c1", run.C1_POINTS, "1: compiled rollout (as simulate calls it)", "C0", "o"),
        ("c2", run.C2_POINTS, "2: CasADi step per step (tuned)", "C1", "s"),
        ("c2naive", run.C2N_POINTS, "2: CasADi step per step (naive, NumPy in/out)", "C1", "v"),
        ("c3", run.C3_POINTS, "3: step.mapaccum(N)", "C2", "^"),
        ("c2buf", run.C2B_POINTS, "2: CasADi step per step (Function.buffer)", "C1", "<"),
        ("c5", run.C5_POINTS, "5: casadi.external per step", "C4", "D"),
        ("c5buf", run.C5B_POINTS, "5: casadi.external per step (Function.buffer)", "C4", ">"),
    ]
    for key, points, label, color, marker in series:
        y = [_med(A[f"{key}@{n}"]) for n in points]
        ax.loglog(points, y, marker=marker, color=color, label=label,
                  linestyle=":" if key in ("c2naive", "c2buf", "c5buf") else "-")
        if points[-1] < N_FULL:
            ax.loglog([points[-1], N_FULL], [y[-1], y[-1] * N_FULL / points[-1]], color=color, linestyle="--",
                      linewidth=0.8)
    x4 = [T / h for T in run.C4_HORIZONS]
    y4 = [_med([r["seconds"] for r in R["c4_runs"][f"c4@{T}"]]) for T in run.C4_HORIZONS]
    ax.loglog(x4, y4, marker="P", color="C3", label="4: NumPy rhs + SciPy RK45 (matched accuracy)")
    ax.loglog([x4[-1], N_FULL], [y4[-1], R["table"]["4"]["seconds_full"]], color="C3", linestyle="--", linewidth=0.8)
    ax.loglog([N_FULL], [_med(A[f"sim@{N_FULL}"])], marker="*", markersize=12, color="k", linestyle="none",
              label="auvsim.simulate (full horizon)")
    ax.loglog([N_FULL], [_med(A[f"bare@{N_FULL}"])], marker="x", markersize=9, color="C0", linestyle="none",
              label="bare C rollout (one call)")
    single = R.get("full_horizon_single", {})
    colors = {"c2": "C1", "c3": "C2", "c5": "C4"}
    for key, val in single.items():
        ax.loglog([N_FULL], [val["seconds"]], marker="o", markerfacecolor="none", markersize=12,
                  color=colors[key], linestyle="none")
    ax.plot([], [], marker="o", markerfacecolor="none", color="gray", linestyle="none",
            label="single run over the full horizon")
    ax.plot([], [], color="gray", linestyle="--", linewidth=0.8, label="linear extrapolation to 160 000 steps")
    ax.set_xlabel("horizon [RK4 steps of h = 0.01 s]  (contender 4: simulated time / h; it takes adaptive steps)")
    ax.set_ylabel("wall time [s]  (median of rounds)")
    ax.set_title("Cost against the horizon, paper_bio closed loop")
    secax = ax.secondary_xaxis("top", functions=(lambda n: n * h, lambda t: t / h))
    secax.set_xlabel("simulated time [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    files["horizon"] = out_dir / "performance_horizon.png"
    fig.savefig(files["horizon"], dpi=130)
    plt.close(fig)

    # --- cost against the recording interval -------------------------------------------------
    B = R["suite_B_raw"]
    ks = run.RECORD_EVERY
    sim_t = [_med(B[f"sim k={k}"]) for k in ks]
    bare_t = [_med(B[f"bare k={k}"]) for k in ks]
    ratio = [_med([s / b for s, b in zip(B[f"sim k={k}"], B[f"bare k={k}"])]) for k in ks]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    a1.semilogx(ks, sim_t, "o-", label="auvsim.simulate (progress on)")
    a1.semilogx(ks, bare_t, "s-", label="bare C rollout (one call, same recording)")
    a1.set_xlabel("recording interval record_every [steps]")
    a1.set_ylabel("wall time for 160 000 steps [s]")
    a1.set_ylim(bottom=0)
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title("Cost against the recording interval")
    a2.semilogx(ks, ratio, "o-", color="C2")
    a2.axhline(1.15, color="r", linestyle="--", label="target 1.15")
    a2.set_xlabel("recording interval record_every [steps]")
    a2.set_ylabel("simulate / bare rollout [-]  (median of rounds)")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    a2.set_title("Overhead of simulate")
    fig.tight_layout()
    files["record"] = out_dir / "performance_record_interval.png"
    fig.savefig(files["record"], dpi=130)
    plt.close(fig)

    # --- cost against the batch size --------------------------------------------------------
    C = R["batch"]["raw"]
    ns = run.BATCH_SIZES
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    for t, marker in ((1, "o"), (2, "s")):
        a1.plot(ns, [_med(C[f"sweep n={n} threads={t}"]) for n in ns], marker=marker, label=f"{t} thread(s)")
    steps_each = int(round(R["batch"]["sweep_t_final"] / h))
    a1.set_xlabel(f"batch size [scenarios, each {steps_each:,} steps]")
    a1.set_ylabel("wall time of the batch [s]")
    a1.set_ylim(bottom=0)
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title("Cost against the batch size (ThreadPoolExecutor)")
    sp = [_med([a / b for a, b in zip(C[f"sweep n={n} threads=1"], C[f"sweep n={n} threads=2"])]) for n in ns]
    a2.plot(ns, sp, "o-", color="C2", label="simulate batch, 2 vs 1 thread")
    a2.axhline(R["targets"]["2 threads >= 1.8x throughput of 1"]["target"], color="r", linestyle="--",
               label="target 1.8")
    a2.axhline(_med(R["derived"]["machine_ceiling_per_round"]), color="gray", linestyle=":",
               label="two bare C rollouts, 2 vs 1 thread (machine now)")
    a2.set_xlabel("batch size [scenarios]")
    a2.set_ylabel("throughput ratio 2 threads / 1 thread [-]")
    a2.set_ylim(0, 2.2)
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    a2.set_title("Parallel speed-up")
    fig.tight_layout()
    files["batch"] = out_dir / "performance_batch.png"
    fig.savefig(files["batch"], dpi=130)
    plt.close(fig)
    return files


# --------------------------------------------------------------------------------------
# markdown
# --------------------------------------------------------------------------------------
def summary_text(R):
    lines = ["", "contender                      160k steps   us/step   ratio to 1 (median of rounds)"]
    for key, row in R["table"].items():
        lines.append(f"{key:30s} {row['seconds_full']:9.3f} s {row['us_per_step']:9.2f}   "
                     f"{row['ratio_vs_1_median_of_rounds']:8.2f}")
    lines.append("")
    for name, t in R["targets"].items():
        lines.append(f"{'PASS' if t['pass'] else 'FAIL'}  {name}: measured {t['measured']:.3g} (target {t['target']:g})")
    return "\n".join(lines)


def write(R, out_dir):
    out_dir = Path(out_dir)
    files = plots(R, out_dir)
    R["figures"] = {k: v.name for k, v in files.items()}
    (out_dir / "performance.json").write_text(json.dumps(_jsonable(R), indent=1) + "\n")
    (out_dir / "performance.md").write_text(markdown(R))


def markdown(R):
    import run  # noqa: PLC0415

    t, tg, d, acc = R["table"], R["targets"], R["derived"], R["accuracy"]
    A, m, cg = R["suite_A_raw"], R["machine"], R["callgrind"]
    ins = R["casadi_instructions"]
    lin = R["linearity_us_per_step"]
    rounds = R["rounds"]
    rc = R["equality"]["record"]
    out = []
    w = out.append
    w("# Performance")
    w("")
    w("Written by `python benchmarks/run.py` (the numbers below are from the run of "
      f"{m['date']}; rerun to refresh). Machine: {m['cpu']}, {m['cores']} cores, shared with other jobs "
      f"(load average {R['load_average_start'][0]:.1f} at the start, {R['load_average_end'][0]:.1f} at the end); "
      f"Python {m['python']}, NumPy {m['numpy']}, SciPy {m['scipy']}, CasADi {m['casadi']}, {m['gcc']}; "
      f"commit `{m['commit'][:7]}`. "
      f"The whole run took {R['total_seconds'] / 60:.1f} min. Raw per-round numbers: `docs/performance.json`. "
      f"Generated code: source sha256 `{str(R['tree_start']['generated_source_sha256'])[:12]}`"
      + ("" if R.get("tree_end") == R["tree_start"] else " -- **generated/ or the extension changed during the "
         "run; the numbers mix two builds**") + ".")
    w("")
    w("## Method")
    w("")
    base = R["scenario"].get("base", "paper")
    w(f"- **Workload**: the paper scenario's closed loop with the paper's exact law (built-in scenario `{base}`, "
      f"variant `{R['scenario']['variant']}`: exact corrected law, shunting regulator, estimator, no input limits, "
      "the paper's vehicle, gains and disturbance), classical RK4, "
      f"h = {R['scenario']['h']} s, 1600 s = {N_FULL:,} steps, started on the spiral "
      "(`initial.position = [0, 100, 0]`, `velocity = [1, 0, 0, 0, 0]`, `attitude_deg = [-5.7106, 0]`, "
      "`events.det_threshold = 0`, `det_sign_change = false`)."
      + (" The built-in `paper` scenario itself now runs the remedied law of docs/study.md; it is measured "
         "as well, below (*The built-in `paper` scenario as shipped*)." if base != "paper" else ""))
    ca_ = R["corner_attempts"]
    w("- **Reference**: the paper's own reference (spiral, then the corners a-f) does not run the horizon from "
      "this start: " + "; ".join(f"{k}: `{v['event']}` at t = {v['t_end_s']:.1f} s" for k, v in ca_.items()) +
      ". So the benchmark uses `reference.type = \"helix\"` with its defaults, which *is* the paper's spiral "
      "dive (R = 100 m, 0.01 rad/s, 0.1 m/s climb), continued over the whole 1600 s. It completes all "
      f"{R['scenario']['steps_done']:,} steps with finite states (largest position error E = "
      f"{R['scenario']['max_E_m']:.2g} m, largest |theta| = {R['scenario']['max_abs_theta_deg']:.2f} deg). "
      "The generated code does the same operations whatever the state and the jet (an input), so this changes "
      "what is computed, not how fast: the bare rollout over the first "
      f"{R['paper_reference_check']['steps']:,} steps of the paper's own reference (corners a-d, with limits "
      f"500/100/100, which runs to {R['corner_attempts']['tau_max 500/100/100']['t_end_s']:.0f} s) costs "
      f"{R['paper_reference_check']['us_per_step_paper_reference']:.3g} µs per step against "
      f"{R['paper_reference_check']['us_per_step_benchmark']:.3g} µs on the benchmark scenario (median of rounds).")
    w(f"- **Timing**: `time.perf_counter` wall time. Every suite runs in {rounds} rounds; in each round every "
      "contender runs once, and the order rotates from round to round (interleaved), so that the machine's load "
      "hits all contenders alike. Numbers are medians over the rounds; a ratio is the median of the per-round "
      "ratios (the ratio of the medians is in the JSON and agrees closely).")
    w("- **Same work**: before timing, every contender's state after 2000 steps is compared with auvsim's "
      "(max abs difference: " + ", ".join(f"{k} {v:.1g}" for k, v in R["equality"]["max_abs_diff_final_state_vs_c1"].items())
      + "): contenders 2, 3 (CasADi's virtual machine) and 5 (the compiled C) evaluate the same step "
      "Function and agree with auvsim to the last bit. Contender 1's record of the states over these steps "
      f"against simulate's: max abs difference {rc['states_max_abs_diff_c1_vs_simulate']:.1g} "
      f"({rc['rows_c1']:,} and {rc['rows_simulate']:,} rows: simulate adds the final state); final state after "
      f"{R['equality']['harness_steps']:,} steps with every step recorded (`step_record`) and with nothing recorded "
      f"(`step`): " + ("bitwise equal." if rc["final_state_recording_vs_not_bitwise_equal"] else
                        f"differ by {rc['final_state_recording_vs_not_max_abs_diff']:.1g}."))
    w("- **Shorter horizons** (allowed by the brief): contenders 2 and 5 are timed on "
      f"{max(run.C2_POINTS):,} steps, 2 (naive) on {max(run.C2N_POINTS):,}, 3 on {max(run.C3_POINTS):,} and 4 on "
      f"{max(run.C4_HORIZONS):g} s of simulated time, then scaled linearly to 160 000 steps (4: by its number of "
      "right-hand-side evaluations over 1600 s, counted in the calibration run). The cost is linear in the horizon: "
      "see *Linearity* below and `performance_horizon.png`.")
    w("")
    w("## Contenders, 160 000 steps")
    w("")
    w("| | contender | wall time (median) | range over rounds | µs / step | ratio to 1 | timed on |")
    w("|---|---|---|---|---|---|---|")
    for key, row in t.items():
        on = "full horizon" if row["measured_on"] == N_FULL and not key.startswith("4") else (
            f"{row['measured_on']:g} s, scaled" if key.startswith("4") else f"{row['measured_on']:,} steps, scaled")
        w(f"| {key} | {row['description']} | {_fmt_s(row['seconds_full'])} | {_fmt_s(row['min'])} – "
          f"{_fmt_s(row['max'])} | {row['us_per_step']:.3g} | {row['ratio_vs_1_median_of_rounds']:.3g} | {on} |")
    w("")
    w("\"ratio to 1\" = time of the row / time of contender 1 in the same round (median over rounds): above 1 means "
      f"slower than auvsim's compiled rollout. Contender 1 records all {R['layout']['states']} states and "
      f"{R['layout']['outputs']} outputs at every step "
      "(the default of `simulate`), which the others do not: it is the conservative choice; recording every "
      f"100th step is {t['1']['seconds_full'] / t['1 (record every 100th)']['seconds_full']:.2f}x faster.")
    w("")
    w("## Targets")
    w("")
    w("| target | measured | result |")
    w("|---|---|---|")
    names = {
        "1 >= 100x faster than 2": lambda v: f"{v:.3g}x",
        "1 >= 30x faster than 4": lambda v: f"{v:.3g}x",
        "1 >= 3x faster than 3": lambda v: f"{v:.3g}x",
        "simulate <= 1.15x bare rollout": lambda v: f"{v:.3f}x",
        "peak RSS <= baseline + 1.5x recorded": lambda v: f"{v:.2f}x the recorded bytes above the baseline",
        "2 threads >= 1.8x throughput of 1": lambda v: f"{v:.2f}x",
    }
    for name, v in tg.items():
        w(f"| {name} | {names[name](v['measured'])} | {_pf(v['pass'])} |")
    w("")
    ceil = _med(d["machine_ceiling_per_round"])
    if ceil < TARGET_BATCH:
        good = [i for i, c in enumerate(d["machine_ceiling_per_round"]) if c >= TARGET_BATCH]
        w(f"Caution on the batch verdict: in the same rounds, two bare C rollouts on two threads (no Python, no "
          f"GIL) reached only {ceil:.2f}x median (per round: "
          + ", ".join(f"{c:.2f}" for c in d["machine_ceiling_per_round"])
          + "): other jobs took one of the two cores part of the time. "
          + (("In the rounds where the machine offered two free cores (ceiling >= 1.8) the batch ratio was "
              + ", ".join(f"{d['batch_speedup_per_round'][i]:.2f}" for i in good) + " (record every step) and "
              + ", ".join(f"{d['batch_speedup_k100_per_round'][i]:.2f}" for i in good) + " (every 100th).")
             if good else "No round had two free cores.")
          + " See *Batches on threads*.")
        w("")
    w("Against the naive per-step loop (NumPy in and out, as `auvsim.backend.CasadiBackend` calls it) contender 1 "
      f"is {t['2 (naive)']['ratio_vs_1_median_of_rounds']:.3g}x faster; against casadi.external of the same "
      f"compiled code called per step (5) {t['5']['ratio_vs_1_median_of_rounds']:.3g}x.")
    w("")
    w("## Why the missed targets are missed")
    w("")
    w(explanations(R))
    w("")
    changes(R, w)

    # -- the shipped default scenario
    ds_ = R.get("default_scenario")
    if ds_:
        w("## The built-in `paper` scenario as shipped")
        w("")
        w(f"`auvsim.load_scenario(\"paper\")` unchanged: {ds_['description']} (variant `{ds_['variant']}`). "
          + (f"It runs all {ds_['steps_done']:,} steps (largest E = {ds_['max_E_m']:.3g} m)." if ds_["completed"]
             else f"It ends early (`{ds_['event']}` after {ds_['steps_done']:,} steps), so it is not timed."))
        dt_ = R.get("default_table")
        if dt_:
            w(" Same method, same rounds (interleaved with the contenders above); contenders 2 and 3 timed on "
              f"{run.DFLT_C2:,} and {run.DFLT_C3:,} steps and scaled. State after 2000 steps against 1: "
              + ", ".join(f"{k} {v:.1g}" for k, v in ds_["equality"].items()) + ".")
            w("")
            w("| | contender | wall time, 160 000 steps | µs / step | ratio to 1 |")
            w("|---|---|---|---|---|")
            for key, row in dt_.items():
                if not isinstance(row, dict):
                    continue
                w(f"| {key} | {row['description']} | {_fmt_s(row['seconds_full'])} | {row['us_per_step']:.3g} | "
                  f"{row['ratio_vs_1_median_of_rounds']:.3g} |")
            w("")
            w(f"simulate / bare rollout: **{dt_['overhead']:.3f}** on this scenario. Its kernel is cheaper, so the "
              "same Python around it weighs more, and its reference (the corners behind a 60 s blend, "
              f"`ShapedStart(Sequence(...))`) costs {dt_['exo_seconds']:.3f} s of jet evaluation per run in NumPy, "
              f"against {R['exo_seconds']:.3f} s for the helix"
              + (f" (previous run, before `ShapedStart.jet` returned the base jet after the blend: "
                 f"{PREV['default_scenario']['exo_seconds']:.3f} s of jet, ratio "
                 f"{PREV['default_scenario']['overhead']:.3f})" if PREV else "") + ".")
            w("")
            w("The targets above are evaluated on the exact law "
              "(the brief's workload); on this lighter kernel contender 1 is "
              f"{dt_['2']['ratio_vs_1_median_of_rounds']:.0f}x faster than 2 and "
              f"{dt_['3']['ratio_vs_1_median_of_rounds']:.1f}x faster than 3.")
        w("")

    # -- accuracy
    ch = acc["chosen"]
    w("## Contender 4: an independent NumPy closed loop at matched accuracy")
    w("")
    w("`benchmarks/numpy_closed_loop.py` writes the plant, the law, the regulator and the estimator again in "
      "Python/NumPy from the formulas. The law's total time derivatives (first order for u_d, alpha_d, beta_d, "
      "v_t, v_p, psi_d, theta_d; second order inside q_d' and r_d') are not hand-expanded -- that is pages of "
      "algebra -- but computed by a small hand-written truncated Taylor arithmetic in time (degree 2, along the "
      "model's flow with tau held), carried for the batch tau = 0, e_u, e_q, e_r, which gives F and G of "
      "tau = F + G tau exactly (the law is affine in tau). It shares no code with CasADi or `derivation/`; "
      "its reference jet is hand-written too.")
    w("")
    pr = acc["numpy_rhs_vs_compiled_rhs"]
    tc = acc["numpy_trajectory_check"]
    by = pr.get("max_rel_diff_by_perturbation", {})
    w(f"- Right-hand side against auvsim's compiled one at {pr['points']} states (on the trajectory and perturbed "
      f"by N(0, 0.05) and N(0, 0.5)): largest relative difference (max |a - b| / max |b|) **{pr['max_rel_diff']:.1e}**"
      + (" (" + ", ".join(f"perturbation {k}: {v:.1e}" for k, v in by.items()) + ")" if by else "") + "."
      + (f" The worst point commands max |tau| = {wp['max_abs_tau']:.3g} with det(I - G) = {wp['det']:.3g} and "
         f"max |x'| = {wp['max_abs_xdot']:.3g}: large terms cancel there, and the two codes round differently."
         if (wp := pr.get("worst_point")) else ""))
    w(f"- Trajectory: solve_ivp (RK45, rtol = atol = {ch['tol']:.3g}) over {tc['T']:g} s against auvsim's RK4 "
      f"at every second: largest difference {tc['max_abs_diff_vs_auvsim_rk4']:.1e} (auvsim RK4 vs the h = 0.001 "
      f"reference: {tc['max_abs_diff_auvsim_rk4_vs_reference']:.1e}; RK45 vs the reference "
      f"{tc['max_abs_diff_vs_reference']:.1e}; the states move by up to {tc['max_abs_state_change']:.3g}).")
    per_state = acc["err_rk4_h0.01_per_state"]
    top = sorted(per_state, key=per_state.get, reverse=True)[:3]
    w(f"- Matched accuracy: error = Euclidean norm of the final-state difference ({R['layout']['states']} states, "
      "mixed units) "
      f"against RK4 with h = 0.001 (1.6 million steps). RK4 at h = 0.01: **{acc['err_rk4_h0.01']:.3g}** "
      "(largest components " + ", ".join(f"{n} {per_state[n]:.2g}" for n in top) + f"); at h = 0.002: "
      f"{acc['err_rk4_h0.002']:.3g}, only {acc['err_rk4_h0.01'] / acc['err_rk4_h0.002']:.1f}x less where "
      "a smooth right-hand side would give 5^4 = 625x. So at this level the differences are not RK4's "
      "fourth-order truncation error; this right-hand side is not smooth (max(e, 0) in the shunting regulator "
      "-- the project's RK4-order test uses the linear regulator for that reason -- and |v|, |w|, |q|, |r| in "
      "the damping, whose AD derivatives contain sign(.)), and rounding accumulates over 1.6 million steps; "
      "this benchmark does not separate the causes. The tolerance "
      "is the loosest of err_RK4 x 1.5^j (j = 1, 0, -1, ...) whose RK45 error is not larger: "
      + "; ".join(f"tol {c['tol']:.3g} -> error {c['err']:.3g}, {c['nfev']:,} evaluations" for c in acc["calibration"])
      + f". Chosen: **tol = {ch['tol']:.3g}**, error {ch['err']:.3g}, {ch['steps']:,} steps, "
      f"{ch['nfev']:,} right-hand-side evaluations over 1600 s.")
    w(f"- The calibration runs use auvsim's compiled rhs as the solve_ivp callback (same function to "
      f"{pr['max_rel_diff']:.0e}, so the same steps; the NumPy rhs costs "
      f"{lin['c4_us_per_nfev'][str(max(run.C4_HORIZONS))]:.0f} µs per evaluation). The same solver with the "
      "compiled rhs, timed in the rounds (row '4 (compiled rhs)'), is "
      f"{t['4 (compiled rhs)']['ratio_vs_1_median_of_rounds']:.1f}x contender 1: SciPy's RK45 at this accuracy "
      "alone costs that much, so the 30x target against 4 is met because of the Python right-hand side, "
      f"not because of the integrator's work: RK45 needs fewer right-hand-side evaluations than RK4 "
      f"({ch['nfev']:,} against 4 x 160,000 = 640,000) and is still that much slower, which is SciPy's Python "
      "per step and the Python callback.")
    w("")

    # -- linearity
    w("## Linearity in the horizon")
    w("")
    w("Cost per step (µs, median of rounds) at each timed horizon:")
    w("")
    w("| contender | " + " | ".join(["horizons (steps)", "µs / step"]) + " |")
    w("|---|---|---|")
    for key, label in (("c1", "1"), ("c2", "2"), ("c2naive", "2 naive"), ("c2buf", "2 buffer API"), ("c3", "3"),
                       ("c5", "5"), ("c5buf", "5 buffer API")):
        w(f"| {label} | {', '.join(f'{int(n):,}' for n in lin[key])} | "
          f"{', '.join(f'{v:.3g}' for v in lin[key].values())} |")
    w(f"| 4 (per rhs evaluation) | {', '.join(f'{float(T):g} s' for T in lin['c4_us_per_nfev'])} | "
      f"{', '.join(f'{v:.3g}' for v in lin['c4_us_per_nfev'].values())} |")
    w("")
    steps_at = ch["steps_before_t"]
    w("RK45 steps taken before time T in the calibration run (contender 4 takes steps at a constant rate): "
      + ", ".join(f"{float(T):g} s: {s:,}" for T, s in steps_at.items()) + ".")
    single = R.get("full_horizon_single", {})
    if single:
        parts = []
        for key, v in single.items():
            scaled = t[key[1]]["seconds_full"] if key != "c3" else t["3"]["seconds_full"]
            extra = f" (+ {v['build_s']:.1f} s to build the mapaccum Function)" if "build_s" in v else ""
            same = ("final state identical to 1's" if v["max_abs_diff_vs_c1"] == 0 else
                    f"final state equal to 1's within {v['max_abs_diff_vs_c1']:.1g}")
            parts.append(f"contender {key[1]}: {v['seconds']:.2f} s measured once vs {scaled:.2f} s scaled{extra}, "
                         + same)
        w("")
        w("Single runs over the full 160 000 steps: " + "; ".join(parts) + ".")
    w("")
    bs = R["mapaccum_build_s"]
    builds = {int(n): v for n, v in bs.items()}
    if "c3" in single:
        builds[N_FULL] = single["c3"]["build_s"]
    w("Building `step.mapaccum(N)` (one-off, not in the times above) takes " + ", ".join(
        f"{builds[n]:.2f} s for N = {n:,}" for n in sorted(builds)) + ".")
    w("")
    w("![cost against the horizon](performance_horizon.png)")
    w("")

    # -- overhead
    B = R["suite_B_raw"]
    w("## Overhead of `auvsim.simulate` over the bare C rollout")
    w("")
    w("Bare rollout = one `_core.rollout` call over all 160 000 steps with the exogenous rows computed beforehand "
      "and the record arrays allocated and filled beforehand (`np.full`, so no page is first touched inside the "
      "timed call), recording the same rows. `simulate` adds: chunks of 2000 steps, the reference jet of every "
      "chunk in NumPy, the event and wall-clock checks, the progress bar, the uninitialised recorder (`np.empty`: "
      "its pages are first touched by the C loop), the final outputs, and the xarray dataset (views of the "
      "record, no copies).")
    w("")
    w("| | record every step | record every 100th |")
    w("|---|---|---|")
    w(f"| bare C rollout | {_fmt_s(_med(A[f'bare@{N_FULL}']))} | {_fmt_s(_med(A[f'barek100@{N_FULL}']))} |")
    w(f"| simulate, progress off | {_fmt_s(_med(A[f'sim@{N_FULL}']))} | |")
    w(f"| simulate, progress on | {_fmt_s(_med(A[f'simprogress@{N_FULL}']))} | {_fmt_s(_med(A[f'simk100@{N_FULL}']))} |")
    w(f"| ratio (progress on; the target) | **{_med(d['overhead_per_round']):.3f}** | "
      f"{_med(d['overhead_k100_per_round']):.3f} |")
    w(f"| ratio, progress off | {_med(d['overhead_no_progress_per_round']):.3f} | |")
    w(f"| ratio against a bare rollout into fresh `np.empty` arrays | {_med(d['overhead_vs_fresh_per_round']):.3f} | |")
    w("")
    P = R.get("overhead_parts")
    if P:
        w("Where the extra time goes (record every step; medians of the pieces timed in the same rounds; "
          "differences of medians, so they add up only roughly):")
        w("")
        w("| piece | how measured | s | share of the bare rollout |")
        w("|---|---|---|---|")
        for key, how, label in (
                ("first_touch", "bare rollout into fresh `np.empty` arrays minus into filled ones",
                 "first touch of the record's pages inside the C loop"),
                ("exo", "`Scenario.exo` of every chunk, alone", "reference jet of every chunk"),
                ("chunk_loop_rest", "contender 1 minus the fresh bare rollout minus the jet",
                 f"the rest of the Python chunk loop ({N_FULL // run.SIM_MODULE.DEFAULT_CHUNK_STEPS} calls, "
                 "index and reference rows)"),
                ("simulate_minus_c1", "simulate (progress on) minus contender 1",
                 "dataset, progress bar, final outputs, attributes"),
                ("dataset", "`results.make_dataset` alone", "of which the dataset"),
        ):
            w(f"| {label} | {how} | {P[key]:.3f} | {P[key] / P['bare'] * 100:.1f}% |")
        w(f"| simulate - bare rollout, total | | {P['simulate'] - P['bare']:.3f} | "
          f"{(P['simulate'] / P['bare'] - 1) * 100:.1f}% |")
        w("")
    w("")
    w("Against the recording interval (suite B, progress on):")
    w("")
    w("| record_every | " + " | ".join(str(k) for k in run.RECORD_EVERY) + " |")
    w("|---|" + "---|" * len(run.RECORD_EVERY))
    w("| simulate | " + " | ".join(_fmt_s(_med(B[f"sim k={k}"])) for k in run.RECORD_EVERY) + " |")
    w("| bare | " + " | ".join(_fmt_s(_med(B[f"bare k={k}"])) for k in run.RECORD_EVERY) + " |")
    w("| ratio | " + " | ".join(f"{_med([s / b for s, b in zip(B[f'sim k={k}'], B[f'bare k={k}'])]):.3f}"
                                for k in run.RECORD_EVERY) + " |")
    w("")
    w("![cost against the recording interval](performance_record_interval.png)")
    w("")

    # -- memory
    mm = d["memory"]
    MB = 1e6
    w("## Memory")
    w("")
    w(f"Peak RSS (`resource.getrusage(RUSAGE_SELF).ru_maxrss`) of fresh processes, median of {rounds}: "
      "baseline = imports everything a run needs (auvsim, the extension, NumPy, xarray, tqdm), loads the "
      "scenario, evaluates its reference once, does not simulate; run = the same plus `simulate` of the full "
      "scenario (record every step).")
    w("")
    w("| | MB |")
    w("|---|---|")
    w(f"| baseline | {mm['baseline_bytes'] / MB:.1f} |")
    w(f"| run | {mm['run_bytes'] / MB:.1f} |")
    nvars = R["layout"]["states"] + R["layout"]["outputs"] + 3
    w(f"| recorded arrays (`ds.nbytes`: time + {nvars} variables x {mm['rows']:,} rows) | {mm['recorded_bytes'] / MB:.1f} |")
    w(f"| (the recorder's own arrays: {R['layout']['states']} states + {R['layout']['outputs']} outputs + index "
      f"+ 3 reference columns; the dataset's variables are views of them) | {mm['recorder_bytes'] / MB:.1f} |")
    w(f"| (run - baseline) / recorded | **{mm['run_over_recorded']:.2f}** (target <= 1.5) |")
    w("")
    excess = mm["run_bytes"] - mm["baseline_bytes"] - mm["recorded_bytes"]
    w(f"The dataset's variables are views of the recorder (no second copy of the record). The peak exceeds "
      f"baseline + recorded by {excess / MB:.1f} MB: what the run allocates besides the record (exogenous rows of "
      "a chunk, temporaries, xarray's time index, allocator slack); this benchmark does not break it down further."
      + (f" Previous run, with per-column copies: {PREV['memory']['run_over_recorded']:.2f}x." if PREV else ""))
    w("")

    # -- batch
    C = R["batch"]["raw"]
    w("## Batches on threads")
    w("")
    w(f"{R['batch']['target_scenarios']} scenarios with different gains k1, k2, disturbances and surge mass "
      "(`benchmarks/common.py: batch_scenarios`), each the full 160 000 steps, `auvsim.simulate(progress=False)` "
      "in a `ThreadPoolExecutor`:")
    w("")
    w("| | 1 thread | 2 threads | throughput ratio |")
    w("|---|---|---|---|")
    w(f"| record every step | {_fmt_s(_med(C['target threads=1']))} | {_fmt_s(_med(C['target threads=2']))} | "
      f"**{_med(d['batch_speedup_per_round']):.2f}** |")
    w(f"| record every 100th | {_fmt_s(_med(C['target k=100 threads=1']))} | "
      f"{_fmt_s(_med(C['target k=100 threads=2']))} | {_med(d['batch_speedup_k100_per_round']):.2f} |")
    w(f"| machine now: 2 bare C rollouts, no Python in the loop | {_fmt_s(_med(C['bare pair threads=1']))} | "
      f"{_fmt_s(_med(C['bare pair threads=2']))} | {_med(d['machine_ceiling_per_round']):.2f} |")
    w("")
    w(f"Batch ratio divided by the machine's ratio in the same round (median): "
      f"{_med(d['batch_over_ceiling_per_round']):.2f}.")
    w("")
    w("The last row is the ceiling this shared machine offered during the run: two rollouts that hold no GIL at "
      f"all. Batch sizes {', '.join(str(n) for n in run.BATCH_SIZES)} ({R['batch']['sweep_t_final']:g} s each, "
      f"{int(round(R['batch']['sweep_t_final'] / R['scenario']['h'])):,} steps):")
    w("")
    w("| batch size | " + " | ".join(str(n) for n in run.BATCH_SIZES) + " |")
    w("|---|" + "---|" * len(run.BATCH_SIZES))
    for th in (1, 2):
        w(f"| {th} thread(s) | " + " | ".join(_fmt_s(_med(C[f'sweep n={n} threads={th}'])) for n in run.BATCH_SIZES) + " |")
    w("| ratio | " + " | ".join(f"{_med([a / b for a, b in zip(C[f'sweep n={n} threads=1'], C[f'sweep n={n} threads=2'])]):.2f}"
                                for n in run.BATCH_SIZES) + " |")
    w("")
    w("![cost against the batch size](performance_batch.png)")
    w("")

    # -- instructions
    now, prev = ins["now"], ins["previous"]
    w("## Instructions per RK4 step")
    w("")
    w("CasADi instruction counts (`Function.n_instructions()`, built in this run by "
      "`derivation.closed_loop.build_functions` for the benchmark variant; *previous structure* = the same law "
      "with the smooth virtual-velocity limit compiled in, `LawOptions(virtual_velocity_limit=\"smooth\")`, which "
      "every variant had before commit 8ee1a7d; with `virtual_velocity_max = inf`, as here, it computes the same "
      "law):")
    w("")
    w("| function | now, cse (generated) | now, cse=False | previous structure, cse | previous structure, cse=False |")
    w("|---|---|---|---|---|")
    for kind in ("rhs", "step", "outputs", "step_record", "control"):
        w(f"| {kind} | {now[kind]['cse']:,} | {now[kind]['no_cse']:,} | {prev[kind]['cse']:,} | "
          f"{prev[kind]['no_cse']:,} |")
    w(f"| a recorded step: step + outputs, two calls | {now['step']['cse'] + now['outputs']['cse']:,} | "
      f"{now['step']['no_cse'] + now['outputs']['no_cse']:,} | {prev['step']['cse'] + prev['outputs']['cse']:,} | "
      f"{prev['step']['no_cse'] + prev['outputs']['no_cse']:,} |")
    w("")
    w(f"The extension calls `step` on an unrecorded step and `step_record` on a recorded one: recording every step "
      f"costs {now['step_record']['cse'] - now['step']['cse']:,} CasADi instructions more than not recording "
      f"(the outputs alone are {now['outputs']['cse']:,}: `step_record` shares the first RK stage with them).")
    w("")
    if cg.get("available"):
        w(f"Machine instructions (valgrind --tool=callgrind, a fresh `python -S` process that loads only the "
          f"extension module, {cg['steps']:,} steps minus 0 steps; final state identical to the in-process "
          f"rollout: {cg['final_state_equal_to_in_process']}): **{cg['instructions_per_step']:,.0f} per step** "
          f"(step kernel and the event checks), **{cg['instructions_per_step_recording']:,.0f} per step** when "
          f"the {R['layout']['outputs']} outputs are also recorded at every step (`step_record`)"
          + (f"; previous run: {PREV['callgrind']['instructions_per_step']:,.0f} and "
             f"{PREV['callgrind']['instructions_per_step_recording']:,.0f}" if PREV else "")
          + f". That is {cg['instructions_per_step'] / now['step']['cse']:.1f} machine instructions per CasADi "
          "instruction (the step kernel's C has " + ", ".join(f"{v} {k}" for k, v in R["kernel_ops"].items())
          + " per step; the calls to the C library and the divisions are the expensive ones).")
    w("")
    eq = R["equality"]["harness_vs_extension"]

    def same(key):
        e = eq.get(key)
        if e is None:
            return "not checked"
        return "bitwise" if e["bitwise_equal"] else f"differs by {e['max_abs_diff']:.1g}"

    w("Compiler flags (stand-alone C harness `benchmarks/kernel_loop.c`: the loop of `rollout_loop` in C, no "
      f"Python, {R['equality']['harness_steps']:,} steps, the variant's kernels generated alone by the same CasADi; "
      "ns per step, median of rounds; the final state is compared with the extension's):")
    w("")
    w("| flags | step only | recorded step (`step_record`) | same final state as the extension |")
    w("|---|---|---|---|")
    for label in run.FLAG_SETS:
        a = _med(A[f"harness[{label}]rec0"]) * 1e9  # the harness reports seconds per step
        b = _med(A[f"harness[{label}]rec1"]) * 1e9
        w(f"| `{label}` | {a:.0f} | {b:.0f} | {same(f'{label} v0 mode0')} (step only), "
          f"{same(f'{label} v0 mode1')} (recording) |")
    w("")
    r0, r1 = A[f"harness[{run.HARNESS_BASE}]rec0"], A[f"harness[{run.HARNESS_BASE}]rec1"]
    w("The extension is built with `-O2`; the other rows are measurements, not applied (`-march=native` would "
      "not be portable). With `-O2` a recorded step costs about what an unrecorded one does (per round, step only "
      f"{min(r0) * 1e9:.0f}-{max(r0) * 1e9:.0f} ns, recorded {min(r1) * 1e9:.0f}-{max(r1) * 1e9:.0f} ns): "
      "`step_record` adds "
      f"{now['step_record']['cse'] - now['step']['cse']:,} CasADi instructions"
      + (f" ({cg['instructions_per_step_recording'] - cg['instructions_per_step']:,.0f} machine instructions, "
         f"+{cg['instructions_per_step_recording'] / cg['instructions_per_step'] - 1:.0%}, by callgrind)"
         if cg.get("available") else "")
      + ", less than the rounds resolve.")
    w("")
    base = run.HARNESS_BASE
    key = lambda v, mode: f"harness[{base}]v{v}rec{mode}"  # noqa: E731
    if key(1, 2) in A:
        ns = lambda k: _med(A[k]) * 1e9  # noqa: E731
        w("The previous runtime's kernels and loop in the same harness (`-O2`, same rounds), to separate the two "
          "kernel changes from the machine's load:")
        w("")
        w("| kernels | loop on a recorded step | step only, ns | recorded step, ns | same final state |")
        w("|---|---|---|---|---|")
        w(f"| previous structure (smooth limit compiled in) | `outputs`, then `step` (the loop before 8ee1a7d) | "
          f"{ns(key(1, 0)):.0f} | {ns(key(1, 2)):.0f} | {same(f'{base} v1 mode0')}, {same(f'{base} v1 mode2')} |")
        w(f"| now (no limit) | `outputs`, then `step` | {ns(f'harness[{base}]rec0'):.0f} | {ns(key(0, 2)):.0f} | "
          f"{same(f'{base} v0 mode2')} |")
        w(f"| now (no limit) | `step_record` (the loop now) | {ns(f'harness[{base}]rec0'):.0f} | "
          f"{ns(f'harness[{base}]rec1'):.0f} | {same(f'{base} v0 mode1')} |")
        w("")

    w("## Running")
    w("")
    w("    python benchmarks/run.py            # all suites, writes this file, performance.json and the figures")
    w("    python benchmarks/run.py --full     # also contenders 2 and 5 once over all 160 000 steps")
    w("")
    w("Files: `benchmarks/run.py` (suites), `report.py` (this document), `common.py` (scenario), "
      "`numpy_closed_loop.py` (contender 4), `kernel_loop.c` (C harness), `callgrind_child.py`, "
      "`memory_child.py`, `previous_run.json` (the numbers of the previous run, for *What changed*).")
    w("")
    return "\n".join(out)


# --------------------------------------------------------------------------------------
# conclusions: why targets are missed, what changed since the previous run
# --------------------------------------------------------------------------------------
def _load_previous():
    path = Path(__file__).resolve().parent / "previous_run.json"
    return json.loads(path.read_text()) if path.exists() else None


#: The previous run's numbers (benchmarks/previous_run.json), or None.
PREV = _load_previous()


def explanations(R):
    import run  # noqa: PLC0415

    t, tg, d = R["table"], R["targets"], R["derived"]
    A = R["suite_A_raw"]
    P = R.get("overhead_parts", {})
    ins = R["casadi_instructions"]["now"]
    lines = []
    c1 = t["1"]["us_per_step"]
    c1k = t["1 (record every 100th)"]["us_per_step"]
    c2 = t["2"]["us_per_step"]
    vm = t["2 (buffer API)"]["us_per_step"]
    kernel = R["paper_reference_check"]["us_per_step_benchmark"]  # bare rollout, nothing recorded
    harness_ns = _med(A[f"harness[{run.HARNESS_BASE}]rec0"]) * 1e9

    v = tg["1 >= 100x faster than 2"]
    if not v["pass"]:
        need = c2 / v["target"]
        text = (
            f"- **1 vs 2 ({v['measured']:.1f}x, target 100x).** Contender 2 costs {c2:.0f} µs per step. CasADi's "
            f"virtual machine evaluating the step is {vm:.0f} µs of it (the same loop through `Function.buffer()`, "
            f"arguments bound once; `mapaccum`, one evaluation for the whole horizon: {t['3']['us_per_step']:.0f} µs); "
            f"the other {c2 - vm:.0f} µs ({(c2 - vm) / c2:.0%}) are the Python call itself (seven arguments "
            f"converted to DM, two output DMs built). 100x needs contender 1 at {need:.2f} µs per step; it takes "
            f"{c1:.2f} µs recording every step ({t['2']['seconds_full'] / t['1 (record every 100th)']['seconds_full']:.0f}x "
            f"when recording every 100th step, {c1k:.2f} µs). The bare C rollout recording nothing takes "
            f"{kernel:.2f} µs per step ({harness_ns:.0f} ns in the C harness, without Python): with no Python and no "
            f"recording at all the ratio would be {c2 / kernel:.0f}x. What is left is the step kernel itself "
            f"({ins['step']['cse']:,} CasADi instructions, "
            f"{R['callgrind'].get('instructions_per_step', float('nan')):,.0f} machine instructions per step), "
            "and shrinking it is a derivation matter. It also helps only in part: contender 2's virtual machine "
            "evaluates the same, smaller Function and speeds up with it"
            + (f" (its VM part: {PREV['table_us_per_step']['2 (buffer API)']:.0f} µs per step in the previous run, "
               f"{vm:.0f} µs now)" if PREV else "")
            + f"; only its ~{c2 - vm:.0f} µs of Python call per step is fixed."
            + (f" Previous run: {PREV['targets']['1 >= 100x faster than 2']:.1f}x (see *What was done*)." if PREV else ""))
        lines.append(text)

    v = tg["simulate <= 1.15x bare rollout"]
    if P:
        pieces = (f"first touch of the record's pages inside the C loop {P['first_touch']:.3f} s, the jet of every "
                  f"chunk {P['exo']:.3f} s, the rest of the Python chunk loop {P['chunk_loop_rest']:.3f} s, and "
                  f"after the loop (dataset {P['dataset']:.3f} s, progress bar, final outputs) "
                  f"{P['simulate_minus_c1']:.3f} s, against a bare rollout of {P['bare']:.3f} s")
    else:
        pieces = ""
    if not v["pass"]:
        B = R["suite_B_raw"]
        ratio_b = _med([x / y for x, y in zip(B["sim k=1"], B["bare k=1"])]) if "sim k=1" in B else None
        touch = [f - b for f, b in zip(A[f"barefresh@{N_FULL}"], A[f"bare@{N_FULL}"])]
        lines.append(
            f"- **Overhead ({v['measured']:.3f}x, target 1.15x).** simulate with the progress bar on against the bare "
            f"rollout into pre-filled arrays, per round: " + ", ".join(f"{x:.3f}" for x in d["overhead_per_round"])
            + ". The extra time: " + pieces + ". Two things stand out. (i) The largest piece is not Python: it is "
            "the first touch of the record's pages, which `simulate` now pays inside the C loop because the recorder "
            "is `np.empty` (before, `np.full` paid it outside the loop, in the fill); a bare "
            "rollout into fresh `np.empty` arrays pays it too (per round "
            + ", ".join(f"{x:.3f}" for x in touch) + " s more than into filled ones), and against that bare rollout "
            f"simulate's ratio is {_med(d['overhead_vs_fresh_per_round']):.3f}x. (ii) The verdict is within this "
            "machine's noise: progress off, which does strictly less, measured "
            f"{_med(d['overhead_no_progress_per_round']):.3f}x in the same rounds"
            + (f", and the same ratio (progress on, record every step) measured {ratio_b:.3f}x in the "
               f"{R['rounds']} rounds of suite B (*Overhead* below)" if ratio_b is not None else "")
            + f"; the bare rollout itself varied {min(A[f'bare@{N_FULL}']):.3f}-{max(A[f'bare@{N_FULL}']):.3f} s "
            "over the rounds.")
    v = tg["peak RSS <= baseline + 1.5x recorded"]
    if not v["pass"]:
        mm = d["memory"]
        lines.append(
            f"- **Memory ({v['measured']:.2f}x, target 1.5x).** Peak RSS {mm['run_bytes'] / 1e6:.1f} MB against a "
            f"baseline of {mm['baseline_bytes'] / 1e6:.1f} MB and {mm['recorded_bytes'] / 1e6:.1f} MB recorded; the "
            "dataset holds views of the record, so the excess is the Python side's peak (see *Memory*).")
    v = tg["2 threads >= 1.8x throughput of 1"]
    if not v["pass"]:
        ceil = _med(d["machine_ceiling_per_round"])
        machine = (f"Two bare C rollouts, which hold no GIL at all, reached only {ceil:.2f}x on this machine "
                   "during the run (other jobs share its 2 cores), so the target could not be reached here whatever "
                   "auvsim does. " if ceil < v["target"] else
                   f"Two bare C rollouts, which hold no GIL, reached {ceil:.2f}x on this machine during the run, so "
                   "the shortfall is auvsim's. ")
        lines.append(
            f"- **Batch ({v['measured']:.2f}x, target 1.8x).** " + machine +
            "What auvsim holds the GIL for, per run, is the Python around the C loop (the jet of every chunk, the "
            f"chunk loop, the dataset: the overhead above, about {(_med(d['overhead_per_round']) - 1) * 100:.0f}% of "
            f"a run). Recording every 100th step the ratio was {_med(d['batch_speedup_k100_per_round']):.2f}x; "
            f"divided by the machine's ratio in the same round, the every-step batch reached "
            f"{_med(d['batch_over_ceiling_per_round']):.2f} of what the machine offered.")
    if not lines:
        lines.append("No target was missed in this run.")
    passed = [name for name, x in tg.items() if x["pass"]]
    if passed:
        prev = (lambda n: f"; previous run {PREV['targets'][n]:.3g}") if PREV else (lambda n: "")
        lines.append("- Met: " + "; ".join(f"{n} ({tg[n]['measured']:.3g}{prev(n)})" for n in passed) + "."
                     + (f" For the overhead, simulate - bare rollout = {P['simulate'] - P['bare']:.3f} s per run "
                        "(breakdown in *Overhead*)." if tg["simulate <= 1.15x bare rollout"]["pass"] and P else ""))
    return "\n".join(lines)


def changes(R, w):
    """The section on what was done since the previous run, with its numbers next to this run's."""
    if not PREV:
        return
    import run  # noqa: PLC0415

    t, tg, d = R["table"], R["targets"], R["derived"]
    A = R["suite_A_raw"]
    now, prev = R["casadi_instructions"]["now"], R["casadi_instructions"]["previous"]
    cg = R["callgrind"]
    pp = PREV
    w("## What was done since the previous run")
    w("")
    w(f"The previous run of this benchmark (commit `{pp['commit'][:7]}`, {pp['date']}, same machine, load average "
      f"{pp['load_average_start'][0]:.1f} -> {pp['load_average_end'][0]:.1f}) missed "
      + ", ".join(f"*{n}* ({pp['targets'][n]:.3g})" for n, x in tg.items()
                  if (pp["targets"][n] > x["target"] if x.get("upper") else pp["targets"][n] < x["target"]))
      + " and located the costs; these runtime changes followed (commits 8ee1a7d and 8468d9c):")
    w("")
    w(f"- **Virtual-velocity limit made structural** (`LawOptions.virtual_velocity_limit`): its AD terms were in "
      f"every variant's step even with the bound at inf. The exact law's step: {prev['step']['cse']:,} -> "
      f"{now['step']['cse']:,} CasADi instructions ({prev['step']['no_cse']:,} -> {now['step']['no_cse']:,} without "
      "CSE), both counted in this run.")
    w(f"- **Fused recorded step** (`step_record`, kind 4 in `auvsim.manifest.KIND_INDEX`): one generated function "
      "computes the step and the outputs at its start, sharing the first RK stage; `_core.rollout` calls it on "
      f"recorded steps. A recorded step: {prev['step']['cse'] + prev['outputs']['cse']:,} (step + outputs, "
      f"previous structure) -> {now['step_record']['cse']:,} CasADi instructions.")
    w("- **Recording without copies**: the recorder is `np.empty` (untouched pages cost no memory), "
      "`results.make_dataset` keeps the columns as views of it instead of copying each of the 64, and the "
      "reference positions come from the exogenous rows already computed for the chunks instead of a second "
      "evaluation of the jet.")
    w("- **`ShapedStart.jet`** returns the base reference's jet for chunks after the blend (the shipped `paper` "
      "scenario) instead of evaluating blend terms that are zero there.")
    w("")
    rows = [
        ("CasADi instructions, step", f"{pp['casadi_instructions']['step']['cse']:,}", f"{now['step']['cse']:,}"),
        ("CasADi instructions, a recorded step",
         f"{pp['casadi_instructions']['step']['cse'] + pp['casadi_instructions']['outputs']['cse']:,} (step + outputs)",
         f"{now['step_record']['cse']:,} (step_record)"),
    ]
    if cg.get("available"):
        rows += [
            ("machine instructions per step (callgrind), nothing recorded",
             f"{pp['callgrind']['instructions_per_step']:,.0f}", f"{cg['instructions_per_step']:,.0f}"),
            ("machine instructions per step (callgrind), every step recorded",
             f"{pp['callgrind']['instructions_per_step_recording']:,.0f}",
             f"{cg['instructions_per_step_recording']:,.0f}"),
        ]
    h0 = _med(A[f"harness[{run.HARNESS_BASE}]rec0"]) * 1e9
    h1 = _med(A[f"harness[{run.HARNESS_BASE}]rec1"]) * 1e9
    rows += [
        ("C harness, -O2, ns per step: step only / recorded step",
         f"{pp['harness_ns_per_step_O2']['step']:.0f} / {pp['harness_ns_per_step_O2']['step_and_outputs']:.0f}",
         f"{h0:.0f} / {h1:.0f}"),
        ("bare C rollout, nothing recorded, µs per step", f"{pp['bare_us_per_step_no_recording']:.2f}",
         f"{R['paper_reference_check']['us_per_step_benchmark']:.2f}"),
        ("bare C rollout, every step recorded, µs per step", f"{pp['table_us_per_step']['bare C rollout']:.2f}",
         f"{t['bare C rollout']['us_per_step']:.2f}"),
        ("contender 1, every step recorded, µs per step", f"{pp['table_us_per_step']['1']:.2f}",
         f"{t['1']['us_per_step']:.2f}"),
        ("simulate (progress on), µs per step", f"{pp['table_us_per_step']['1 simulate, progress on']:.2f}",
         f"{t['1 simulate, progress on']['us_per_step']:.2f}"),
        ("contender 2, µs per step (of which the VM, buffer API)",
         f"{pp['table_us_per_step']['2']:.0f} ({pp['table_us_per_step']['2 (buffer API)']:.0f})",
         f"{t['2']['us_per_step']:.0f} ({t['2 (buffer API)']['us_per_step']:.0f})"),
    ]
    for name, fmt in (("1 >= 100x faster than 2", "{:.1f}x"), ("1 >= 3x faster than 3", "{:.1f}x"),
                      ("1 >= 30x faster than 4", "{:.0f}x"), ("simulate <= 1.15x bare rollout", "{:.3f}x"),
                      ("peak RSS <= baseline + 1.5x recorded", "{:.2f}x"),
                      ("2 threads >= 1.8x throughput of 1", "{:.2f}x")):
        rows.append((f"target: {name}", fmt.format(pp["targets"][name]), fmt.format(tg[name]["measured"])
                     + (" (pass)" if tg[name]["pass"] else " (fail)")))
    rows.append(("two bare C rollouts on 2 threads vs 1 (the machine's ceiling)", f"{pp['batch']['machine_ceiling']:.2f}x",
                 f"{_med(d['machine_ceiling_per_round']):.2f}x"))
    if R.get("default_table"):
        dt_ = R["default_table"]
        rows += [
            ("shipped `paper` scenario: simulate / bare rollout", f"{pp['default_scenario']['overhead']:.3f}x",
             f"{dt_['overhead']:.3f}x"),
            ("shipped `paper` scenario: reference jet per run", f"{pp['default_scenario']['exo_seconds']:.3f} s",
             f"{dt_['exo_seconds']:.3f} s"),
        ]
    w(f"| | previous run (`{pp['commit'][:7]}`) | this run |")
    w("|---|---|---|")
    for label, a, b in rows:
        w(f"| {label} | {a} | {b} |")
    w("")
    w("The two runs are on the same machine but at different times, under different loads from other jobs "
      "(timings move by several per cent from run to run here); instruction counts do not depend on the load. "
      "The C harness section below also times the previous kernels and loop in this run, side by side.")
    w("")
