"""``auvsim export SCENARIO --out DIR [--fmu] [--prefix P]`` (docs/export.md)."""

from __future__ import annotations


def add_parser(subparsers):
    """Register ``auvsim export`` on an argparse ``subparsers``."""
    p = subparsers.add_parser(
        "export", help="write the scenario's controller (and plant) as a standalone C99 library, or as FMUs",
        description="The controller the scenario runs, as the C that auvsim verified: a C99 library with no "
        "allocation, no globals and no Python (include/, src/, a Makefile), and the plant it was verified on; "
        "with --fmu, FMI 2.0 Co-Simulation FMUs of both, compiled for this machine. docs/export.md.")
    p.add_argument("scenario", nargs="?", default="paper_remedied",
                   help="built-in name or TOML file (default: paper_remedied)")
    p.add_argument("--out", required=True, help="folder to write (new, empty, or written by an earlier export)")
    p.add_argument("--fmu", action="store_true", help="write the FMUs instead of the library's sources")
    p.add_argument("--prefix", default="auvsim", help="prefix of every exported C symbol (default: auvsim)")
    p.add_argument("--reference", action="store_true",
                   help="also write the scenario's reference as C (<prefix>_reference_jet; helix, waypoints, "
                   "section5 and the shaped start)")
    p.set_defaults(func=main)
    return p


def main(args):
    from ..scenario import load_scenario  # noqa: PLC0415
    from . import fmu, library  # noqa: PLC0415

    library.check_prefix(args.prefix)
    if args.fmu and args.reference:
        raise library.ExportError("--reference: the FMUs take the reference's jet as inputs; the generator is "
                                  "written with the library (without --fmu)")
    library.check_output(args.out)
    sc = load_scenario(args.scenario)
    if args.fmu:
        paths = fmu.write_fmus(sc, args.out, prefix=args.prefix)
    else:
        paths = library.write_library(sc, args.out, prefix=args.prefix, reference=args.reference)
    print(f"{sc.name}: {sc.law_description()}")
    for path in paths:
        print(f"  wrote {path}")
    return 0
