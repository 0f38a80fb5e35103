"""``auvsim tune SCENARIO --params ... --objective ... --out DIR``: the command and what it writes.

Writes into DIR (atomically, :class:`auvsim.files.StagedOutputs`):

- ``tuned.toml``: the scenario with the tuned parameters, self-contained (``auvsim run DIR/tuned.toml``);
- ``history.json``: every iteration (objective, terms, gradient norm, parameters), the start and the result;
- ``convergence.png``: the objective and its terms against the iteration, and the parameters relative
  to their starting values;
- ``metrics.md`` and ``metrics.json``: the metrics before and after, on the training conditions and,
  with ``--conditions``, on an independent validation sample.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from .. import checks, files, formatting, interrupts, scenario
from ..exceptions import ArgumentError
from ..lazy import module
from ..tune import objectives

tune = module("auvsim.tune.optimize")  # SciPy, xarray: loaded when a tuning runs, not by --help


def add_parser(subparsers):
    """Register ``auvsim tune`` on an argparse ``subparsers``."""
    p = subparsers.add_parser("tune", help="tune gains by L-BFGS-B with exact gradients (docs/tuning.md)",
                              description="Minimise an objective of a run over controller parameters with "
                              "gradients from forward sensitivities of the compiled run (docs/tuning.md).")
    p.add_argument("scenario", nargs="?", default="paper_remedied", help="built-in name or TOML file")
    p.add_argument("--params", required=True, help="comma-separated parameter names, e.g. k1,k2,k3,k4,k5")
    p.add_argument("--objective", default="corner_pnorm",
                   help=f"name[=weight],... of {', '.join(objectives.TERMS)} (default: corner_pnorm)")
    p.add_argument("--bounds", default="", help="name=low:high,... (default: 1/4 to 4 times the start)")
    p.add_argument("--conditions", default=None,
                   help="a campaign file whose [vary]/[grid] design gives the conditions to average over")
    p.add_argument("--samples", type=int, default=None, help="conditions drawn for the training (default: the file's)")
    p.add_argument("--validation-samples", type=int, default=None,
                   help="conditions of the independent validation sample (default: as many as for training)")
    p.add_argument("--validation-seed", type=int, default=None,
                   help="seed of the validation sample (default: the campaign's seed + 1)")
    p.add_argument("--maxiter", type=int, default=30, help="L-BFGS-B iterations (default 30)")
    p.add_argument("--ftol", type=float, default=1e-6,
                   help="stop when an iteration lowers the objective by less than this, relatively (default 1e-6)")
    p.add_argument("--threads", type=int, default=2, help="threads over conditions or direction groups (default 2)")
    p.add_argument("--gradient", choices=("forward", "adjoint"), default="forward",
                   help="forward sensitivities, or the adjoint sweep: the same gradient, at a cost that does not "
                        "grow with the number of parameters (default forward; docs/tuning.md)")
    p.add_argument("--t-final", type=float, default=None, help="override the end time [s]")
    p.add_argument("--p-norm", type=float, default=8.0, help="exponent of corner_pnorm (default 8)")
    p.add_argument("--lse-beta", type=float, default=4.0, help="beta of corner_lse, 1/m (default 4)")
    p.add_argument("--det-margin", type=float, default=0.05, help="|det(I - G)| of the det_margin barrier")
    p.add_argument("--out", required=True, help="output folder")
    p.set_defaults(func=main)
    return p


def _positive_int(value, name):
    if value is not None and value < 1:
        raise ArgumentError(f"{name} must be a positive integer, got {value}")


def main(args):
    sc = scenario.load_scenario(args.scenario)
    if args.t_final is not None:
        sc = sc.updated({"integrator": {"t_final": args.t_final}})
    names = tune.parse_params(args.params, sc.layouts.param)
    objective = objectives.parse(args.objective, p_norm=args.p_norm, lse_beta=args.lse_beta,
                                 det_margin=args.det_margin)
    if not 0 < args.ftol < 1:  # a relative reduction (1e308 overflowed L-BFGS-B's factr = ftol / eps)
        raise ArgumentError(f"--ftol must be a number in (0, 1) (a relative reduction of the objective), got {args.ftol}")
    if args.validation_seed is not None and args.validation_seed < 0:
        raise ArgumentError(f"--validation-seed must be >= 0 (a numpy SeedSequence entropy), got {args.validation_seed}")
    for value, name in ((args.samples, "--samples"), (args.validation_samples, "--validation-samples"),
                        (args.maxiter, "--maxiter"), (args.threads, "--threads")):
        _positive_int(value, name)
    p0 = sc.param_vector()
    theta0 = np.array([p0[sc.layouts.param.index(n)] for n in names])
    bounds = tune.parse_bounds(args.bounds, names, theta0)
    objectives.cost_parameters(objective, sc)  # checks the settings
    out = files.check_folder(args.out)
    training, validation = [sc], []
    if args.conditions:
        from ..campaign import spec  # noqa: PLC0415

        seed = spec.load(args.conditions).seed
        training = tune.conditions(sc, args.conditions, samples=args.samples)
        validation = tune.conditions(sc, args.conditions, seed=seed + 1 if args.validation_seed is None
                                     else args.validation_seed,
                                     samples=args.validation_samples or len(training))
    print(f"{sc.name}: {sc.law_description()}")
    print(f"tuning {', '.join(names)} for {objective.describe()} over {len(training)} condition(s)")
    result = tune.tune(sc, names, objective, bounds=bounds, scenarios=training, maxiter=args.maxiter,
                       ftol=args.ftol, threads=args.threads, log=print, gradient=args.gradient)
    report, signum = {"training": {}, "validation": {}}, result.extra.get("interrupted")
    if signum is None:
        try:
            report = evaluate_report(result, sc, training, validation, args.threads)
        except interrupts.Interrupted as exc:  # the runs before and after: the tuning itself is kept
            signum = exc.signum
    with interrupts.deferred(raise_at_end=False):  # a signal now waits for the files
        write(result, sc, report, out)
    print(f"{result.message}; objective {result.start.value:.6g} -> {result.best.value:.6g} "
          f"in {len(result.history) - 1} iterations, {result.evaluations} evaluations, {result.wall_s:.1f} s")
    print(f"  wrote {out / 'tuned.toml'} (auvsim run {out / 'tuned.toml'})")
    signum = signum or interrupts.requested()
    if signum is not None:
        print(f"auvsim: interrupted ({interrupts.signal_name(signum)}): tuned.toml holds the best iteration "
              f"reached{'' if report['training'] else '; metrics.json and metrics.md hold no runs before and after'}",
              file=sys.stderr)
        return interrupts.exit_status(signum)
    return 0


def evaluate_report(result, sc, training, validation, threads):
    """Metrics and objective before/after on the training and validation conditions."""
    report = {"training": {}, "validation": {}}
    for label, group in (("training", training), ("validation", validation)):
        if not group:
            continue
        for when, theta in (("before", result.theta0), ("after", result.theta)):
            rows = tune.run_metrics(group, result.names, theta, threads=threads)
            value = (result.start if when == "before" else result.best) if label == "training" else \
                tune.objective_value(result.objective, group, result.names, theta, threads=threads)
            report[label][when] = {"metrics": tune.summarize(rows), "objective": value.value, "terms": value.terms,
                                   "runs": rows}
    return report


def tuned_table(result, sc):
    """The tuned scenario as a self-contained TOML table."""
    table = scenario.merged(sc.raw, tune.scenario_changes(result.names, result.theta, sc), checks.Where(sc.source, ""))
    info = dict(table.get("scenario", {}))
    info["name"] = f"{sc.name}_tuned"
    info["description"] = (f"{sc.name} with {', '.join(result.names)} tuned by auvsim tune for "
                           f"{result.objective.describe()} (docs/tuning.md)")
    info.pop("base", None)
    table["scenario"] = info
    scenario.from_dict(table, source="<tuned>")  # valid, or a bug
    return table


def _cell(v, digits=4):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return formatting.markdown_cell(f"{v:.{digits}g}")


def metrics_markdown(result, report):
    lines = [f"# Tuning: {', '.join(result.names)} for {result.objective.describe()}", "",
             "| parameter | start | tuned | bounds |", "|---|---|---|---|"]
    for n, a, b in zip(result.names, result.theta0, result.theta):
        lo, hi = result.bounds[n]
        lines.append(f"| {n} | {_cell(a)} | {_cell(b)} | {_cell(lo)} .. {_cell(hi)} |")
    for label in ("training", "validation"):
        if not report.get(label):
            continue
        before, after = report[label]["before"], report[label]["after"]
        runs = before["metrics"]["completed"]["runs"]
        lines += ["", f"## {label} ({runs} run{'s' if runs != 1 else ''}): mean (worst)", "",
                  "| metric | before | after |", "|---|---|---|",
                  f"| objective | {_cell(before['objective'])} | {_cell(after['objective'])} |"]
        for key, entry in before["metrics"].items():
            a = after["metrics"][key]
            label = formatting.markdown_cell(entry["label"])
            lines.append(f"| {label} | {_cell(entry['mean'])} ({_cell(entry['worst'])}) | "
                         f"{_cell(a['mean'])} ({_cell(a['worst'])}) |")
    return "\n".join(lines) + "\n"


def _normalisable(value):
    return math.isfinite(value) and value != 0


def convergence_figure(result, path):
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    it = [h["iteration"] for h in result.history]
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    start = result.history[0]
    relative = _normalisable(start["value"])  # a start of 0 (or inf) is drawn as it is
    a.plot(it, [h["value"] / (start["value"] if relative else 1.0) for h in result.history], "k-o", ms=3,
           label=f"objective (start {start['value']:.4g})")
    for name, _ in result.objective.weights:
        if relative and _normalisable(start["terms"][name]):
            a.plot(it, [h["terms"][name] / start["terms"][name] for h in result.history], "--",
                   label=f"{name} (start {start['terms'][name]:.4g})")
    drawn = np.concatenate([line.get_ydata() for line in a.get_lines()])
    if np.all(drawn > 0) and drawn.max() > 20 * drawn.min():  # a term grown 20-fold or more flattens the others
        a.set_yscale("log")
    a.set_xlabel("L-BFGS-B iteration")
    a.set_ylabel("value / value at the start" if relative else "value")
    a.set_title(f"{result.objective.describe()}", fontsize=10)
    a.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=8)
    colours = plt.get_cmap("tab10").colors
    for i, (n, t0) in enumerate(zip(result.names, result.theta0)):
        # Beyond ten parameters the colours repeat: the marker and line style tell them apart.
        style = ("-o", "--s", ":^")[(i // len(colours)) % 3]
        scale = t0 if _normalisable(t0) else 1.0
        b.plot(it, [h["theta"][n] / scale for h in result.history], style, ms=3, color=colours[i % len(colours)],
               label=n)
    drawn = np.concatenate([line.get_ydata() for line in b.get_lines()])
    if np.all(np.isfinite(drawn)) and np.ptp(drawn) < 0.1:  # parameters that barely moved: no offset axis
        b.set_ylim(np.min(drawn) - 0.05, np.max(drawn) + 0.05)
    b.ticklabel_format(axis="y", useOffset=False)
    b.set_xlabel("L-BFGS-B iteration")
    b.set_ylabel("parameter / start value")
    b.set_title("parameters")
    b.grid(True, alpha=0.3)
    b.legend(fontsize=8, ncol=2)
    from matplotlib.ticker import MaxNLocator  # noqa: PLC0415

    for axes in (a, b):  # iterations are whole numbers
        axes.xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.tight_layout()
    with files.atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def write(result, sc, report, out):
    import tomli_w  # noqa: PLC0415

    history = {"scenario": sc.name, "params": list(result.names), "objective": result.objective.describe(),
               "theta0": result.theta0.tolist(), "theta": result.theta.tolist(),
               "bounds": {n: list(b) for n, b in result.bounds.items()}, "message": result.message,
               "success": result.success, "evaluations": result.evaluations, "wall_s": result.wall_s,
               "history": result.history, "evaluations_log": result.extra.get("evaluations", [])}
    summary = {label: {when: {k: v for k, v in entry.items() if k != "runs"} for when, entry in data.items()}
               for label, data in report.items() if data}
    with files.StagedOutputs(out) as staged:
        files.write_text_atomic(staged.path("tuned.toml"),
                                tomli_w.dumps(formatting.toml_ready(tuned_table(result, sc))))
        files.write_text_atomic(staged.path("history.json"), formatting.to_json(history, indent=1))
        files.write_text_atomic(staged.path("metrics.json"), formatting.to_json(summary, indent=1))
        files.write_text_atomic(staged.path("metrics.md"), metrics_markdown(result, report))
        convergence_figure(result, staged.path("convergence.png"))
        staged.commit()

