"""What each C file of the build costs to compile (issue 26: README's two commands in five minutes).

    python benchmarks/compile.py [--rounds 2] [--out docs/compile_performance.json]

Configures the project's meson build in a temporary folder (the options of meson.build: -O2, c99, the
extension's flags), then compiles every C file of its compile_commands.json alone, one after the other (nothing
else in parallel), ``rounds`` times, and reports per file its lines, bytes and seconds (the median), the total,
and what two cores need at best (the longest file, or half the total, whichever is more; a build cannot split
a file). A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import tempfile
import time
from pathlib import Path

import common

from auvsim import files

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def measure(rounds, work):
    build = Path(work) / "build"
    # what meson-python passes (pip install): a release build with NDEBUG
    subprocess.run(["meson", "setup", str(build), str(REPO), "-Db_ndebug=if-release"], check=True,
                   capture_output=True, text=True)
    commands = json.loads((build / "compile_commands.json").read_text())
    rows = {}
    for r in range(rounds):
        for entry in commands:
            source = Path(entry["file"]) if Path(entry["file"]).is_absolute() else build / entry["file"]
            args = shlex.split(entry["command"])
            out = args.index("-o")
            args[out + 1] = str(Path(work) / "object.o")
            kept, skip = [], False
            for a in args:  # no dependency files: -MD, and -MQ, -MF with their values
                if skip or a == "-MD":
                    skip = False
                    continue
                if a in ("-MQ", "-MF"):
                    skip = True
                    continue
                kept.append(a)
            args = kept
            started = time.perf_counter()
            subprocess.run(args, cwd=entry["directory"], check=True, capture_output=True)
            seconds = time.perf_counter() - started
            key = str(source.resolve().relative_to(REPO))
            row = rows.setdefault(key, {"file": key, "bytes": source.stat().st_size,
                                        "lines": source.read_bytes().count(b"\n"), "seconds": []})
            row["seconds"].append(seconds)
        common.log(f"round {r + 1} of {rounds}: {sum(row['seconds'][-1] for row in rows.values()):.1f} s")
    table = sorted(({**row, "median_s": common.median(row["seconds"])} for row in rows.values()),
                   key=lambda row: -row["median_s"])
    total = sum(row["median_s"] for row in table)
    return {"machine": common.machine(), "rounds": rounds,
            "compiler": subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0],
            "files": table, "total_s": total, "lines": sum(row["lines"] for row in table),
            "two_cores_at_best_s": max(total / 2, table[0]["median_s"])}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--out", default=str(REPO / "docs" / "compile_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    with tempfile.TemporaryDirectory() as work:
        result = measure(args.rounds, work)
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    print(f"{'file':60s} {'lines':>9s} {'s':>7s}")
    for row in result["files"]:
        print(f"{row['file']:60s} {row['lines']:9,d} {row['median_s']:7.2f}")
    print(f"total {result['total_s']:.1f} s for {result['lines']:,d} lines; two cores at best "
          f"{result['two_cores_at_best_s']:.1f} s; {result['machine']['cpu']}, {result['machine']['date']}")


if __name__ == "__main__":
    main()
