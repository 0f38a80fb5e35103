"""The summary numbers of a run, computed from its record alone (the raw per-round numbers and
``R["settings"]``): the contender table, linearity, the overhead's pieces, the targets."""

from __future__ import annotations

from common import median as med


def summarize(R):
    """Add the derived numbers to ``R`` (in place)."""
    S = R["settings"]
    N, K = S["n_full"], S["sparse_every"]
    A = R["suite_A_raw"]
    H = S["horizons"]
    per_round = lambda key, scale=1.0: [v * scale for v in A[key]]  # noqa: E731
    scaled = lambda key: (per_round(f"{key}@{max(H[key])}", N / max(H[key])), max(H[key]))  # noqa: E731
    c1 = per_round(f"c1@{N}")
    nfev_full = R["accuracy"]["chosen"]["nfev"]
    T4, T4cb = max(S["c4_seconds"]), S["c4cb_seconds"]
    contenders = {
        "1": ("auvsim compiled rollout, as simulate calls it (record every step)", c1, N),
        f"1 (record every {K}th)": (f"auvsim compiled rollout, record every {K}th step", per_round(f"c1k{K}@{N}"), N),
        "1 simulate": ("auvsim.simulate, progress off (record every step)", per_round(f"sim@{N}"), N),
        "1 simulate, progress on": ("auvsim.simulate, progress bar on", per_round(f"simprogress@{N}"), N),
        "bare C rollout": ("one _core.rollout call over all steps (record every step)", per_round(f"bare@{N}"), N),
        "2": ("CasADi step Function per step from Python (DM state, constants converted once)", *scaled("c2")),
        "2 (naive)": ("CasADi step per step, NumPy in/out (as auvsim.core.backend.CasadiBackend)", *scaled("c2naive")),
        "3": ("step.mapaccum(N), one in-process evaluation", *scaled("c3")),
        "4": ("NumPy rhs + scipy solve_ivp RK45, matched accuracy",
              [run["seconds"] / run["nfev"] * nfev_full for run in R["c4_runs"][f"c4@{T4}"]], T4),
        "4 (compiled rhs)": ("SciPy RK45, same tolerance, auvsim's compiled rhs as callback",
                             [run["seconds"] / run["nfev"] * nfev_full for run in R["c4_runs"][f"c4cb@{T4cb}"]], T4cb),
        "5": ("casadi.external of the compiled library, per step from Python", *scaled("c5")),
        "2 (buffer API)": ("CasADi step per step through Function.buffer() (bound NumPy arrays)", *scaled("c2buf")),
        "5 (buffer API)": ("casadi.external per step through Function.buffer()", *scaled("c5buf")),
    }
    table = {}
    for key, (desc, vals, measured_on) in contenders.items():
        ratios = [v / c for v, c in zip(vals, c1)]
        table[key] = {"description": desc, "seconds_full": med(vals), "min": min(vals), "max": max(vals),
                      "us_per_step": med(vals) / N * 1e6, "measured_on": measured_on,
                      "measured_in": "seconds" if key.startswith("4") else "steps",
                      "ratio_vs_1_median_of_rounds": med(ratios),
                      "ratio_vs_1_of_medians": med(vals) / med(c1), "runs": len(vals)}
    R["table"] = table

    # linearity: cost per step at each horizon
    lin = {key: {str(n): med(A[f"{key}@{n}"]) / n * 1e6 for n in points} for key, points in H.items()}
    lin["c4_us_per_nfev"] = {str(T): med([r["seconds"] / r["nfev"] for r in R["c4_runs"][f"c4@{T}"]]) * 1e6
                             for T in S["c4_seconds"]}
    lin["c4_nfev"] = {str(T): med([r["nfev"] for r in R["c4_runs"][f"c4@{T}"]]) for T in S["c4_seconds"]}
    R["linearity_us_per_step"] = lin

    if f"d:c1@{N}" in A:
        D = S["default_horizons"]
        d1 = per_round(f"d:c1@{N}")
        rows = {
            "1": ("compiled rollout as simulate calls it (record every step)", d1),
            "1 simulate, progress on": ("auvsim.simulate", per_round(f"d:simprogress@{N}")),
            "bare C rollout": ("one _core.rollout call", per_round(f"d:bare@{N}")),
            "2": ("CasADi step per step (tuned)", per_round(f"d:c2@{D['c2']}", N / D["c2"])),
            "3": ("step.mapaccum(N)", per_round(f"d:c3@{D['c3']}", N / D["c3"])),
        }
        R["default_table"] = {
            key: {"description": desc, "seconds_full": med(vals), "us_per_step": med(vals) / N * 1e6,
                  "ratio_vs_1_median_of_rounds": med([v / c for v, c in zip(vals, d1)])}
            for key, (desc, vals) in rows.items()}
        R["default_table"]["overhead"] = med([s / b for s, b in zip(rows["1 simulate, progress on"][1],
                                                                    rows["bare C rollout"][1])])
        R["default_table"]["exo_seconds"] = med(per_round(f"d:exo@{N}"))
    R["exo_seconds"] = med(per_round(f"exo@{N}"))
    # where simulate's extra time goes (record every step; medians of pieces timed in the same rounds)
    P = {"bare": med(per_round(f"bare@{N}")), "bare_fresh": med(per_round(f"barefresh@{N}")), "c1": med(c1),
         "simulate": med(per_round(f"simprogress@{N}")), "simulate_no_progress": med(per_round(f"sim@{N}")),
         "exo": R["exo_seconds"], "dataset": med(per_round(f"dataset@{N}"))}
    P["first_touch"] = P["bare_fresh"] - P["bare"]  # page faults of the fresh record inside the C loop
    P["c1_minus_bare_fresh"] = P["c1"] - P["bare_fresh"]  # jet of every chunk + Python chunk loop
    P["chunk_loop_rest"] = P["c1_minus_bare_fresh"] - P["exo"]
    P["simulate_minus_c1"] = P["simulate"] - P["c1"]  # dataset, progress bar, final outputs, attributes
    R["overhead_parts"] = P

    sim_p = per_round(f"simprogress@{N}")
    bare = per_round(f"bare@{N}")
    overhead = [s / b for s, b in zip(sim_p, bare)]
    mem = R["memory"]["raw"]
    base = med([m["maxrss_bytes"] for m in mem["baseline"]])
    run = med([m["maxrss_bytes"] for m in mem["run"]])
    recorded = mem["run"][0]["recorded_bytes"]
    layout = R["layout"]
    C = R["batch"]["raw"]
    one, two = S["batch"]["threads"]
    ratio = lambda a, b: [x / y for x, y in zip(C[a], C[b])]  # noqa: E731
    speedup = ratio(f"target threads={one}", f"target threads={two}")
    ceiling = ratio(f"bare pair threads={one}", f"bare pair threads={two}")
    R["derived"] = {
        "overhead_per_round": overhead,
        "overhead_no_progress_per_round": [s / b for s, b in zip(per_round(f"sim@{N}"), bare)],
        "overhead_vs_fresh_per_round": [s / b for s, b in zip(sim_p, per_round(f"barefresh@{N}"))],
        "overhead_sparse_per_round": [s / b for s, b in zip(per_round(f"simk{K}@{N}"), per_round(f"barek{K}@{N}"))],
        "memory": {"baseline_bytes": base, "run_bytes": run,
                   "recorded_bytes": recorded, "rows": mem["run"][0]["rows"],
                   # the recorder: x, y, index, reference, for every step and the final state
                   "recorder_bytes": (layout["states"] + layout["outputs"] + 1 + 3) * (N + 2) * 8,
                   "run_over_recorded": (run - base) / recorded},
        "batch_speedup_per_round": speedup,
        "batch_speedup_sparse_per_round": ratio(f"target k={K} threads={one}", f"target k={K} threads={two}"),
        "machine_ceiling_per_round": ceiling,
        "batch_over_ceiling_per_round": [a / c for a, c in zip(speedup, ceiling)],
    }

    measured = {"vs2": table["2"]["ratio_vs_1_median_of_rounds"], "vs4": table["4"]["ratio_vs_1_median_of_rounds"],
                "vs3": table["3"]["ratio_vs_1_median_of_rounds"], "overhead": med(overhead),
                "memory": (run - base) / recorded, "batch": med(speedup)}
    R["targets"] = {}
    for t in S["targets"]:
        v = measured[t["id"]]
        R["targets"][t["label"]] = {"id": t["id"], "measured": v, "target": t["target"], "at_most": t["at_most"],
                                    "pass": bool(v <= t["target"]) if t["at_most"] else bool(v >= t["target"])}
