"""A derivative-free tuning of every family on the REMUS 100 with its fins (docs/baselines.md §7.4).

    python examples/remus100_scan.py paper            # about 6 minutes on one core
    python examples/remus100_scan.py los_pid          # ... ilos_pid, alos_smc, pvs_autopilots

For the paper's law `auvsim tune remus100_fins_rounded --params k1,k2,k3,k4,k5 ...` (the command,
objective and training conditions of the baselines' tunings) found no descent: L-BFGS-B's line search
failed in its first iteration (20 evaluations), the objective of this law on this plant being jagged
at relative steps of 1e-5 (docs/baselines.md §7.4). So that every family has the same two tuning efforts, this
script runs a coordinate search for each, on the same objective, the same 6 training conditions, the
parameters of its `auvsim tune` and the same bounds (1/4 to 4 times the start): each parameter in turn
is scaled by 0.5, 0.7, 1.4 and 2 (clipped to its bounds), the best point of a pass is kept, and passes
repeat until one improves nothing or 40 evaluations are spent (L-BFGS-B spent 20 to 94). It writes
``docs/baselines/scanned_remus100_<family>/`` (``scan.json``: every evaluation; ``scanned.toml``: the
scenario at the best parameters). Each family flies question 4 at the better of its two tunings
(examples/campaigns/baselines_remus100_tuned_<family>.toml).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import tomli_w

import auvsim
from auvsim import checks, files, formatting, scenario
from auvsim.tune import objectives, optimize, sensitivity

REPO = Path(__file__).resolve().parent.parent
OBJECTIVE = "corner_pnorm=1,input_energy=1,beyond_limits=0.01"  # docs/baselines.md §7.2 and §7.4
CONDITIONS = REPO / "examples" / "campaigns" / "remus100_tuning_conditions.toml"
#: The scenario and the parameters of each family's `auvsim tune` on the REMUS (docs/baselines.md §7.4).
FAMILIES = {
    "paper": ("remus100_fins_rounded", ("k1", "k2", "k3", "k4", "k5")),
    "los_pid": ("remus100_fins_los_pid", ("los_delta_h", "los_delta_v", "speed_k", "pid_kp_psi", "pid_kd_psi")),
    "ilos_pid": ("remus100_fins_ilos_pid", ("los_delta_h", "ilos_kappa_h", "speed_k", "pid_kp_psi", "pid_kd_psi")),
    "alos_smc": ("remus100_fins_alos_smc", ("los_delta_h", "alos_gamma_h", "speed_k", "smc_lambda_psi",
                                            "ref_omega_psi")),
    "pvs_autopilots": ("remus100_fins_pvs_autopilots", ("los_delta_h", "pvs_ref_omega", "pvs_lambda", "pvs_kd",
                                                        "pvs_kp_z")),
}
FACTORS = (0.5, 0.7, 1.4, 2.0)
BUDGET = 40


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("family", choices=sorted(FAMILIES))
    parser.add_argument("--out", help="default: docs/baselines/scanned_remus100_<family>")
    args = parser.parse_args(argv)
    out = files.check_folder(args.out or REPO / "docs" / "baselines" / f"scanned_remus100_{args.family}")
    name, gains = FAMILIES[args.family]
    sc = auvsim.load_scenario(name)
    objective = objectives.parse(OBJECTIVE)
    training = optimize.conditions(sc, CONDITIONS, samples=6)
    layout = sc.layouts.param
    start = np.array([sc.param_vector()[layout.index(g)] for g in gains])
    low, high = start / 4, start * 4
    log = []

    def value(k):
        runs = [objectives.value_and_gradient(
            objective, c, gains[:1], p=sensitivity.apply_parameters(c.param_vector(), gains, k, layout))
            for c in training]
        entry = {"k": [float(v) for v in k], "objective": float(np.mean([r.value for r in runs])),
                 "completed": sum(r.completed for r in runs)}
        log.append(entry)
        print(f"{len(log):3d}  k = {np.round(k, 4).tolist()}  objective {entry['objective']:.6g}", flush=True)
        return entry["objective"]

    started = time.perf_counter()
    best_k, best = start.copy(), value(start)
    improved = True
    while improved and len(log) < BUDGET:
        improved, pass_k, pass_best = False, best_k, best
        for i in range(len(gains)):
            for factor in FACTORS:
                if len(log) >= BUDGET:
                    break
                k = best_k.copy()
                k[i] = np.clip(best_k[i] * factor, low[i], high[i])
                if k[i] == best_k[i]:
                    continue
                J = value(k)
                if J < pass_best:
                    pass_k, pass_best = k, J
        if pass_best < best:
            best_k, best, improved = pass_k, pass_best, True
    scan = {"scenario": sc.name, "objective": OBJECTIVE, "conditions": str(CONDITIONS.relative_to(REPO)),
            "samples": len(training), "params": list(gains), "factors": list(FACTORS), "budget": BUDGET,
            "start": start.tolist(), "bounds": [low.tolist(), high.tolist()], "best": best_k.tolist(),
            "best_objective": best, "start_objective": log[0]["objective"], "evaluations": log,
            "wall_s": time.perf_counter() - started}
    files.write_text_atomic(out / "scan.json", json.dumps(scan, indent=1) + "\n")
    table = scenario.merged(sc.raw, optimize.scenario_changes(gains, best_k, sc), checks.Where(sc.source, ""))
    table["scenario"] = {**table.get("scenario", {}), "name": f"{name}_scanned",
                         "description": f"{name} with {', '.join(gains)} from the coordinate search of "
                                        f"examples/remus100_scan.py for {OBJECTIVE} (docs/baselines.md §7.4)"}
    table["scenario"].pop("base", None)
    files.write_text_atomic(out / "scanned.toml", tomli_w.dumps(formatting.toml_ready(table)))
    print(f"best k = {best_k.tolist()}: objective {log[0]['objective']:.6g} -> {best:.6g} in {len(log)} evaluations; "
          f"wrote {out}")


if __name__ == "__main__":
    main()
