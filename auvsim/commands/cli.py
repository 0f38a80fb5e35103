"""Command line: ``auvsim run``, ``verify``, ``reproduce``, ``campaign``, ``animate``, ``report``, ``tune``,
``export``, ``generate``.

User errors (a bad scenario file, a bad option) end with one message on
standard error and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import errno
import sys
from pathlib import Path

from .. import interrupts
from ..campaign import html as campaign_html
from ..exceptions import AuvsimError
from ..export import command as export_command
from ..outputs import animate, report_page
from . import tune as tune_command

#: Exit status of a run interrupted by Ctrl-C (128 + SIGINT), after its partial result is saved.
EXIT_INTERRUPTED = 130


def _run(args):
    from .. import files  # noqa: PLC0415
    from ..core import events, metrics, results, simulation  # noqa: PLC0415
    from ..scenario import load_scenario  # noqa: PLC0415

    scenario = load_scenario(args.scenario)
    changes = {}
    if args.t_final is not None:
        changes["integrator"] = {"t_final": args.t_final}
    if args.max_record_mb is not None:
        changes["output"] = {"max_record_mb": args.max_record_mb}
    if changes:
        scenario = scenario.updated(changes)
    # Everything that can be checked is checked before the simulation.
    out = files.check_folder(args.out)
    animate.run_output(args, out, scenario)
    size = simulation.check_record_size(scenario, args.record_every)
    if files.free_bytes(out) < 1.2 * size:
        raise files.OutputError(f"--out {out}: {files.free_bytes(out) / 1e6:,.0f} MB free, the result needs up "
                                  f"to {size / 1e6:,.0f} MB; free space or use --record-every")
    print(f"{scenario.name}: {scenario.law_description()}")
    # from here to the end a signal only requests a stop (auvsim.interrupts): the run stops at its next chunk,
    # result.nc and metrics.json are saved, the other outputs are skipped, and the command says so
    with interrupts.deferred(raise_at_end=False):
        with files.StagedOutputs(out) as staged:
            ds = simulation.simulate(scenario, record_every=args.record_every, progress=args.progress,
                                     backend=args.backend)
            summary = metrics.compute(ds, scenario)
            results.save(ds, staged.path("result.nc"))
            files.write_text_atomic(staged.path("metrics.json"), metrics.to_json(summary))
            skipped = _write_run_extras(ds, scenario, summary, args, staged)
            written, removed = staged.commit()
        status = "completed" if summary["completed"] else f"ended early: {ds.attrs['event_message']}"
        print(f"{scenario.name}: {status}")
        print(f"simulated {summary['t_end'] - scenario.integrator.t_start:.2f} s in {summary['wall_time_s']:.2f} s "
              f"of wall time ({ds.attrs['backend']} backend); max E = {summary['tracking']['E_max']:.3f} m")
        for path in written:
            print(f"  wrote {path}")
        for path in removed:
            print(f"  removed {path} (written by the previous run into this folder, not by this one)")
        for path in staged.stale_removed:
            print(f"  removed {path} (the staging folder of a run into this folder that was killed)")
        signum = interrupts.requested()
    if signum is None and ds.attrs["event"] == events.INTERRUPTED:  # a backend's KeyboardInterrupt
        signum = interrupts.SIGNALS[0]
    if signum is not None:
        what = ("the run completed; " if summary["completed"] else
                f"the run is saved up to t = {summary['t_end']:.2f} s; ")
        print(f"auvsim: interrupted ({interrupts.signal_name(signum)}): {what}"
              + (f"not written: {', '.join(skipped)}" if skipped else "every output is written"), file=sys.stderr)
        return interrupts.exit_status(signum)
    return 0


def _write_run_extras(ds, scenario, summary, args, staged):
    """The outputs of a run beyond result.nc and metrics.json (CSV, figures, animation, page), inside the
    caller's :func:`~auvsim.interrupts.deferred` block: after a stop request none is started, and the one in
    progress stops at its next figure or frame and is dropped.  Returns the names of those not written."""
    from ..core import results  # noqa: PLC0415
    from ..outputs import plots  # noqa: PLC0415

    def figures(path):
        try:
            plots.write_figures(ds, scenario, path)
        except Exception as exc:  # noqa: BLE001  (a figure must not cost the result)
            print(f"auvsim: warning: the figures could not be drawn ({type(exc).__name__}: {exc}); "
                  "the result and the metrics are saved", file=sys.stderr)

    extras = [("result.csv", scenario.output.csv or args.csv, lambda path: results.to_csv(ds, path("result.csv"))),
              ("the figures", scenario.output.figures and not args.no_figures, figures),
              ("the animation", args.animate, lambda path: animate.write_for_run(ds, scenario, args, path)),
              ("report.html", args.html, lambda path: report_page.write_for_run(ds, scenario, args, path, summary))]
    skipped = []
    for name, wanted, write in extras:
        if not wanted:
            continue
        if interrupts.requested() is not None:
            skipped.append(name)
            continue
        mark = staged.mark()
        try:
            write(staged.path)
        except interrupts.Interrupted:
            staged.drop_since(mark)
            skipped.append(name)
    return skipped


def _verify(args):
    from .. import files  # noqa: PLC0415
    from . import verify  # noqa: PLC0415

    files.check_file(args.out)
    results, path = verify.run(args.out, progress=not args.no_progress)
    failed = [r for r in results if not r.passed]
    for r in results:
        if r.group != "errata" or not r.passed:
            print(f"{'pass' if r.passed else 'FAIL'}  {r.group:12s} {r.name}: {r.summary}")
    errata = [r for r in results if r.group == "errata"]
    verdicts = {}
    for r in errata:
        verdicts[r.summary] = verdicts.get(r.summary, 0) + 1
    print(f"errata checks: {len(errata)} ({', '.join(f'{n} {v}' for v, n in sorted(verdicts.items()))})")
    print(f"{len(results) - len(failed)} of {len(results)} checks passed; wrote {path}")
    return 1 if failed else 0


def _reproduce(args):
    from .. import files  # noqa: PLC0415
    from . import reproduce  # noqa: PLC0415

    files.check_folder(args.out)
    claims, rows, figures = reproduce.run(args.out, progress=not args.no_progress)
    for c in claims:
        print(f"{c['verdict']:>15s}  {c['claim']}\n                 ours: {c['ours']}")
    print(f"wrote {len(figures)} figures, report.md, claims.json, variants.md, variants.json into {args.out}")
    return 0


def _campaign(args):
    from .. import campaign  # noqa: PLC0415
    from ..campaign import report  # noqa: PLC0415

    spec = campaign.load(args.file)
    plan = campaign.plan(spec)
    print(f"{spec.name}: {len(plan.runs)} runs ({plan.n_conditions} conditions x {plan.n_settings} settings, "
          f"{spec.design} design) of {spec.base_source}; "
          f"{'scheduler ' + args.scheduler if args.scheduler else args.executor} with "
          f"{args.workers or campaign.execute.default_workers()} workers")
    try:
        ds = campaign.run(spec, args.out, executor=args.executor, workers=args.workers, scheduler=args.scheduler,
                          progress=args.progress)
    except campaign.CampaignInterrupted as exc:
        print(f"auvsim: {exc}", file=sys.stderr)
        return interrupts.exit_status(exc.signum)
    written = report.write(ds, spec, args.out)
    page = campaign_html.write_for_campaign(ds, spec, args, args.out)
    written += [page] if page else []
    rob = campaign.analysis.robustness(ds)
    corners = (f"{100 * rob['within']:.1f} % with E <= {rob['threshold_m']:g} m at every right-angle corner"
               if rob["corners_reached"] else "no run reaches a right-angle corner (the horizon ends before corner b)")
    print(f"{spec.name}: {100 * rob['completed']:.1f} % of {rob['runs']} runs complete; {corners}")
    if not rob["corners_reached"]:
        print("auvsim: warning: no run reaches a right-angle corner: the corner criterion says nothing; "
              "lengthen t_final", file=sys.stderr)
    print(f"  wrote {Path(args.out) / 'campaign.nc'}")
    for path in written:
        print(f"  wrote {path}")
    return 0


def _generate(args):
    from derivation import codegen  # noqa: PLC0415

    from .. import files  # noqa: PLC0415

    files.check_folder(args.out)  # before minutes of derivation

    for path in codegen.generate(args.out):
        print(path)
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog="auvsim", description="Verified math and compiled simulation "
                                     "of a bio-inspired 3-D tracking controller for an underactuated AUV.")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a scenario and write result.nc, metrics.json and figures")
    run.add_argument("scenario", nargs="?", default="paper_remedied",
                     help="built-in name or TOML file (default: paper_remedied)")
    run.add_argument("--out", default="out", help="output directory (default: out)")
    run.add_argument("--t-final", type=float, default=None, help="override the end time [s]")
    run.add_argument("--record-every", type=int, default=None, help="record every k-th step")
    run.add_argument("--max-record-mb", type=float, default=None,
                     help="refuse a run whose record needs more memory (default: output.max_record_mb, 1000)")
    run.add_argument("--backend", choices=("auto", "compiled", "casadi"), default="auto")
    run.add_argument("--csv", action="store_true", help="also write result.csv")
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    bar = run.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None, help="show a progress bar")
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress bar")
    run.set_defaults(func=_run)
    animate.add_run_arguments(run)
    report_page.add_run_arguments(run)

    ver = sub.add_parser("verify", help="run every check of the math and write docs/errata.md")
    ver.add_argument("--out", default="docs/errata.md", help="report path (default: docs/errata.md)")
    ver.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    ver.set_defaults(func=_verify)

    rep = sub.add_parser("reproduce", help="regenerate Section 5 and the Appendix: figures, claims, variants")
    rep.add_argument("--out", default="reproduction", help="output directory (default: reproduction)")
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    rep.set_defaults(func=_reproduce)

    cam = sub.add_parser("campaign", help="run (or resume) a campaign file: many runs, a dataset and a report")
    cam.add_argument("file", help="campaign file (TOML)")
    cam.add_argument("--out", required=True, help="campaign folder (a rerun into it resumes)")
    cam.add_argument("--workers", type=int, default=None, help="threads, processes or Dask workers (default: cores)")
    cam.add_argument("--executor", choices=("threads", "processes", "dask"), default="threads",
                     help="where the runs go (default: threads; dask starts a LocalCluster on 127.0.0.1)")
    cam.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (tcp://host:port)")
    bar = cam.add_mutually_exclusive_group()
    bar.add_argument("--progress", dest="progress", action="store_true", default=None, help="show a progress bar")
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="hide the progress bar")
    cam.set_defaults(func=_campaign)
    campaign_html.add_campaign_arguments(cam)

    animate.add_parser(sub)
    report_page.add_parser(sub)
    tune_command.add_parser(sub)
    export_command.add_parser(sub)

    gen = sub.add_parser("generate", help="regenerate the C code and manifest in generated/")
    gen.add_argument("--out", default="generated", help="output directory (default: ./generated)")
    gen.set_defaults(func=_generate)
    return parser


def main(argv=None):
    """Run the command of ``argv``; return its exit status (0, 1 for failed checks, 2 for a user error,
    128 + the signal for Ctrl-C or SIGTERM, after what finished is saved: :mod:`auvsim.interrupts`)."""
    with interrupts.handled():
        try:
            args = build_parser().parse_args(argv)
            return args.func(args)
        except AuvsimError as exc:
            print(f"auvsim: error: {exc}", file=sys.stderr)
            return 2
        except MemoryError:  # what no estimate foresaw: one line, not a traceback
            print("auvsim: error: out of memory; a larger integrator.h, a larger --record-every or a shorter "
                  "horizon needs less", file=sys.stderr)
            return 2
        except OSError as exc:
            if exc.errno not in (errno.ENOSPC, errno.EDQUOT):
                raise
            print(f"auvsim: error: the disk is full ({exc.strerror}) writing {exc.filename or 'the outputs'}; "
                  "every file is written under a temporary name and renamed when whole, so the previous outputs "
                  "are as they were: free space and run again", file=sys.stderr)
            return 2
        except KeyboardInterrupt as exc:  # outside the work that saves what it has (and says so)
            signum = getattr(exc, "signum", None) or interrupts.requested() or interrupts.SIGNALS[0]
            print(f"auvsim: interrupted ({interrupts.signal_name(signum)})", file=sys.stderr)
            return interrupts.exit_status(signum)


if __name__ == "__main__":
    sys.exit(main())
