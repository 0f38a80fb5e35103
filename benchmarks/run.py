#!/usr/bin/env python
"""auvsim benchmarks (issue 5). One command runs everything and writes the report:

    python benchmarks/run.py            # about 6 min on 2 cores

It writes docs/performance.json (every measurement, with the settings it was measured under),
then renders docs/performance.md and docs/performance_*.png from that file alone (report.py).
Every ratio is measured in this run: the contenders take turns in each round (the order rotates
from round to round), and the report gives medians over the rounds (default 5). Nothing here is
a test: no timing decides whether the test suite passes.

Options:
  --rounds R      rounds of every timed suite (at least 5; default 5)
  --full          also run contenders 2 and 5 once over the full 160 000 steps (about a minute
                  more), to check the linear scaling
  --out DIR       where to write the report (default: docs/)
  --report-only   render performance.md and the figures again from DIR/performance.json

The contenders are described in contenders.py, the settings (horizons, targets, flags) in
settings.py, one suite per suite_*.py module. Slow contenders (2-5) are timed on shorter
horizons and scaled linearly; the report shows the cost per step at several horizons
(linearity) and, for 3 (and with --full for 2 and 5), one run over the full horizon.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

import casadi as ca  # noqa: E402
import common  # noqa: E402
import native  # noqa: E402
import numpy as np  # noqa: E402
import report  # noqa: E402
import scipy  # noqa: E402
import settings  # noqa: E402
import suite_accuracy  # noqa: E402
import suite_batch  # noqa: E402
import suite_contenders  # noqa: E402
import suite_equality  # noqa: E402
import suite_instructions  # noqa: E402
import suite_memory  # noqa: E402
import suite_record  # noqa: E402
import suite_scenario  # noqa: E402
from contenders import NX, NY, Context  # noqa: E402
from summary import summarize  # noqa: E402

from auvsim.core import _core  # noqa: E402
from auvsim.formatting import to_json  # noqa: E402

perf = time.perf_counter
#: The previous run's numbers, copied into every record for the report's before/after table.
PREVIOUS_RUN = HERE / "previous_run.json"


def load_average():
    try:
        return list(os.getloadavg())
    except OSError:
        return None


def tree_state():
    """What the numbers belong to: the generated code's hash and the extension file's mtime."""
    manifest_path = REPO / "generated" / "manifest.json"
    return {"generated_source_sha256": json.loads(manifest_path.read_text()).get("source_sha256"),
            "extension": Path(_core.__file__).name, "extension_mtime": Path(_core.__file__).stat().st_mtime}


def machine_info():
    commit = ""
    with contextlib.suppress(Exception):
        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                                text=True).stdout.strip()
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    return {
        "cpu": common.cpu_model(), "cores": os.cpu_count(), "python": platform.python_version(),
        "platform": platform.platform(), "numpy": np.__version__, "scipy": scipy.__version__,
        "casadi": ca.__version__, "gcc": gcc, "commit": commit,
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def measure(rounds, full):
    """Run every suite; the record for performance.json."""
    started = perf()
    R = {"machine": machine_info(), "load_average_start": load_average(), "rounds": rounds,
         "tree_start": tree_state(), "settings": settings.as_dict()}
    common.log("machine:", R["machine"]["cpu"], "cores:", R["machine"]["cores"], "load:", R["load_average_start"])

    ctx = Context(common.scenario())
    assert ctx.n_full == settings.N_FULL
    R["layout"] = {"states": NX, "outputs": NY}
    R["scenario"] = suite_scenario.describe(ctx)
    R["corner_attempts"] = suite_scenario.corner_attempts()
    default, dflt = suite_scenario.default_scenario(ctx)
    if default is not None:
        R["default_scenario"] = default

    tmp = Path(tempfile.mkdtemp(prefix="auvsim-bench-"))
    try:
        pool = ThreadPoolExecutor(2)
        jobs = native.start_compiles(ctx, tmp, pool)  # compiles overlap the untimed accuracy work below
        R["accuracy"] = suite_accuracy.run(ctx)
        R["compile"] = native.compile_info(jobs)
        pool.shutdown()
        R["kernel_ops"] = ctx.kernel_ops
        ctx.external = ca.external(f"auvsim_{ctx.sc.variant}_step", str(jobs["external"][0]))
        harness_inputs = tmp / "harness_inputs.bin"
        native.write_inputs(ctx, harness_inputs, settings.HARNESS_STEPS, variant_index=0)  # the harness's registry

        R["equality"] = suite_equality.run(ctx, jobs, harness_inputs)
        R.update(suite_contenders.run(ctx, dflt, jobs, harness_inputs, rounds, full))
        R["suite_B_raw"] = suite_record.run(ctx, rounds)
        R["batch"] = suite_batch.run(ctx, rounds)
        R["memory"] = suite_memory.run(rounds)
        R["casadi_instructions"] = suite_instructions.casadi_instructions(ctx)
        R["callgrind"] = suite_instructions.callgrind(ctx, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    R["load_average_end"] = load_average()
    R["tree_end"] = tree_state()
    if R["tree_end"] != R["tree_start"]:
        common.log("WARNING: generated/ or the compiled extension changed during the run:", R["tree_start"],
                   R["tree_end"])
    R["total_seconds"] = perf() - started
    R["previous_run"] = json.loads(PREVIOUS_RUN.read_text()) if PREVIOUS_RUN.exists() else None
    summarize(R)
    return R


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--out", default=str(REPO / "docs"))
    parser.add_argument("--report-only", action="store_true",
                        help="render performance.md and the figures again from DIR/performance.json")
    args = parser.parse_args(argv)
    out_dir = Path(args.out)
    if not args.report_only:
        if args.rounds < 5 and not settings.SMOKE:
            parser.error("--rounds must be at least 5 (medians over at least 5 runs)")
        out_dir.mkdir(parents=True, exist_ok=True)
        R = measure(args.rounds, args.full)
        (out_dir / "performance.json").write_text(to_json(R, indent=1))
        common.log(f"done in {R['total_seconds']:.0f} s; wrote {out_dir / 'performance.json'}")
    R = report.render(out_dir)  # from the file just written (or the one there): the report's only input
    print(report.summary_text(R))


if __name__ == "__main__":
    main()
