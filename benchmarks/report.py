"""docs/performance.md and the figures, from docs/performance.json alone.

run.py writes the JSON (the measurements, the settings they were measured under, the targets and
the previous run's numbers); this module reads only that file: no horizon, target or setting of
run.py, settings.py or common.py is used here, so a report rendered again from an old JSON shows
that run as it was. One function per section of the document, one per figure.
"""

from __future__ import annotations

import json
from pathlib import Path

import build_report
import lanes_report
from common import median as med

#: The figures, by the name the document links them under.
FIGURES = {"horizon": "performance_horizon.png", "record": "performance_record_interval.png",
           "batch": "performance_batch.png"}
#: How the targets table shows each target's measurement (by target id).
TARGET_FORMATS = {"vs2": "{:.3g}x", "vs4": "{:.3g}x", "vs3": "{:.3g}x", "overhead": "{:.3f}x",
                  "memory": "{:.2f}x the recorded bytes above the baseline", "batch": "{:.2f}x"}
#: ... and the before/after table.
CHANGE_FORMATS = {"vs2": "{:.1f}x", "vs3": "{:.1f}x", "vs4": "{:.0f}x", "overhead": "{:.3f}x",
                  "memory": "{:.2f}x", "batch": "{:.2f}x"}
#: The order of the before/after table's target rows.
CHANGE_ORDER = ("vs2", "vs3", "vs4", "overhead", "memory", "batch")
#: Row labels of the linearity table and of the horizon figure, by contender key.
CONTENDER_LABELS = {"c1": "1", "c2": "2", "c2naive": "2 naive", "c2buf": "2 buffer API", "c3": "3", "c5": "5",
                    "c5buf": "5 buffer API"}


def render(out_dir):
    """Read ``out_dir/performance.json``; write performance.md and the figures next to it."""
    out_dir = Path(out_dir)
    R = json.loads((out_dir / "performance.json").read_text())
    if "settings" not in R:
        raise SystemExit(f"{out_dir / 'performance.json'} has no settings (written by an older run.py, which "
                         "kept them in its code): run `python benchmarks/run.py` again to measure afresh")
    figures(R, out_dir)
    # the last sections, on the lanes and on the build and the tests, from their own files
    # (benchmarks/lanes_report.py, benchmarks/build_report.py)
    (out_dir / "performance.md").write_text(
        markdown(R) + "\n".join(lanes_report.section(out_dir) + build_report.section(out_dir)))
    return R


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------
def _fmt_s(s):
    return f"{s:.3g} s" if s >= 0.01 else f"{s * 1e3:.3g} ms"


def _pf(ok):
    return "**PASS**" if ok else "**FAIL**"


def _steps(n):
    """160 000: a space between thousands, as the running text writes step counts."""
    return f"{int(n):,}".replace(",", " ")


def _count(n):
    return f"{n / 1e6:g} million" if n >= 1e6 else f"{int(n):,}"


def _vec(values):
    return "[" + ", ".join(f"{v:.5g}" for v in values) + "]"


def _toml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, str):
        return f'"{value}"'
    return _vec(value)


def _ratios(a, b):
    return [x / y for x, y in zip(a, b)]


def target(R, tid):
    """(label, entry) of the target with id ``tid``."""
    for label, entry in R["targets"].items():
        if entry["id"] == tid:
            return label, entry
    raise KeyError(tid)


def _missed(entry, value):
    return value > entry["target"] if entry["at_most"] else value < entry["target"]


def _horizon_s(R):
    S = R["settings"]
    return S["t_final"] - S["t_start"]


# --------------------------------------------------------------------------------------
# figures
# --------------------------------------------------------------------------------------
def figures(R, out_dir):
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    for name, draw in (("horizon", figure_horizon), ("record", figure_record_interval), ("batch", figure_batch)):
        fig = draw(R, plt)
        fig.tight_layout()
        fig.savefig(out_dir / FIGURES[name], dpi=130)
        plt.close(fig)


def figure_horizon(R, plt):
    """Cost against the horizon, every contender."""
    S, A = R["settings"], R["suite_A_raw"]
    N, h = S["n_full"], R["scenario"]["h"]
    fig, ax = plt.subplots(figsize=(8.5, 5.8))
    series = [
        ("c1", "1: compiled rollout (as simulate calls it)", "C0", "o"),
        ("c2", "2: CasADi step per step (tuned)", "C1", "s"),
        ("c2naive", "2: CasADi step per step (naive, NumPy in/out)", "C1", "v"),
        ("c3", "3: step.mapaccum(N)", "C2", "^"),
        ("c2buf", "2: CasADi step per step (Function.buffer)", "C1", "<"),
        ("c5", "5: casadi.external per step", "C4", "D"),
        ("c5buf", "5: casadi.external per step (Function.buffer)", "C4", ">"),
    ]
    for key, label, color, marker in series:
        points = S["horizons"][key]
        y = [med(A[f"{key}@{n}"]) for n in points]
        ax.loglog(points, y, marker=marker, color=color, label=label,
                  linestyle=":" if key in ("c2naive", "c2buf", "c5buf") else "-")
        if points[-1] < N:
            ax.loglog([points[-1], N], [y[-1], y[-1] * N / points[-1]], color=color, linestyle="--", linewidth=0.8)
    x4 = [T / h for T in S["c4_seconds"]]
    y4 = [med([r["seconds"] for r in R["c4_runs"][f"c4@{T}"]]) for T in S["c4_seconds"]]
    ax.loglog(x4, y4, marker="P", color="C3", label="4: NumPy rhs + SciPy RK45 (matched accuracy)")
    ax.loglog([x4[-1], N], [y4[-1], R["table"]["4"]["seconds_full"]], color="C3", linestyle="--", linewidth=0.8)
    ax.loglog([N], [med(A[f"sim@{N}"])], marker="*", markersize=12, color="k", linestyle="none",
              label="auvsim.simulate (full horizon)")
    ax.loglog([N], [med(A[f"bare@{N}"])], marker="x", markersize=9, color="C0", linestyle="none",
              label="bare C rollout (one call)")
    colors = {"c2": "C1", "c3": "C2", "c5": "C4"}
    for key, val in R.get("full_horizon_single", {}).items():
        ax.loglog([N], [val["seconds"]], marker="o", markerfacecolor="none", markersize=12,
                  color=colors[key], linestyle="none")
    ax.plot([], [], marker="o", markerfacecolor="none", color="gray", linestyle="none",
            label="single run over the full horizon")
    ax.plot([], [], color="gray", linestyle="--", linewidth=0.8, label=f"linear extrapolation to {_steps(N)} steps")
    ax.set_xlabel(f"horizon [RK4 steps of h = {h:g} s]  (contender 4: simulated time / h; it takes adaptive steps)")
    ax.set_ylabel("wall time [s]  (median of rounds)")
    ax.set_title(f"Cost against the horizon, {R['scenario']['variant']} closed loop")
    secax = ax.secondary_xaxis("top", functions=(lambda n: n * h, lambda t: t / h))
    secax.set_xlabel("simulated time [s]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def figure_record_interval(R, plt):
    """Cost of simulate and the bare rollout against the recording interval, and their ratio."""
    B, ks = R["suite_B_raw"], R["settings"]["record_every"]
    _, overhead = target(R, "overhead")
    sim_t = [med(B[f"sim k={k}"]) for k in ks]
    bare_t = [med(B[f"bare k={k}"]) for k in ks]
    ratio = [med(_ratios(B[f"sim k={k}"], B[f"bare k={k}"])) for k in ks]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    a1.semilogx(ks, sim_t, "o-", label="auvsim.simulate (progress on)")
    a1.semilogx(ks, bare_t, "s-", label="bare C rollout (one call, same recording)")
    a1.set_xlabel("recording interval record_every [steps]")
    a1.set_ylabel(f"wall time for {_steps(R['settings']['n_full'])} steps [s]")
    a1.set_ylim(bottom=0)
    a1.grid(True, which="both", alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title("Cost against the recording interval")
    a2.semilogx(ks, ratio, "o-", color="C2")
    a2.axhline(overhead["target"], color="r", linestyle="--", label=f"target {overhead['target']:g}")
    a2.set_xlabel("recording interval record_every [steps]")
    a2.set_ylabel("simulate / bare rollout [-]  (median of rounds)")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    a2.set_title("Overhead of simulate")
    return fig


def figure_batch(R, plt):
    """Cost of a batch against its size on one and two threads, and the speed-up."""
    C, S = R["batch"]["raw"], R["settings"]["batch"]
    ns, (one, two) = S["sizes"], S["threads"]
    _, batch = target(R, "batch")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.4))
    for t, marker in ((one, "o"), (two, "s")):
        a1.plot(ns, [med(C[f"sweep n={n} threads={t}"]) for n in ns], marker=marker, label=f"{t} thread(s)")
    steps_each = int(round(R["batch"]["sweep_t_final"] / R["scenario"]["h"]))
    a1.set_xlabel(f"batch size [scenarios, each {steps_each:,} steps]")
    a1.set_ylabel("wall time of the batch [s]")
    a1.set_ylim(bottom=0)
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title("Cost against the batch size (ThreadPoolExecutor)")
    sp = [med(_ratios(C[f"sweep n={n} threads={one}"], C[f"sweep n={n} threads={two}"])) for n in ns]
    a2.plot(ns, sp, "o-", color="C2", label=f"simulate batch, {two} vs {one} thread")
    a2.axhline(batch["target"], color="r", linestyle="--", label=f"target {batch['target']:g}")
    a2.axhline(med(R["derived"]["machine_ceiling_per_round"]), color="gray", linestyle=":",
               label=f"two bare C rollouts, {two} vs {one} thread (machine now)")
    a2.set_xlabel("batch size [scenarios]")
    a2.set_ylabel(f"throughput ratio {two} threads / {one} thread [-]")
    a2.set_ylim(0, 2.2)
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    a2.set_title("Parallel speed-up")
    return fig


# --------------------------------------------------------------------------------------
# the document
# --------------------------------------------------------------------------------------
def markdown(R):
    sections = (section_header, section_method, section_contenders, section_targets, section_missed,
                section_changes, section_default_scenario, section_accuracy, section_linearity, section_overhead,
                section_memory, section_batch, section_instructions, section_running)
    out = []
    for section in sections:
        out += section(R)
    return "\n".join(out)


def summary_text(R):
    """The contender table and the targets, for the terminal."""
    N = R["settings"]["n_full"]
    lines = ["", f"contender                      {N // 1000}k steps   us/step   ratio to 1 (median of rounds)"]
    for key, row in R["table"].items():
        lines.append(f"{key:30s} {row['seconds_full']:9.3f} s {row['us_per_step']:9.2f}   "
                     f"{row['ratio_vs_1_median_of_rounds']:8.2f}")
    lines.append("")
    for name, t in R["targets"].items():
        lines.append(f"{'PASS' if t['pass'] else 'FAIL'}  {name}: measured {t['measured']:.3g} (target {t['target']:g})")
    return "\n".join(lines)


def section_header(R):
    m = R["machine"]
    smoke = (" **Smoke run (`AUVSIM_BENCH_SMOKE=1`): tiny horizons, one round; the numbers mean nothing.**"
             if R["settings"]["smoke"] else "")
    return [
        "# Performance",
        "",
        "Written by `python benchmarks/run.py` (the numbers below are from the run of "
        f"{m['date']}; rerun to refresh). Machine: {m['cpu']}, {m['cores']} cores, shared with other jobs "
        f"(load average {R['load_average_start'][0]:.1f} at the start, {R['load_average_end'][0]:.1f} at the end); "
        f"Python {m['python']}, NumPy {m['numpy']}, SciPy {m['scipy']}, CasADi {m['casadi']}, {m['gcc']}; "
        f"commit `{m['commit'][:7]}`. "
        f"The whole run took {R['total_seconds'] / 60:.1f} min. Raw per-round numbers and the settings of the run "
        "(horizons, targets, flags): `docs/performance.json`, from which this document is rendered. "
        f"Generated code: source sha256 `{str(R['tree_start']['generated_source_sha256'])[:12]}`"
        + ("" if R.get("tree_end") == R["tree_start"] else " -- **generated/ or the extension changed during the "
           "run; the numbers mix two builds**") + "." + smoke,
        "",
    ]


def section_method(R):
    S, sc = R["settings"], R["scenario"]
    N, rounds = S["n_full"], R["rounds"]
    H = S["horizons"]
    rc = R["equality"]["record"]
    ini, changes = sc["initial"], sc["changes"]
    ref = sc["reference"]
    events = ", ".join(f"`{'events.' if i == 0 else ''}{k} = {_toml(v)}`"
                       for i, (k, v) in enumerate(changes["events"].items()))
    ds_ = R.get("default_scenario")
    prc = R["paper_reference_check"]
    attempt = R["corner_attempts"][prc["attempt"]]
    corners = prc.get("corners") or []
    corner_text = f"corners {corners[0]}-{corners[-1]}, " if len(corners) > 1 else (
        f"corner {corners[0]}, " if corners else "")
    equality = R["equality"]
    return [
        "## Method",
        "",
        f"- **Workload**: the paper's Section 5 closed loop with its exact law (built-in scenario `{sc['base']}`, "
        f"variant `{sc['variant']}`: exact corrected law, shunting regulator, estimator, no input limits, "
        "the paper's vehicle, gains and disturbance), classical RK4, "
        f"h = {sc['h']:g} s, {_horizon_s(R):g} s = {N:,} steps, started on the spiral as `{sc['base']}` defines "
        f"it (`initial.position = {_vec(ini['position'])}`, `velocity = {_vec(ini['velocity'])}`, "
        f"`attitude_deg = {_vec(ini['attitude_deg'])}`), with {events}."
        + (f" The default built-in scenario, `{ds_['name']}`, runs another law (variant `{ds_['variant']}`); it is "
           f"measured as well, below (*The built-in `{ds_['name']}` scenario as shipped*)." if ds_ else ""),
        "- **Reference**: the paper's own reference (spiral, then the corners a-f) does not run the horizon from "
        "this start: " + "; ".join(f"{k}: `{v['event']}` at t = {v['t_end_s']:.1f} s"
                                    for k, v in R["corner_attempts"].items()) +
        f". So the benchmark uses `reference.type = {_toml(changes['reference']['type'])}` with its defaults, which "
        f"*is* the paper's spiral dive (R = {ref['radius']:g} m, {ref['omega']:g} rad/s, {ref['climb']:g} m/s "
        f"climb), continued over the whole {_horizon_s(R):g} s. It completes all "
        f"{sc['steps_done']:,} steps with finite states (largest position error E = "
        f"{sc['max_E_m']:.2g} m, largest |theta| = {sc['max_abs_theta_deg']:.2f} deg). "
        "The generated code does the same operations whatever the state and the jet (an input), so this changes "
        "what is computed, not how fast: the bare rollout over the first "
        f"{prc['steps']:,} steps of the paper's own reference ({corner_text}with limits "
        f"{prc['attempt'].removeprefix('tau_max ')}, which runs to {attempt['t_end_s']:.0f} s) costs "
        f"{prc['us_per_step_paper_reference']:.3g} µs per step against "
        f"{prc['us_per_step_benchmark']:.3g} µs on the benchmark scenario (median of rounds).",
        f"- **Timing**: `time.perf_counter` wall time. Every suite runs in {rounds} rounds; in each round every "
        "contender runs once, and the order rotates from round to round (interleaved), so that the machine's load "
        "hits all contenders alike. Numbers are medians over the rounds; a ratio is the median of the per-round "
        "ratios (the ratio of the medians is in the JSON and agrees closely).",
        f"- **Same work**: before timing, every contender's state after {equality['steps']:,} steps is compared with "
        "auvsim's (max abs difference: "
        + ", ".join(f"{k} {v:.1g}" for k, v in equality["max_abs_diff_final_state_vs_c1"].items())
        + "): contenders 2, 3 (CasADi's virtual machine) and 5 (the compiled C) evaluate the same step "
        "Function and agree with auvsim to the last bit. Contender 1's record of the states over these steps "
        f"against simulate's: max abs difference {rc['states_max_abs_diff_c1_vs_simulate']:.1g} "
        f"({rc['rows_c1']:,} and {rc['rows_simulate']:,} rows: simulate adds the final state); final state after "
        f"{equality['harness_steps']:,} steps with every step recorded (`step_record`) and with nothing recorded "
        f"(`step`): " + ("bitwise equal." if rc["final_state_recording_vs_not_bitwise_equal"] else
                          f"differ by {rc['final_state_recording_vs_not_max_abs_diff']:.1g}."),
        "- **Shorter horizons** (allowed by the brief): contenders 2 and 5 are timed on "
        f"{max(H['c2']):,} steps, 2 (naive) on {max(H['c2naive']):,}, 3 on {max(H['c3']):,} and 4 on "
        f"{max(S['c4_seconds']):g} s of simulated time, then scaled linearly to {_steps(N)} steps (4: by its "
        f"number of right-hand-side evaluations over {_horizon_s(R):g} s, counted in the calibration run). The "
        "cost is linear in the horizon: see *Linearity* below and `performance_horizon.png`.",
        "",
    ]


def section_contenders(R):
    S, t = R["settings"], R["table"]
    N, K = S["n_full"], S["sparse_every"]
    out = [f"## Contenders, {_steps(N)} steps", "",
           "| | contender | wall time (median) | range over rounds | µs / step | ratio to 1 | timed on |",
           "|---|---|---|---|---|---|---|"]
    for key, row in t.items():
        if row["measured_in"] == "seconds":
            on = f"{row['measured_on']:g} s, scaled"
        else:
            on = "full horizon" if row["measured_on"] == N else f"{row['measured_on']:,} steps, scaled"
        out.append(f"| {key} | {row['description']} | {_fmt_s(row['seconds_full'])} | {_fmt_s(row['min'])} – "
                   f"{_fmt_s(row['max'])} | {row['us_per_step']:.3g} | {row['ratio_vs_1_median_of_rounds']:.3g} | "
                   f"{on} |")
    out += [
        "",
        "\"ratio to 1\" = time of the row / time of contender 1 in the same round (median over rounds): above 1 means "
        f"slower than auvsim's compiled rollout. Contender 1 records all {R['layout']['states']} states and "
        f"{R['layout']['outputs']} outputs at every step "
        "(the default of `simulate`), which the others do not: it is the conservative choice; recording every "
        f"{K}th step is {t['1']['seconds_full'] / t[f'1 (record every {K}th)']['seconds_full']:.2f}x faster.",
        "",
    ]
    return out


def section_targets(R):
    t, tg, d = R["table"], R["targets"], R["derived"]
    out = ["## Targets", "", "| target | measured | result |", "|---|---|---|"]
    for name, v in tg.items():
        out.append(f"| {name} | {TARGET_FORMATS.get(v['id'], '{:.3g}').format(v['measured'])} | {_pf(v['pass'])} |")
    out.append("")
    _, batch = target(R, "batch")
    ceilings = d["machine_ceiling_per_round"]
    ceil = med(ceilings)
    if ceil < batch["target"]:
        good = [i for i, c in enumerate(ceilings) if c >= batch["target"]]
        out += [
            "Caution on the batch verdict: in the same rounds, two bare C rollouts on two threads (no Python, no "
            f"GIL) reached only {ceil:.2f}x median (per round: " + ", ".join(f"{c:.2f}" for c in ceilings)
            + "): other jobs took one of the two cores part of the time. "
            + ((f"In the rounds where the machine offered two free cores (ceiling >= {batch['target']:g}) the batch "
                "ratio was " + ", ".join(f"{d['batch_speedup_per_round'][i]:.2f}" for i in good)
                + " (record every step) and "
                + ", ".join(f"{d['batch_speedup_sparse_per_round'][i]:.2f}" for i in good)
                + f" (every {R['settings']['sparse_every']}th).") if good else "No round had two free cores.")
            + " See *Batches on threads*.",
            "",
        ]
    out += [
        "Against the naive per-step loop (NumPy in and out, as `auvsim.core.backend.CasadiBackend` calls it) contender 1 "
        f"is {t['2 (naive)']['ratio_vs_1_median_of_rounds']:.3g}x faster; against casadi.external of the same "
        f"compiled code called per step (5) {t['5']['ratio_vs_1_median_of_rounds']:.3g}x.",
        "",
    ]
    return out


def section_missed(R):
    """Why the missed targets are missed (and which were met)."""
    S, t, tg, d = R["settings"], R["table"], R["targets"], R["derived"]
    N, K = S["n_full"], S["sparse_every"]
    A = R["suite_A_raw"]
    P = R.get("overhead_parts", {})
    PREV = R.get("previous_run")
    ins = R["casadi_instructions"]["now"]
    base = S["harness"]["base"]
    lines = []
    c1 = t["1"]["us_per_step"]
    c1k = t[f"1 (record every {K}th)"]["us_per_step"]
    c2 = t["2"]["us_per_step"]
    vm = t["2 (buffer API)"]["us_per_step"]
    kernel = R["paper_reference_check"]["us_per_step_benchmark"]  # bare rollout, nothing recorded
    harness_ns = med(A[f"harness[{base}]rec0"]) * 1e9

    label, v = target(R, "vs2")
    if not v["pass"]:
        need = c2 / v["target"]
        prev = PREV["targets"].get(label) if PREV else None
        lines.append(
            f"- **1 vs 2 ({v['measured']:.1f}x, target {v['target']:g}x).** Contender 2 costs {c2:.0f} µs per step. "
            f"CasADi's virtual machine evaluating the step is {vm:.0f} µs of it (the same loop through "
            "`Function.buffer()`, arguments bound once; `mapaccum`, one evaluation for the whole horizon: "
            f"{t['3']['us_per_step']:.0f} µs); the other {c2 - vm:.0f} µs ({(c2 - vm) / c2:.0%}) are the Python call "
            f"itself (seven arguments converted to DM, two output DMs built). {v['target']:g}x needs contender 1 at "
            f"{need:.2f} µs per step; it takes {c1:.2f} µs recording every step "
            f"({t['2']['seconds_full'] / t[f'1 (record every {K}th)']['seconds_full']:.0f}x when recording every "
            f"{K}th step, {c1k:.2f} µs). The bare C rollout recording nothing takes "
            f"{kernel:.2f} µs per step ({harness_ns:.0f} ns in the C harness, without Python): with no Python and no "
            f"recording at all the ratio would be {c2 / kernel:.0f}x. What is left is the step kernel itself "
            f"({ins['step']['cse']:,} CasADi instructions, "
            f"{R['callgrind'].get('instructions_per_step', float('nan')):,.0f} machine instructions per step), "
            "and shrinking it is a derivation matter. It also helps only in part: contender 2's virtual machine "
            "evaluates the same, smaller Function and speeds up with it"
            + (f" (its VM part: {PREV['table_us_per_step']['2 (buffer API)']:.0f} µs per step in the previous run, "
               f"{vm:.0f} µs now)" if PREV else "")
            + f"; only its ~{c2 - vm:.0f} µs of Python call per step is fixed."
            + (f" Previous run: {prev:.1f}x (see *What was done*)." if prev is not None else ""))

    label, v = target(R, "overhead")
    pieces = ""
    if P:
        pieces = (f"first touch of the record's pages inside the C loop {P['first_touch']:.3f} s, the exogenous "
                  f"chunks {P['exo']:.3f} s, the rest of the Python chunk loop {P['chunk_loop_rest']:.3f} s, and "
                  f"after the loop (dataset {P['dataset']:.3f} s, progress bar, final outputs) "
                  f"{P['simulate_minus_c1']:.3f} s, against a bare rollout of {P['bare']:.3f} s")
    if not v["pass"]:
        B = R["suite_B_raw"]
        ratio_b = med(_ratios(B["sim k=1"], B["bare k=1"])) if "sim k=1" in B else None
        touch = [f - b for f, b in zip(A[f"barefresh@{N}"], A[f"bare@{N}"])]
        lines.append(
            f"- **Overhead ({v['measured']:.3f}x, target {v['target']:g}x).** simulate with the progress bar on "
            "against the bare rollout into pre-filled arrays, per round: "
            + ", ".join(f"{x:.3f}" for x in d["overhead_per_round"])
            + ". The extra time: " + pieces + ". "
            + (("(i) The largest piece is not Python: it is "
                "the first touch of the record's pages, which `simulate` pays inside the C loop because the recorder "
                "is `np.empty` (before commit 8ee1a7d, `np.full` paid it outside the loop, in the fill); a bare ")
               if P and P["first_touch"] == max(P[k] for k in ("first_touch", "exo", "chunk_loop_rest",
                                                               "simulate_minus_c1")) else
               "(i) The first touch of the record's pages, which `simulate` pays inside the C loop because the "
               "recorder is `np.empty`, is not the largest piece in this run; a bare ")
            + "rollout into fresh `np.empty` arrays pays it too (per round "
            + ", ".join(f"{x:.3f}" for x in touch) + " s more than into filled ones), and against that bare rollout "
            f"simulate's ratio is {med(d['overhead_vs_fresh_per_round']):.3f}x. (ii) "
            + ("The verdict is within this machine's noise: " if any(
                x <= v["target"] for x in (med(d["overhead_no_progress_per_round"]),
                                           med(d["overhead_vs_fresh_per_round"]),
                                           ratio_b if ratio_b is not None else float("inf")))
               else "Other measures of the same overhead agree: ")
            + "progress off, which does strictly less, measured "
            f"{med(d['overhead_no_progress_per_round']):.3f}x in the same rounds"
            + (f", and the same ratio (progress on, record every step) measured {ratio_b:.3f}x in the "
               f"{R['rounds']} rounds of suite B (*Overhead* below)" if ratio_b is not None else "")
            + f"; the bare rollout itself varied {min(A[f'bare@{N}']):.3f}-{max(A[f'bare@{N}']):.3f} s "
            "over the rounds.")
    label, v = target(R, "memory")
    if not v["pass"]:
        mm = d["memory"]
        lines.append(
            f"- **Memory ({v['measured']:.2f}x, target {v['target']:g}x).** Peak RSS {mm['run_bytes'] / 1e6:.1f} MB "
            f"against a baseline of {mm['baseline_bytes'] / 1e6:.1f} MB and {mm['recorded_bytes'] / 1e6:.1f} MB "
            "recorded; the dataset holds views of the record, so the excess is the Python side's peak (see *Memory*).")
    label, v = target(R, "batch")
    if not v["pass"]:
        ceil = med(d["machine_ceiling_per_round"])
        machine = (f"Two bare C rollouts, which hold no GIL at all, reached only {ceil:.2f}x on this machine "
                   f"during the run (other jobs share its {R['machine']['cores']} cores), so the target could not be "
                   "reached here whatever auvsim does. " if ceil < v["target"] else
                   f"Two bare C rollouts, which hold no GIL, reached {ceil:.2f}x on this machine during the run, so "
                   "the shortfall is auvsim's. ")
        lines.append(
            f"- **Batch ({v['measured']:.2f}x, target {v['target']:g}x).** " + machine +
            "What auvsim holds the GIL for, per run, is the Python around the C loop (the exogenous chunks, the "
            f"chunk loop, the dataset: the overhead above, about {(med(d['overhead_per_round']) - 1) * 100:.0f}% of "
            f"a run). Recording every {K}th step the ratio was {med(d['batch_speedup_sparse_per_round']):.2f}x; "
            f"divided by the machine's ratio in the same round, the every-step batch reached "
            f"{med(d['batch_over_ceiling_per_round']):.2f} of what the machine offered.")
    if not lines:
        lines.append("No target was missed in this run.")
    passed = [name for name, x in tg.items() if x["pass"]]
    if passed:
        def prev(n):
            return f"; previous run {PREV['targets'][n]:.3g}" if PREV and n in PREV["targets"] else ""
        _, overhead = target(R, "overhead")
        lines.append("- Met: " + "; ".join(f"{n} ({tg[n]['measured']:.3g}{prev(n)})" for n in passed) + "."
                     + (f" For the overhead, simulate - bare rollout = {P['simulate'] - P['bare']:.3f} s per run "
                        "(breakdown in *Overhead*)." if overhead["pass"] and P else ""))
    return ["## Why the missed targets are missed", "", *lines, ""]


def section_changes(R):
    """What was done since the previous run, with its numbers next to this run's."""
    pp = R.get("previous_run")
    if not pp:
        return []
    S, t, tg, d = R["settings"], R["table"], R["targets"], R["derived"]
    A = R["suite_A_raw"]
    now, prev = R["casadi_instructions"]["now"], R["casadi_instructions"]["previous"]
    cg = R["callgrind"]
    base = S["harness"]["base"]
    ds_ = R.get("default_scenario")
    shipped = f"`{ds_['name']}`" if ds_ else "default"
    out = [
        "## What was done since the previous run",
        "",
        f"The previous run of this benchmark (commit `{pp['commit'][:7]}`, {pp['date']}, same machine, load average "
        f"{pp['load_average_start'][0]:.1f} -> {pp['load_average_end'][0]:.1f}) missed "
        + ", ".join(f"*{n}* ({pp['targets'][n]:.3g})" for n, x in tg.items()
                    if n in pp["targets"] and _missed(x, pp["targets"][n]))
        + " and located the costs; these runtime changes followed (commits 8ee1a7d and 8468d9c):",
        "",
        f"- **Virtual-velocity limit made structural** (`LawOptions.virtual_velocity_limit`): its AD terms were in "
        f"every variant's step even with the bound at inf. The exact law's step: {prev['step']['cse']:,} -> "
        f"{now['step']['cse']:,} CasADi instructions ({prev['step']['no_cse']:,} -> {now['step']['no_cse']:,} "
        "without CSE), both counted in this run.",
        "- **Fused recorded step** (`step_record`, kind 4 in `auvsim.manifest.KIND_INDEX`): one generated function "
        "computes the step and the outputs at its start, sharing the first RK stage; `_core.rollout` calls it on "
        f"recorded steps. A recorded step: {prev['step']['cse'] + prev['outputs']['cse']:,} (step + outputs, "
        f"previous structure) -> {now['step_record']['cse']:,} CasADi instructions.",
        "- **Recording without copies**: the recorder is `np.empty` (untouched pages cost no memory), "
        "`results.make_dataset` keeps the columns as views of it instead of copying each of the "
        f"{R['layout']['states'] + R['layout']['outputs'] + 3}, and the "
        "reference positions come from the exogenous rows already computed for the chunks instead of a second "
        "evaluation of the jet.",
        f"- **`ShapedStart.jet`** returns the base reference's jet for chunks after the blend (the shipped {shipped} "
        "scenario) instead of evaluating blend terms that are zero there.",
        "",
    ]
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
    h0 = med(A[f"harness[{base}]rec0"]) * 1e9
    h1 = med(A[f"harness[{base}]rec1"]) * 1e9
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
    for tid in CHANGE_ORDER:
        name, x = target(R, tid)
        if name not in pp["targets"]:
            continue
        fmt = CHANGE_FORMATS[tid]
        rows.append((f"target: {name}", fmt.format(pp["targets"][name]), fmt.format(x["measured"])
                     + (" (pass)" if x["pass"] else " (fail)")))
    rows.append(("two bare C rollouts on 2 threads vs 1 (the machine's ceiling)", f"{pp['batch']['machine_ceiling']:.2f}x",
                 f"{med(d['machine_ceiling_per_round']):.2f}x"))
    if R.get("default_table"):
        dt_ = R["default_table"]
        rows += [
            (f"shipped {shipped} scenario: simulate / bare rollout", f"{pp['default_scenario']['overhead']:.3f}x",
             f"{dt_['overhead']:.3f}x"),
            (f"shipped {shipped} scenario: reference jet per run", f"{pp['default_scenario']['exo_seconds']:.3f} s",
             f"{dt_['exo_seconds']:.3f} s"),
        ]
    out += [f"| | previous run (`{pp['commit'][:7]}`) | this run |", "|---|---|---|"]
    out += [f"| {label} | {a} | {b} |" for label, a, b in rows]
    out += [
        "",
        "The two runs are on the same machine but at different times, under different loads from other jobs "
        "(timings move by several per cent from run to run here); instruction counts do not depend on the load. "
        "The C harness section below also times the previous kernels and loop in this run, side by side.",
        "",
    ]
    return out


def section_default_scenario(R):
    """The default built-in scenario as shipped."""
    ds_ = R.get("default_scenario")
    if not ds_:
        return []
    S = R["settings"]
    PREV = R.get("previous_run")
    out = [
        f"## The built-in `{ds_['name']}` scenario as shipped",
        "",
        f"`auvsim.load_scenario()` (the default, `{ds_['name']}`) unchanged: {ds_['description']} "
        f"(variant `{ds_['variant']}`). "
        + (f"It runs all {ds_['steps_done']:,} steps (largest E = {ds_['max_E_m']:.3g} m)." if ds_["completed"]
           else f"It ends early (`{ds_['event']}` after {ds_['steps_done']:,} steps), so it is not timed."),
    ]
    dt_ = R.get("default_table")
    if dt_:
        D = S["default_horizons"]
        blend = ds_["reference"].get("initial_blend_time", 0.0)
        out += [
            " Same method, same rounds (interleaved with the contenders above); contenders 2 and 3 timed on "
            f"{D['c2']:,} and {D['c3']:,} steps and scaled. State after {S['equality_steps']:,} steps against 1: "
            + ", ".join(f"{k} {v:.1g}" for k, v in ds_["equality"].items()) + ".",
            "",
            f"| | contender | wall time, {_steps(S['n_full'])} steps | µs / step | ratio to 1 |",
            "|---|---|---|---|---|",
        ]
        for key, row in dt_.items():
            if isinstance(row, dict):
                out.append(f"| {key} | {row['description']} | {_fmt_s(row['seconds_full'])} | "
                           f"{row['us_per_step']:.3g} | {row['ratio_vs_1_median_of_rounds']:.3g} |")
        out += [
            "",
            f"simulate / bare rollout: **{dt_['overhead']:.3f}** on this scenario. Its kernel is cheaper, so the "
            "same Python around it weighs more, and its reference (the corners"
            + (f" behind a {blend:g} s blend" if blend else "") + f", `{ds_['trajectory']}`) costs "
            f"{dt_['exo_seconds']:.3f} s of jet evaluation per run in NumPy, against {R['exo_seconds']:.3f} s for "
            f"the {R['scenario']['reference']['type']}"
            + (f" (previous run, before `ShapedStart.jet` returned the base jet after the blend: "
               f"{PREV['default_scenario']['exo_seconds']:.3f} s of jet, ratio "
               f"{PREV['default_scenario']['overhead']:.3f})" if PREV else "") + ".",
            "",
            "The targets above are evaluated on the exact law "
            "(the brief's workload); on this lighter kernel contender 1 is "
            f"{dt_['2']['ratio_vs_1_median_of_rounds']:.0f}x faster than 2 and "
            f"{dt_['3']['ratio_vs_1_median_of_rounds']:.1f}x faster than 3.",
        ]
    out.append("")
    return out


def section_accuracy(R):
    """Contender 4: the independent NumPy closed loop at matched accuracy."""
    S, acc, t = R["settings"], R["accuracy"], R["table"]
    SA = S["accuracy"]
    N, h = S["n_full"], R["scenario"]["h"]
    lin = R["linearity_us_per_step"]
    ch = acc["chosen"]
    pr = acc["numpy_rhs_vs_compiled_rhs"]
    tc = acc["numpy_trajectory_check"]
    by = pr.get("max_rel_diff_by_perturbation", {})
    perturbed = " and ".join(f"N(0, {p:g})" for p in SA["rhs_perturbations"] if p)
    per_state = acc["err_rk4_per_state"]
    top = sorted(per_state, key=per_state.get, reverse=True)[:3]
    ref_steps = _count(acc["reference_steps"])
    r = h / SA["intermediate_h"]
    e = SA["tolerance_exponents"]
    _, vs4 = target(R, "vs4")
    wp = pr.get("worst_point")
    return [
        "## Contender 4: an independent NumPy closed loop at matched accuracy",
        "",
        "`benchmarks/numpy_closed_loop.py` writes the plant, the law, the regulator and the estimator again in "
        "Python/NumPy from the formulas. The law's total time derivatives (first order for u_d, alpha_d, beta_d, "
        "v_t, v_p, psi_d, theta_d; second order inside q_d' and r_d') are not hand-expanded -- that is pages of "
        "algebra -- but computed by a small hand-written truncated Taylor arithmetic in time (degree 2, along the "
        "model's flow with tau held), carried for the batch tau = 0, e_u, e_q, e_r, which gives F and G of "
        "tau = F + G tau exactly (the law is affine in tau). It shares no code with CasADi or `derivation/`; "
        "its reference jet is hand-written too.",
        "",
        f"- Right-hand side against auvsim's compiled one at {pr['points']} states (on the trajectory and perturbed "
        f"by {perturbed}): largest relative difference (max |a - b| / max |b|) **{pr['max_rel_diff']:.1e}**"
        + (" (" + ", ".join(f"perturbation {k}: {v:.1e}" for k, v in by.items()) + ")" if by else "") + "."
        + (f" The worst point commands max |tau| = {wp['max_abs_tau']:.3g} with det(I - G) = {wp['det']:.3g} and "
           f"max |x'| = {wp['max_abs_xdot']:.3g}: large terms cancel there, and the two codes round differently."
           if wp else ""),
        f"- Trajectory: solve_ivp (RK45, rtol = atol = {ch['tol']:.3g}) over {tc['T']:g} s against auvsim's RK4 "
        f"every {tc['grid_s']:g} s: largest difference {tc['max_abs_diff_vs_auvsim_rk4']:.1e} (auvsim RK4 vs the "
        f"h = {SA['reference_h']:g} reference: {tc['max_abs_diff_auvsim_rk4_vs_reference']:.1e}; RK45 vs the "
        f"reference {tc['max_abs_diff_vs_reference']:.1e}; the states move by up to "
        f"{tc['max_abs_state_change']:.3g}).",
        f"- Matched accuracy: error = Euclidean norm of the final-state difference ({R['layout']['states']} states, "
        f"mixed units) against RK4 with h = {SA['reference_h']:g} ({ref_steps} steps). RK4 at h = {h:g}: "
        f"**{acc['err_rk4']:.3g}** (largest components " + ", ".join(f"{n} {per_state[n]:.2g}" for n in top)
        + f"); at h = {SA['intermediate_h']:g}: {acc['err_rk4_intermediate_h']:.3g}, only "
        f"{acc['err_rk4'] / acc['err_rk4_intermediate_h']:.1f}x less where a smooth right-hand side would give "
        f"{r:g}^4 = {r ** 4:g}x. So at this level the differences are not RK4's "
        "fourth-order truncation error; this right-hand side is not smooth (max(e, 0) in the shunting regulator "
        "-- the project's RK4-order test uses the linear regulator for that reason -- and |v|, |w|, |q|, |r| in "
        f"the damping, whose AD derivatives contain sign(.)), and rounding accumulates over {ref_steps} steps; "
        "this benchmark does not separate the causes. The tolerance "
        f"is the loosest of err_RK4 x {SA['tolerance_factor']:g}^j (j = {', '.join(str(j) for j in e[:3])}, ...) "
        "whose RK45 error is not larger: "
        + "; ".join(f"tol {c['tol']:.3g} -> error {c['err']:.3g}, {c['nfev']:,} evaluations"
                    for c in acc["calibration"])
        + f". Chosen: **tol = {ch['tol']:.3g}**, error {ch['err']:.3g}, {ch['steps']:,} steps, "
        f"{ch['nfev']:,} right-hand-side evaluations over {_horizon_s(R):g} s.",
        f"- The calibration runs use auvsim's compiled rhs as the solve_ivp callback (same function to "
        f"{pr['max_rel_diff']:.0e}, so the same steps; the NumPy rhs costs "
        f"{lin['c4_us_per_nfev'][str(max(S['c4_seconds']))]:.0f} µs per evaluation). The same solver with the "
        "compiled rhs, timed in the rounds (row '4 (compiled rhs)'), is "
        f"{t['4 (compiled rhs)']['ratio_vs_1_median_of_rounds']:.1f}x contender 1: SciPy's RK45 at this accuracy "
        "alone costs that much, so "
        + (f"the {vs4['target']:g}x target against 4 is met because of the Python right-hand side, not because of "
           "the integrator's work"
           if vs4["pass"] and t["4 (compiled rhs)"]["ratio_vs_1_median_of_rounds"] < vs4["target"]
           else "the integrator's own cost is a large part of contender 4's")
        + ": RK45 needs fewer right-hand-side evaluations than "
        f"RK4 ({ch['nfev']:,} against 4 x {N:,} = {4 * N:,}) and is still that much slower, which is SciPy's "
        "Python per step and the Python callback.",
        "",
    ]


def section_linearity(R):
    S, t = R["settings"], R["table"]
    N = S["n_full"]
    lin = R["linearity_us_per_step"]
    out = ["## Linearity in the horizon", "", "Cost per step (µs, median of rounds) at each timed horizon:", "",
           "| contender | horizons (steps) | µs / step |", "|---|---|---|"]
    for key in S["horizons"]:
        out.append(f"| {CONTENDER_LABELS.get(key, key)} | {', '.join(f'{int(n):,}' for n in lin[key])} | "
                   f"{', '.join(f'{v:.3g}' for v in lin[key].values())} |")
    out.append(f"| 4 (per rhs evaluation) | {', '.join(f'{float(T):g} s' for T in lin['c4_us_per_nfev'])} | "
               f"{', '.join(f'{v:.3g}' for v in lin['c4_us_per_nfev'].values())} |")
    out.append("")
    steps_at = R["accuracy"]["chosen"]["steps_before_t"]
    out.append("RK45 steps taken before time T in the calibration run (contender 4 takes steps at a constant rate): "
               + ", ".join(f"{float(T):g} s: {s:,}" for T, s in steps_at.items()) + ".")
    single = R.get("full_horizon_single", {})
    if single:
        parts = []
        for key, v in single.items():
            scaled = t[key[1]]["seconds_full"]
            extra = f" (+ {v['build_s']:.1f} s to build the mapaccum Function)" if "build_s" in v else ""
            same = ("final state identical to 1's" if v["max_abs_diff_vs_c1"] == 0 else
                    f"final state equal to 1's within {v['max_abs_diff_vs_c1']:.1g}")
            parts.append(f"contender {key[1]}: {v['seconds']:.2f} s measured once vs {scaled:.2f} s scaled{extra}, "
                         + same)
        out += ["", f"Single runs over the full {_steps(N)} steps: " + "; ".join(parts) + "."]
    out.append("")
    builds = {int(n): v for n, v in R["mapaccum_build_s"].items()}
    if "c3" in single:
        builds[N] = single["c3"]["build_s"]
    out += [
        "Building `step.mapaccum(N)` (one-off, not in the times above) takes "
        + ", ".join(f"{builds[n]:.2f} s for N = {n:,}" for n in sorted(builds)) + ".",
        "",
        f"![cost against the horizon]({FIGURES['horizon']})",
        "",
    ]
    return out


def section_overhead(R):
    """Overhead of simulate over the bare C rollout, its pieces, and against the recording interval."""
    S, d = R["settings"], R["derived"]
    N, K, chunk = S["n_full"], S["sparse_every"], S["chunk_steps"]
    A, B = R["suite_A_raw"], R["suite_B_raw"]
    ks = S["record_every"]
    out = [
        "## Overhead of `auvsim.simulate` over the bare C rollout",
        "",
        f"Bare rollout = one `_core.rollout` call over all {_steps(N)} steps with the exogenous rows computed "
        "beforehand and the record arrays allocated and filled beforehand (`np.full`, so no page is first touched "
        f"inside the timed call), recording the same rows. `simulate` adds: chunks of {chunk} steps, their "
        "exogenous rows (`auvsim.core.exogenous.ExoRows`: the cached jet read in place, the shaped start blended), the event and wall-clock checks, the progress bar, the uninitialised recorder "
        "(`np.empty`: its pages are first touched by the C loop), the final outputs, and the xarray dataset (views "
        "of the record, no copies).",
        "",
        f"| | record every step | record every {K}th |",
        "|---|---|---|",
        f"| bare C rollout | {_fmt_s(med(A[f'bare@{N}']))} | {_fmt_s(med(A[f'barek{K}@{N}']))} |",
        f"| simulate, progress off | {_fmt_s(med(A[f'sim@{N}']))} | |",
        f"| simulate, progress on | {_fmt_s(med(A[f'simprogress@{N}']))} | {_fmt_s(med(A[f'simk{K}@{N}']))} |",
        f"| ratio (progress on; the target) | **{med(d['overhead_per_round']):.3f}** | "
        f"{med(d['overhead_sparse_per_round']):.3f} |",
        f"| ratio, progress off | {med(d['overhead_no_progress_per_round']):.3f} | |",
        f"| ratio against a bare rollout into fresh `np.empty` arrays | {med(d['overhead_vs_fresh_per_round']):.3f} | |",
        "",
    ]
    P = R.get("overhead_parts")
    if P:
        out += ["Where the extra time goes (record every step; medians of the pieces timed in the same rounds; "
                "differences of medians, so they add up only roughly):", "",
                "| piece | how measured | s | share of the bare rollout |", "|---|---|---|---|"]
        for key, how, label in (
                ("first_touch", "bare rollout into fresh `np.empty` arrays minus into filled ones",
                 "first touch of the record's pages inside the C loop"),
                ("exo", "`ExoRows.chunk` of every chunk, alone", "the exogenous chunks"),
                ("chunk_loop_rest", "contender 1 minus the fresh bare rollout minus the exogenous chunks",
                 f"the rest of the Python chunk loop ({N // chunk} calls, index and reference rows)"),
                ("simulate_minus_c1", "simulate (progress on) minus contender 1",
                 "dataset, progress bar, final outputs, attributes"),
                ("dataset", "`results.make_dataset` alone", "of which the dataset"),
        ):
            out.append(f"| {label} | {how} | {P[key]:.3f} | {P[key] / P['bare'] * 100:.1f}% |")
        out += [f"| simulate - bare rollout, total | | {P['simulate'] - P['bare']:.3f} | "
                f"{(P['simulate'] / P['bare'] - 1) * 100:.1f}% |", ""]
    out += [
        "",
        "Against the recording interval (suite B, progress on):",
        "",
        "| record_every | " + " | ".join(str(k) for k in ks) + " |",
        "|---|" + "---|" * len(ks),
        "| simulate | " + " | ".join(_fmt_s(med(B[f"sim k={k}"])) for k in ks) + " |",
        "| bare | " + " | ".join(_fmt_s(med(B[f"bare k={k}"])) for k in ks) + " |",
        "| ratio | " + " | ".join(f"{med(_ratios(B[f'sim k={k}'], B[f'bare k={k}'])):.3f}" for k in ks) + " |",
        "",
        f"![cost against the recording interval]({FIGURES['record']})",
        "",
    ]
    return out


def section_memory(R):
    mm = R["derived"]["memory"]
    PREV = R.get("previous_run")
    _, memory = target(R, "memory")
    MB = 1e6
    nvars = R["layout"]["states"] + R["layout"]["outputs"] + 3
    excess = mm["run_bytes"] - mm["baseline_bytes"] - mm["recorded_bytes"]
    return [
        "## Memory",
        "",
        f"Peak RSS (`resource.getrusage(RUSAGE_SELF).ru_maxrss`) of fresh processes, median of {R['rounds']}: "
        "baseline = imports everything a run needs (auvsim, the extension, NumPy, xarray, tqdm), loads the "
        "scenario, evaluates its reference once, does not simulate; run = the same plus `simulate` of the full "
        "scenario (record every step).",
        "",
        "| | MB |",
        "|---|---|",
        f"| baseline | {mm['baseline_bytes'] / MB:.1f} |",
        f"| run | {mm['run_bytes'] / MB:.1f} |",
        f"| recorded arrays (`ds.nbytes`: time + {nvars} variables x {mm['rows']:,} rows) | "
        f"{mm['recorded_bytes'] / MB:.1f} |",
        f"| (the recorder's own arrays: {R['layout']['states']} states + {R['layout']['outputs']} outputs + index "
        f"+ 3 reference columns; the dataset's variables are views of them) | {mm['recorder_bytes'] / MB:.1f} |",
        f"| (run - baseline) / recorded | **{mm['run_over_recorded']:.2f}** (target <= {memory['target']:g}) |",
        "",
        f"The dataset's variables are views of the recorder (no second copy of the record). The peak exceeds "
        f"baseline + recorded by {excess / MB:.1f} MB: what the run allocates besides the record (exogenous rows of "
        "a chunk, temporaries, xarray's time index, allocator slack); this benchmark does not break it down further."
        + (f" Previous run, with per-column copies: {PREV['memory']['run_over_recorded']:.2f}x." if PREV else ""),
        "",
    ]


def section_batch(R):
    S, d = R["settings"], R["derived"]
    C, K = R["batch"]["raw"], S["sparse_every"]
    sizes, (one, two) = S["batch"]["sizes"], S["batch"]["threads"]
    sweep_t = R["batch"]["sweep_t_final"]
    return [
        "## Batches on threads",
        "",
        f"{R['batch']['target_scenarios']} scenarios with different gains k1, k2, disturbances and surge mass "
        f"(`benchmarks/common.py: batch_scenarios`), each the full {_steps(S['n_full'])} steps, "
        "`auvsim.simulate(progress=False)` in a `ThreadPoolExecutor`:",
        "",
        f"| | {one} thread | {two} threads | throughput ratio |",
        "|---|---|---|---|",
        f"| record every step | {_fmt_s(med(C[f'target threads={one}']))} | "
        f"{_fmt_s(med(C[f'target threads={two}']))} | **{med(d['batch_speedup_per_round']):.2f}** |",
        f"| record every {K}th | {_fmt_s(med(C[f'target k={K} threads={one}']))} | "
        f"{_fmt_s(med(C[f'target k={K} threads={two}']))} | {med(d['batch_speedup_sparse_per_round']):.2f} |",
        f"| machine now: 2 bare C rollouts, no Python in the loop | {_fmt_s(med(C[f'bare pair threads={one}']))} | "
        f"{_fmt_s(med(C[f'bare pair threads={two}']))} | {med(d['machine_ceiling_per_round']):.2f} |",
        "",
        "Batch ratio divided by the machine's ratio in the same round (median): "
        f"{med(d['batch_over_ceiling_per_round']):.2f}.",
        "",
        "The last row is the ceiling this shared machine offered during the run: two rollouts that hold no GIL at "
        f"all. Batch sizes {', '.join(str(n) for n in sizes)} ({sweep_t:g} s each, "
        f"{int(round(sweep_t / R['scenario']['h'])):,} steps):",
        "",
        "| batch size | " + " | ".join(str(n) for n in sizes) + " |",
        "|---|" + "---|" * len(sizes),
        *(f"| {th} thread(s) | " + " | ".join(_fmt_s(med(C[f"sweep n={n} threads={th}"])) for n in sizes) + " |"
          for th in (one, two)),
        "| ratio | " + " | ".join(f"{med(_ratios(C[f'sweep n={n} threads={one}'], C[f'sweep n={n} threads={two}'])):.2f}"
                                  for n in sizes) + " |",
        "",
        f"![cost against the batch size]({FIGURES['batch']})",
        "",
    ]


def section_instructions(R):
    """Instructions per RK4 step: CasADi's, the machine's (callgrind), the C harness under compiler flags."""
    S, A = R["settings"], R["suite_A_raw"]
    ins, cg = R["casadi_instructions"], R["callgrind"]
    PREV = R.get("previous_run")
    now, prev = ins["now"], ins["previous"]
    base = S["harness"]["base"]
    eq = R["equality"]["harness_vs_extension"]
    out = [
        "## Instructions per RK4 step",
        "",
        "CasADi instruction counts (`Function.n_instructions()`, built in this run by "
        "`derivation.closed_loop.build_functions` for the benchmark variant; *previous structure* = the same law "
        "with the smooth virtual-velocity limit compiled in, `LawOptions(virtual_velocity_limit=\"smooth\")`, which "
        "every variant had before commit 8ee1a7d; with `virtual_velocity_max = inf`, as here, it computes the same "
        "law):",
        "",
        "| function | now, cse (generated) | now, cse=False | previous structure, cse | previous structure, cse=False |",
        "|---|---|---|---|---|",
    ]
    for kind in now:
        out.append(f"| {kind} | {now[kind]['cse']:,} | {now[kind]['no_cse']:,} | {prev[kind]['cse']:,} | "
                   f"{prev[kind]['no_cse']:,} |")
    out += [
        f"| a recorded step: step + outputs, two calls | {now['step']['cse'] + now['outputs']['cse']:,} | "
        f"{now['step']['no_cse'] + now['outputs']['no_cse']:,} | {prev['step']['cse'] + prev['outputs']['cse']:,} | "
        f"{prev['step']['no_cse'] + prev['outputs']['no_cse']:,} |",
        "",
        "The extension calls `step` on an unrecorded step and `step_record` on a recorded one: recording every step "
        f"costs {now['step_record']['cse'] - now['step']['cse']:,} CasADi instructions more than not recording "
        f"(the outputs alone are {now['outputs']['cse']:,}: `step_record` shares the first RK stage with them).",
        "",
    ]
    if cg.get("available"):
        out.append(
            f"Machine instructions (valgrind --tool=callgrind, a fresh `python -S` process that loads only the "
            f"extension module, {cg['steps']:,} steps minus 0 steps; final state identical to the in-process "
            f"rollout: {cg['final_state_equal_to_in_process']}): **{cg['instructions_per_step']:,.0f} per step** "
            f"(step kernel and the event checks), **{cg['instructions_per_step_recording']:,.0f} per step** when "
            f"the {R['layout']['outputs']} outputs are also recorded at every step (`step_record`)"
            + (f"; previous run: {PREV['callgrind']['instructions_per_step']:,.0f} and "
               f"{PREV['callgrind']['instructions_per_step_recording']:,.0f}" if PREV else "")
            + f". That is {cg['instructions_per_step'] / now['step']['cse']:.1f} machine instructions per CasADi "
            "instruction (the step kernel's C has " + ", ".join(f"{v} {k}" for k, v in R["kernel_ops"].items())
            + " per step; the calls to the C library and the divisions are the expensive ones).")
    out.append("")

    def same(key):
        e = eq.get(key)
        if e is None:
            return "not checked"
        return "bitwise" if e["bitwise_equal"] else f"differs by {e['max_abs_diff']:.1g}"

    out += [
        "Compiler flags (stand-alone C harness `benchmarks/kernel_loop.c`: the loop of `rollout_loop` in C, no "
        f"Python, {R['equality']['harness_steps']:,} steps, the variant's kernels generated alone by the same CasADi; "
        "ns per step, median of rounds; the final state is compared with the extension's):",
        "",
        "| flags | step only | recorded step (`step_record`) | same final state as the extension |",
        "|---|---|---|---|",
    ]
    for label in S["harness"]["flag_sets"]:
        a = med(A[f"harness[{label}]rec0"]) * 1e9  # the harness reports seconds per step
        b = med(A[f"harness[{label}]rec1"]) * 1e9
        out.append(f"| `{label}` | {a:.0f} | {b:.0f} | {same(f'{label} v0 mode0')} (step only), "
                   f"{same(f'{label} v0 mode1')} (recording) |")
    out.append("")
    r0, r1 = A[f"harness[{base}]rec0"], A[f"harness[{base}]rec1"]
    out += [
        "The extension is built with `-O2`; the other rows are measurements, not applied (`-march=native` would "
        "not be portable). With `-O2` a recorded step costs about what an unrecorded one does (per round, step only "
        f"{min(r0) * 1e9:.0f}-{max(r0) * 1e9:.0f} ns, recorded {min(r1) * 1e9:.0f}-{max(r1) * 1e9:.0f} ns): "
        "`step_record` adds "
        f"{now['step_record']['cse'] - now['step']['cse']:,} CasADi instructions"
        + (f" ({cg['instructions_per_step_recording'] - cg['instructions_per_step']:,.0f} machine instructions, "
           f"+{cg['instructions_per_step_recording'] / cg['instructions_per_step'] - 1:.0%}, by callgrind)"
           if cg.get("available") else "")
        + ", less than the rounds resolve.",
        "",
    ]
    key = lambda v, mode: f"harness[{base}]v{v}rec{mode}"  # noqa: E731
    if key(1, 2) in A:
        ns = lambda k: med(A[k]) * 1e9  # noqa: E731
        out += [
            "The previous runtime's kernels and loop in the same harness (`-O2`, same rounds), to separate the two "
            "kernel changes from the machine's load:",
            "",
            "| kernels | loop on a recorded step | step only, ns | recorded step, ns | same final state |",
            "|---|---|---|---|---|",
            f"| previous structure (smooth limit compiled in) | `outputs`, then `step` (the loop before 8ee1a7d) | "
            f"{ns(key(1, 0)):.0f} | {ns(key(1, 2)):.0f} | {same(f'{base} v1 mode0')}, {same(f'{base} v1 mode2')} |",
            f"| now (no limit) | `outputs`, then `step` | {ns(f'harness[{base}]rec0'):.0f} | {ns(key(0, 2)):.0f} | "
            f"{same(f'{base} v0 mode2')} |",
            f"| now (no limit) | `step_record` (the loop now) | {ns(f'harness[{base}]rec0'):.0f} | "
            f"{ns(f'harness[{base}]rec1'):.0f} | {same(f'{base} v0 mode1')} |",
            "",
        ]
    return out


def section_running(R):
    return [
        "## Running",
        "",
        "    python benchmarks/run.py                # all suites: writes performance.json, then this file and the "
        "figures from it",
        f"    python benchmarks/run.py --full         # also contenders 2 and 5 once over all {_steps(R['settings']['n_full'])} steps",
        "    python benchmarks/run.py --report-only  # this file and the figures again, from performance.json alone",
        "",
        "Files (`benchmarks/`): `run.py` (runs the suites, writes performance.json), `settings.py` (horizons, "
        "targets, flags: copied into the JSON), `common.py` (the scenario), `contenders.py`, `suite_*.py` (one "
        "module per suite), `summary.py` (the derived numbers), `report.py` (this document, from the JSON alone), "
        "`numpy_closed_loop.py` (contender 4), `native.py` and `kernel_loop.c` (C harness), `callgrind_child.py`, "
        "`memory_child.py`, `previous_run.json` (the numbers of the previous run, for *What changed*).",
        "",
    ]
