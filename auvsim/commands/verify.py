"""``auvsim verify``: run every check of the mathematics and write docs/errata.md.

Three groups of checks, all computed, none hard-coded:

1. the errata checks of ``derivation.symbolic`` (each printed equation
   against the SymPy derivation; verdict correct / misprint / substantive
   error);
2. the CasADi functions the simulation uses against the SymPy expressions
   at random points (``derivation.crosscheck``, relative 1e-10), for every
   generated variant (``derivation.layout.GENERATED_VARIANTS``) and the
   option combinations of ``crosscheck.EXTRA_OPTIONS``: every recorded
   output, the full G and the right-hand side over all states;
3. along simulated trajectories (RK4, h = 0.002 s): the finite-difference
   rate of V5 against the derived V5-dot, the error variables against the
   derived Eq. (35), and u_d, alpha_d, beta_d, q_d, r_d against their exact
   derivatives.

The report carries no timings, so that running it twice leaves the file
unchanged.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from .. import files
from ..formatting import markdown_cell

#: Relative tolerance of the CasADi-SymPy comparison (issue 3).
CROSSCHECK_RTOL = 1e-10
#: Tolerance of the finite-difference checks along trajectories, relative to
#: the largest magnitude of the derived rate over the run.
TRAJECTORY_RTOL = 1e-5

#: The trajectory of group 3: paper disturbance, estimates starting at zero
#: (so the model-mismatch terms are active), a start just off the spiral.
TRAJECTORY_CHANGES = {
    "initial": {"position": [0.0, 100.0, 0.3], "velocity": [1.0, 0.0, 0.0, 0.0, 0.0],
                "attitude_deg": [-3.0, 0.0]},
    "integrator": {"h": 0.002, "t_final": 20.0},
}
#: The same start with the controller's model made exact (estimates at the
#: true disturbance, frozen by a huge c): then q_d', r_d' along the model are
#: the derivatives along the plant too.
EXACT_MODEL_CHANGES = {
    "initial": {**TRAJECTORY_CHANGES["initial"], "estimates": [0.5, 0.1, 0.1]},
    "controller": {"c": [1e12, 1e12, 1e12]},
    "integrator": TRAJECTORY_CHANGES["integrator"],
}
VIRTUAL_CONTROLS = ("u_d", "alpha_d", "beta_d", "q_d", "r_d")


@dataclass
class CheckResult:
    """One check: its group, name, verdict, one-line summary and details.

    ``seconds`` is the wall time of the check; it is not written to the
    report (which carries no timings).
    """

    group: str
    name: str
    passed: bool
    summary: str
    details: dict = field(default_factory=dict)
    seconds: float = 0.0


def _fd(values, h):
    """Fourth-order central difference; the first and last two samples are dropped."""
    return (values[:-4] - 8 * values[1:-3] + 8 * values[3:-1] - values[4:]) / (12 * h)


def smooth_mask(ds, names=("u", "v", "w", "q", "r", "e_u", "e_q", "e_r")):
    """Samples (interior, as :func:`_fd` returns them) away from the kinks.

    |v| v in the damping and max(e, 0) in Eq. (28) make second derivatives
    jump where a velocity or a regulated error changes sign; a
    finite-difference stencil is only accurate away from those instants.
    """
    n = ds.sizes["time"]
    smooth = np.ones(n, dtype=bool)
    for name in names:
        for i in np.flatnonzero(np.diff(np.sign(ds[name].values)) != 0):
            smooth[max(0, i - 3):i + 5] = False
    return smooth[2:-2]


def fd_mismatch(values, rate, h, smooth):
    """max |FD(values) - rate| over the smooth samples, relative to max |rate|."""
    fd = _fd(values, h)
    exact = rate[2:-2]
    scale = max(float(np.max(np.abs(exact))), 1e-6)
    return float(np.max(np.abs(fd - exact)[smooth]) / scale)


def simulate_trajectory(changes):
    from ..core.simulation import simulate  # noqa: PLC0415
    from ..scenario import load_scenario  # noqa: PLC0415

    sc = load_scenario("paper_exact").updated(changes)
    ds = simulate(sc, progress=False)
    if not ds.attrs["completed"]:
        raise RuntimeError(f"verification trajectory ended early: {ds.attrs['event_message']}")
    return sc, ds


def derivative_errors(ds):
    """FD against AD derivative of each virtual control along a result."""
    h = float(ds.attrs["h"])
    smooth = smooth_mask(ds)
    return {n: fd_mismatch(ds[n].values, ds[f"{n}_dot"].values, h, smooth) for n in VIRTUAL_CONTROLS}


def trajectory_point(ds, scenario):
    """Every symbol of ``derivation.symbolic`` along a result, for numeric evaluation."""
    from derivation import layout  # noqa: PLC0415

    t = ds["time"].values
    point = {name: ds[name].values for name in layout.STATE_NAMES}
    exo = scenario.exo(t)
    point.update({name: exo[:, i] for i, name in enumerate(layout.EXO_NAMES)})
    # the scenario's own parameter vector; the paper's derivation has one
    # vehicle (m11 ..): the plant's, which is also ``plant_m11 ..``
    for name, value in zip(layout.PARAM_NAMES, scenario.param_vector()):
        if name.startswith("plant_"):
            point[name[len("plant_"):]] = value
            point[name] = value
        elif not name.startswith("model_"):
            point[name] = value
    point.update({f"tau_{a}": ds[f"tau_{a}"].values for a in "uqr"})
    return point


#: The checks :func:`trajectory_checks` gives (the progress bar's total is known before they run).
TRAJECTORY_CHECKS = 3
#: Checks of the navigation filter's model (:func:`navigation_checks`).
NAVIGATION_CHECKS = 1


def trajectory_checks():
    """Group 3 on simulated trajectories; returns a list of CheckResult."""
    from derivation import symbolic as sym  # noqa: PLC0415
    from derivation.symbolic import numeric  # noqa: PLC0415

    sc, ds = simulate_trajectory(TRAJECTORY_CHANGES)
    h = float(ds.attrs["h"])
    smooth = smooth_mask(ds)
    point = trajectory_point(ds, sc)
    results = []

    t0 = time.perf_counter()
    lyap = sym.lyapunov("corrected")
    v5_dot = numeric.evaluate(lyap["expected"]["V5dot"] + lyap["mismatch"][5], point)
    # the SymPy V5 itself against the recorded (CasADi) V5
    v5_sym = numeric.evaluate(lyap["V"][5], point)
    err = fd_mismatch(ds["V5"].values, v5_dot, h, smooth)
    same = numeric.max_rel_error(v5_sym, ds["V5"].values)
    mismatch_part = numeric.evaluate(lyap["mismatch"][5], point)
    results.append(CheckResult(
        "trajectory", "V5-dot along the trajectory", err < TRAJECTORY_RTOL and same < 1e-10,
        f"FD rate of V5 vs derived V5-dot (Eq. 42 corrected + model-mismatch terms): {err:.2e} "
        f"(tolerance {TRAJECTORY_RTOL:g}); SymPy V5 vs recorded V5: {same:.1e}",
        {"fd_relative_error": err, "v5_sympy_vs_casadi": same,
         "max_abs_v5_dot": float(np.max(np.abs(v5_dot))),
         "max_abs_mismatch_terms": float(np.max(np.abs(mismatch_part))),
         "max_v5_dot_positive": float(np.max(v5_dot))},
        time.perf_counter() - t0))

    t0 = time.perf_counter()
    dyn = sym.error_dynamics("corrected", "bio", raw=False)
    derived = numeric.evaluate(dyn["derived"], point)[:, 0, :]
    names = ("e_x", "e_y", "e_z", "e_alpha", "e_beta", "e_u", "e_q", "e_r")
    errs = {n: fd_mismatch(ds[n].values, derived[i], h, smooth) for i, n in enumerate(names)}
    worst = max(errs.values())
    results.append(CheckResult(
        "trajectory", "Eq. (35) along the trajectory", worst < TRAJECTORY_RTOL,
        f"FD rates of the 8 error variables vs derived Eq. (35) (+ mismatch terms): worst {worst:.2e}",
        errs, time.perf_counter() - t0))

    t0 = time.perf_counter()
    errs = derivative_errors(ds)
    _, ds_exact = simulate_trajectory(EXACT_MODEL_CHANGES)
    exact = derivative_errors(ds_exact)
    along_plant = max(errs[n] for n in ("u_d", "alpha_d", "beta_d"))
    worst_exact = max(exact.values())
    results.append(CheckResult(
        "trajectory", "virtual-control derivatives along trajectories",
        along_plant < TRAJECTORY_RTOL and worst_exact < TRAJECTORY_RTOL,
        f"FD vs AD: u_d, alpha_d, beta_d {along_plant:.1e}; with the controller's model exact all five "
        f"{worst_exact:.1e}; with estimates away from the disturbance q_d {errs['q_d']:.1e}, r_d "
        f"{errs['r_d']:.1e} (q_d', r_d' are along the controller's model, docs/law.md §5: model mismatch)",
        {**{f"{n} (estimates from 0)": f"{v:.2e}" for n, v in errs.items()},
         **{f"{n} (exact model)": f"{v:.2e}" for n, v in exact.items()}},
        time.perf_counter() - t0))
    return results


def crosscheck_variants():
    """The variants group 2 checks: every generated one, then the extra option combinations."""
    from derivation import crosscheck, layout  # noqa: PLC0415

    return tuple(layout.GENERATED_VARIANTS) + tuple(crosscheck.EXTRA_OPTIONS)


def crosscheck_results(n=200):
    from derivation import crosscheck, layout  # noqa: PLC0415

    out = []
    for seed, variant in enumerate(crosscheck_variants()):
        t0 = time.perf_counter()
        r = crosscheck.compare(variant, n=n, seed=100 + seed)
        worst = r["worst"]
        generated = "" if variant in layout.GENERATED_VARIANTS else " (not generated)"
        c = r["coverage"]
        switched = (f"{c['projected estimates']} projected estimates" if "projected estimates" in c
                    else f"{c['stopped integrators']} integrators stopped by the anti-windup")  # a baseline
        out.append(CheckResult(
            "casadi-sympy", f"CasADi vs SymPy, {variant}{generated}",
            worst < CROSSCHECK_RTOL and r["points"] >= 0.9 * n,
            f"{r['points']} random points ({r['skipped']} with |det| < 1e-2 skipped; pitch up to "
            f"{c['max |pitch| deg']:.0f} deg, {c['saturated inputs (not held)']} saturated inputs, "
            f"{switched}, {c['held points']} held): worst relative "
            f"difference {worst:.1e}", {k: f"{v:.1e}" for k, v in r["errors"].items()},
            time.perf_counter() - t0))
    return out


def navigation_checks():
    """The navigation filter's process models and measurement Jacobians, CasADi against SymPy (docs/navigation.md
    §3)."""
    from derivation import crosscheck  # noqa: PLC0415

    t0 = time.perf_counter()
    r = crosscheck.compare_navigation(n=50, seed=2400)
    measurements = sum(k.startswith("h_") for k in r["errors"])
    return [CheckResult(
        "navigation", "navigation filter: process models and Jacobians, CasADi vs SymPy", r["worst"] < CROSSCHECK_RTOL,
        f"f, df/dx and df/dw of the kinematic and the model-aided process, dh/dx of {measurements} measurements, at "
        f"{r['points']} random points: worst relative difference {r['worst']:.1e}",
        {k: f"{v:.1e}" for k, v in r["errors"].items()}, time.perf_counter() - t0)]


def _errata_tasks():
    from derivation.symbolic import errata  # noqa: PLC0415

    def task(key):
        def run():
            r = errata.run_checks(keys=[key])[0]
            return r, CheckResult("errata", f"{r['equation']} ({key})", r["verdict"] == r["expected"],
                                  r["verdict"], r["details"], r["seconds"])
        return run

    return [task(rec.key) for rec in errata.ERRATA]


def _markdown(errata_rows, results):
    from derivation.symbolic import errata  # noqa: PLC0415

    failed = [r for r in results if not r.passed]
    lines = [
        "<!-- Generated by `auvsim verify` from the computed checks; do not edit by hand. -->",
        "",
        errata.report_markdown(errata_rows).rstrip().replace(
            "# Errata of the seed paper (computed checks)",
            "# Errata of the seed paper, computed\n\n"
            "Every verdict below is computed by a check in `derivation/symbolic` (SymPy), not written by "
            "hand; 'as expected' compares it with the verdict the derivation established (a regression "
            "guard). Conventions: docs/model.md, docs/reference.md, docs/law.md; the paper's claims: "
            "docs/claims.md.", 1),
        "",
        "## Implementation against derivation",
        "",
        f"All checks: {len(results) - len(failed)} passed, {len(failed)} failed.",
        "",
        "| group | check | result | summary |",
        "|---|---|---|---|",
    ]
    for r in results:
        if r.group != "errata":
            lines.append(f"| {r.group} | {r.name} | {'pass' if r.passed else '**FAIL**'} | "
                         f"{markdown_cell(r.summary)} |")
    lines += _crosscheck_table([r for r in results if r.group == "casadi-sympy"])
    for r in results:
        if r.group not in ("errata", "casadi-sympy"):
            lines += ["", f"### {r.name}", ""] + [f"- {k}: {v}" for k, v in r.details.items()]
    return "\n".join(lines) + "\n"


def _crosscheck_table(results):
    """One table for group 2: quantity by variant, worst relative difference."""
    if not results:
        return []
    names = [r.name.removeprefix("CasADi vs SymPy, ").removesuffix(" (not generated)") for r in results]
    lines = ["", "### CasADi vs SymPy, per quantity", "",
             "Worst relative difference max |a - b| / max(1, |a|, |b|) over the random points: every recorded "
             "output (by name), the full G and the right-hand side by group of states (blank: the variant's "
             "family does not have the quantity).", "",
             "| quantity | " + " | ".join(names) + " |",
             "|---|" + "---|" * len(names)]
    keys = list(dict.fromkeys(k for r in results for k in r.details))  # every family's quantities, in order
    for key in keys:
        lines.append(f"| {key} | " + " | ".join(str(r.details.get(key, "")) for r in results) + " |")
    return lines


def run(out="docs/errata.md", progress=True, crosscheck_points=200):
    """Run every check, write the report, return (results, path)."""
    tasks = [("errata", t) for t in _errata_tasks()]
    tasks += [("casadi-sympy", lambda: crosscheck_results(crosscheck_points)), ("trajectory", trajectory_checks),
              ("navigation", navigation_checks)]
    errata_rows, results = [], []
    # the bar counts checks, as the summary does: a group task advances it by the checks it gives
    total = len(tasks) - 3 + len(crosscheck_variants()) + TRAJECTORY_CHECKS + NAVIGATION_CHECKS
    with tqdm(total=total, desc="verify", unit="check", disable=not progress) as bar:
        for group, task in tasks:
            value = task()
            if group == "errata":
                row, result = value
                errata_rows.append(row)
                results.append(result)
                bar.update(1)
            else:
                results.extend(value)
                bar.update(len(value))
    path = files.check_file(out)
    files.write_text_atomic(path, _markdown(errata_rows, results))
    return results, path
