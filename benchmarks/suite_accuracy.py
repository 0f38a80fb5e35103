"""Contender 4 at matched accuracy: final-state errors against a fine RK4 reference, the NumPy
right-hand side against the compiled one, and the RK45 tolerance that matches auvsim's RK4."""

from __future__ import annotations

import time

import common
import numpy as np
import numpy_closed_loop
import settings
from contenders import NX, c4_numpy, compiled_rhs_callback
from scipy.integrate import solve_ivp

import auvsim
from auvsim import manifest

perf = time.perf_counter


def states(ds):
    return np.column_stack([ds[n].values for n in manifest.STATE_NAMES])


def run(ctx):
    """The accuracy record for performance.json; sets ``ctx.numpy_tol`` (the chosen tolerance)."""
    sc, S = ctx.sc, settings.ACCURACY
    t_end = sc.integrator.t_final
    common.log(f"accuracy: RK4 reference at h = {S['reference_h']:g}")
    t0 = perf()
    ref = auvsim.simulate(sc.updated({"integrator": {"h": S["reference_h"]}}),
                          record_every=S["reference_record_every"], progress=False)
    ref_s = perf() - t0
    X_ref = states(ref)
    t_ref = ref["time"].values
    x_ref = X_ref[-1]
    d1 = auvsim.simulate(sc, record_every=S["record_every"], progress=False)
    X1 = states(d1)
    d2 = auvsim.simulate(sc.updated({"integrator": {"h": S["intermediate_h"]}}),
                         record_every=S["intermediate_record_every"], progress=False)
    err_rk4 = float(np.linalg.norm(X1[-1] - x_ref))
    err_rk4_intermediate = float(np.linalg.norm(states(d2)[-1] - x_ref))
    acc = {"reference_seconds": ref_s,
           "reference_steps": int(round((t_end - sc.integrator.t_start) / S["reference_h"])),
           "err_rk4": err_rk4, "err_rk4_intermediate_h": err_rk4_intermediate,
           "err_rk4_per_state": dict(zip(manifest.STATE_NAMES, np.abs(X1[-1] - x_ref).tolist())),
           "norm": f"Euclidean norm of the final-state difference over the {NX} states (mixed units)"}
    acc["numpy_rhs_vs_compiled_rhs"] = rhs_comparison(ctx, d1, X1)
    acc["calibration"], acc["chosen"] = calibrate(ctx, err_rk4, x_ref, t_end)
    ctx.numpy_tol = acc["chosen"]["tol"]
    acc["numpy_trajectory_check"] = trajectory_check(ctx, d1, X1, t_ref, X_ref)
    return acc


def rhs_comparison(ctx, d1, X1):
    """The NumPy right-hand side against auvsim's compiled one, on the trajectory and perturbed."""
    S = settings.ACCURACY
    f = numpy_closed_loop.from_scenario(ctx.sc, manifest.STATE_NAMES)
    cb = compiled_rhs_callback(ctx)
    rng = np.random.default_rng(1)
    worst = {scale: 0.0 for scale in S["rhs_perturbations"]}
    n_points, worst_point = 0, None
    for i in range(0, len(X1), S["rhs_points_every"]):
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
    common.log(f"  NumPy rhs vs compiled rhs at {n_points} states: max relative difference {max(worst.values()):.2e}")
    return {"points": n_points, "max_rel_diff": max(worst.values()),
            "max_rel_diff_by_perturbation": {str(k): v for k, v in worst.items()}, "worst_point": worst_point}


def calibrate(ctx, err_rk4, x_ref, t_end):
    """The RK45 tolerance (rtol = atol) over the full horizon, with the compiled rhs as callback
    (the same function to rounding, so the same steps, 30x cheaper than NumPy): the loosest of
    err_RK4 x factor^j whose error is not larger. Returns (all tried, the chosen)."""
    S = settings.ACCURACY
    cb = compiled_rhs_callback(ctx)
    cal = []
    for j in S["tolerance_exponents"]:
        tol = float(f"{err_rk4 * S['tolerance_factor'] ** j:.3g}")
        t0 = perf()
        sol = solve_ivp(cb, (0.0, t_end), ctx.x0, method="RK45", rtol=tol, atol=tol)
        err = float(np.linalg.norm(sol.y[:, -1] - x_ref))
        steps_at = {str(T): int(np.searchsorted(sol.t, T)) for T in (*settings.C4_SECONDS, *S["steps_before_t"])}
        cal.append({"tol": tol, "err": err, "nfev": int(sol.nfev), "steps": int(sol.t.size - 1),
                    "seconds": perf() - t0, "steps_before_t": steps_at})
        common.log(f"  RK45 tol {tol:.3g}: error {err:.3g} (RK4: {err_rk4:.3g}), nfev {sol.nfev}")
        if err <= err_rk4:
            return cal, cal[-1]
    raise RuntimeError("no tolerance matched the RK4 accuracy")


def trajectory_check(ctx, d1, X1, t_ref, X_ref):
    """The NumPy contender computes the same trajectory: states on a grid over the first seconds."""
    S = settings.ACCURACY
    T_check = S["check_seconds"]
    grid = np.arange(0.0, T_check + S["check_grid_s"] / 2, S["check_grid_s"])
    _, _, info = c4_numpy(ctx, T_check, t_eval=grid)
    Y = info["sol"].y.T
    i1 = np.searchsorted(d1["time"].values, grid)
    i_ref = np.searchsorted(t_ref, grid)
    out = {
        "T": T_check, "grid_s": S["check_grid_s"], "nfev": info["nfev"],
        "max_abs_diff_vs_auvsim_rk4": float(np.max(np.abs(Y - X1[i1]))),
        "max_abs_diff_vs_reference": float(np.max(np.abs(Y - X_ref[i_ref]))),
        "max_abs_diff_auvsim_rk4_vs_reference": float(np.max(np.abs(X1[i1] - X_ref[i_ref]))),
        "max_abs_state_change": float(np.max(np.abs(Y - Y[0]))),
    }
    common.log("  NumPy RK45 vs auvsim:", out)
    return out
