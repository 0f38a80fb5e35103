"""What each C file of the build costs to compile (issue 26: README's two commands in five minutes).

    python benchmarks/compile.py [--rounds 2] [--flags "-O1"] [--only sensitivity]
        [--compare "-fira-algorithm=priority"] [--out docs/compile_performance.json]

Configures the project's meson build in a temporary folder (the options of meson.build: -O2, c99, the
extension's flags), then compiles every C file of its compile_commands.json alone, one after the other (nothing
else in parallel), ``rounds`` times, and reports per file its lines, bytes and seconds (the median), the total,
and what two cores need at best (the longest file, or half the total, whichever is more; a build cannot split
a file). ``--flags`` appends compiler flags to every command (what -O1 would save, say); ``--only`` keeps
the files whose path contains the text; ``--compare FLAGS`` compiles every file with those flags as well,
alternating with ``--flags`` file by file, and reports both. Besides the wall time, the compiler's CPU time
(user + system, from the child's resource usage) is recorded: on a shared machine it varies less than the
wall time. A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import resource
import shlex
import subprocess
import tempfile
import time
from pathlib import Path

import common

from auvsim import files

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def _children_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _command(entry, work):
    """The compiler's arguments for one entry of compile_commands.json, writing a scratch object file and no
    dependency files (-MD, and -MQ, -MF with their values)."""
    args = shlex.split(entry["command"])
    args[args.index("-o") + 1] = str(Path(work) / "object.o")
    kept, skip = [], False
    for a in args:
        if skip or a == "-MD":
            skip = False
            continue
        if a in ("-MQ", "-MF"):
            skip = True
            continue
        kept.append(a)
    return kept


def _timed(args, cwd):
    cpu, started = _children_cpu(), time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - started, _children_cpu() - cpu


def _summary(rows, flags):
    table = sorted(({"file": row["file"], "bytes": row["bytes"], "lines": row["lines"],
                     "seconds": row["seconds"][flags], "cpu_seconds": row["cpu_seconds"][flags],
                     "median_s": common.median(row["seconds"][flags]),
                     "median_cpu_s": common.median(row["cpu_seconds"][flags])} for row in rows.values()),
                   key=lambda row: -row["median_s"])
    total = sum(row["median_s"] for row in table)
    return {"flags": list(flags), "files": table, "total_s": total,
            "total_cpu_s": sum(row["median_cpu_s"] for row in table), "lines": sum(row["lines"] for row in table),
            "two_cores_at_best_s": max(total / 2, table[0]["median_s"])}


def measure(rounds, work, flags=(), only=None, compare=None):
    """Per file, the build's command with ``flags`` appended; with ``compare``, also with those flags instead,
    the two alternating file by file (the order swapped every round), so that both meet the same load."""
    build = Path(work) / "build"
    # what meson-python passes (pip install): a release build with NDEBUG
    subprocess.run(["meson", "setup", str(build), str(REPO), "-Db_ndebug=if-release"], check=True,
                   capture_output=True, text=True)
    commands = json.loads((build / "compile_commands.json").read_text())
    if only:
        commands = [entry for entry in commands if only in entry["file"]]
    variants = [tuple(flags)] + ([tuple(compare)] if compare is not None else [])
    rows = {}
    for r in range(rounds):
        for entry in commands:
            source = Path(entry["file"]) if Path(entry["file"]).is_absolute() else build / entry["file"]
            key = str(source.resolve().relative_to(REPO))
            row = rows.setdefault(key, {"file": key, "bytes": source.stat().st_size,
                                        "lines": source.read_bytes().count(b"\n"),
                                        "seconds": {v: [] for v in variants}, "cpu_seconds": {v: [] for v in variants}})
            for variant in (variants if r % 2 == 0 else variants[::-1]):
                seconds, cpu = _timed(_command(entry, work) + list(variant), entry["directory"])  # later flags win
                row["seconds"][variant].append(seconds)
                row["cpu_seconds"][variant].append(cpu)
        common.log(f"round {r + 1} of {rounds} done")
    out = {"machine": common.machine(), "rounds": rounds, "only": only,
           "compiler": subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0],
           **_summary(rows, variants[0])}
    if compare is not None:
        out["compare"] = _summary(rows, variants[1])
    return out


def _print(result):
    print(f"flags appended: {' '.join(result['flags']) or '(none)'}")
    print(f"{'file':66s} {'lines':>9s} {'s':>7s} {'cpu s':>7s}")
    for row in result["files"]:
        print(f"{row['file']:66s} {row['lines']:9,d} {row['median_s']:7.2f} {row['median_cpu_s']:7.2f}")
    print(f"total {result['total_s']:.1f} s (CPU {result['total_cpu_s']:.1f} s) for {result['lines']:,d} lines; "
          f"two cores at best {result['two_cores_at_best_s']:.1f} s")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--flags", default="", help="compiler flags appended to every command")
    parser.add_argument("--compare", default=None,
                        help="also compile every file with these flags appended instead, alternating with --flags")
    parser.add_argument("--only", default=None, help="only the files whose path contains this text")
    parser.add_argument("--out", default=str(REPO / "docs" / "compile_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    with tempfile.TemporaryDirectory() as work:
        result = measure(args.rounds, work, shlex.split(args.flags), args.only,
                         None if args.compare is None else shlex.split(args.compare))
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    _print(result)
    if "compare" in result:
        _print(result["compare"])
        ratio = result["compare"]["total_cpu_s"] / result["total_cpu_s"]
        print(f"CPU time with {args.compare!r} / with {args.flags!r}: {ratio:.3f}")
    print(f"{result['machine']['cpu']}, {result['machine']['date']}")

if __name__ == "__main__":
    main()
