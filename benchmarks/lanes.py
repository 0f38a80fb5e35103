"""What runs in SIMD lanes save per closed-loop step (issue 26; derivation/lanes_c.py).

    python benchmarks/lanes.py [--repeats 9] [--out docs/lanes_performance.json]

For each variant (paper_remedied's, the REMUS 100 on fins, the ocean loop with sensors, a current and
actuators), builds CasADi's scalar step kernel and its lane version with the extension's flags (tests/test_lanes.py
EXTENSION_FLAGS), and times in one process (benchmarks/lanes_timing.c), repeat after repeat, one step per run
over the 160 input sets of tests/test_lanes.py: the scalar kernel, the AVX2 lanes (4 runs per call) and the
baseline build (two passes of 2). The ratios are taken within each repeat. The kernels only: no loop, no
event checks, no exogenous rows. Beside them, two numbers that bound what a batch loop over these kernels could
give: the compiler's CPU time for the scalar kernel's C and for its lane version's (each file alone, the same
flags: what generating the lanes into the extension would add to the build), and a metrics-only run of the
scenario in the simulation's loop, timed between the repeats, whose share spent in the scalar kernel
(its ns per step times the steps the run made over the run's wall time) bounds the run's gain: a run in lanes
costs about 1 - share * (1 - lanes ratio) of a plain run (per repeat), and never less than the lanes ratio
itself (the share is at most 1). A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np

from auvsim import files

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
import test_lanes  # noqa: E402  (the kernels and the input sets, shared with the test)

CASES = {"paper_remedied": ("paper_remedied", {}), "remus100_fins": ("remus100_fins", {}),
         "ocean": ("paper_remedied", {"sensors": {"enabled": True}, "current": {"type": "constant", "speed": 0.2},
                                      "actuators": {"enabled": True}})}


def _compile_cpu_s(cc, source, folder):
    """The compiler's CPU time (user + system of the child) for one C file alone, with the extension's flags."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([cc, *test_lanes.EXTENSION_FLAGS, "-fvisibility=hidden", "-c", "-I", str(folder),
                    str(source), "-o", str(source.with_suffix(".o"))], check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(repeats, work):
    cc = shutil.which("cc") or shutil.which("gcc")
    out = {"machine": common.machine(), "repeats": repeats, "flags": " ".join(test_lanes.EXTENSION_FLAGS),
           "compiler": subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0],
           "cases": {}}
    import auvsim  # noqa: PLC0415
    from auvsim.core import simulation  # noqa: PLC0415

    for name, (scenario, changes) in CASES.items():
        folder = Path(work) / name
        folder.mkdir()
        sc = auvsim.load_scenario(scenario).updated(changes) if changes else auvsim.load_scenario(scenario)
        step = test_lanes._kernels(sc.variant, folder)
        sets, sizes = test_lanes._input_sets(scenario, changes, step, np.random.default_rng(7))
        test_lanes.write_inputs(folder / "inputs.bin", sets, sizes)
        binary = folder / "timing"
        subprocess.run([cc, *test_lanes.EXTENSION_FLAGS, "-I", str(folder), "-I",
                        str(HERE.parent / "tests" / "c"), str(HERE / "lanes_timing.c"),
                        str(folder / "lanes_scalar.c"), str(folder / "lanes_vector.c"), "-lm",
                        f"-DSTEP={step.name()}", "-o", str(binary)], check=True)
        rows, run_s = [], []
        # the run's caches (jet, kernels) warm, as in a campaign's task; its steps (it may end at an event)
        steps = simulation.simulate_metrics(sc)["steps_done"]
        for _ in range(repeats):  # the kernels and the plain run in turn: the same machine state for both
            # two repeats per process, the second kept: the first finds the process, its caches and pages cold
            rows += subprocess.run([str(binary), str(folder / "inputs.bin"), "2"], check=True, capture_output=True,
                                   text=True).stdout.splitlines()[1:]
            started = time.perf_counter()
            simulation.simulate_metrics(sc)
            run_s.append(time.perf_counter() - started)
        ns = np.array([[float(v) for v in r.split()[:3]] for r in rows])
        stats = lambda a: {"median": common.median(a), "min": float(min(a)), "max": float(max(a))}  # noqa: E731
        share = np.array([n * 1e-9 * steps / s for n, s in zip(ns[:, 0], run_s)])
        lanes_ratio = ns[:, 1] / ns[:, 0]
        out["cases"][name] = {
            "variant": sc.variant, "sets": len(sets),
            "ns_per_run_step": {k: stats(ns[:, j]) for j, k in enumerate(("scalar", "avx2", "generic"))},
            "ratio_to_scalar": {k: stats(ns[:, j] / ns[:, 0]) for j, k in ((1, "avx2"), (2, "generic"))},
            "compile_cpu_s": {k: _compile_cpu_s(cc, folder / f"lanes_{k}.c", folder) for k in ("scalar", "vector")},
            "lines": {k: len((folder / f"lanes_{k}.c").read_text().splitlines()) for k in ("scalar", "vector")},
            "metrics_run": {"steps": steps, "wall_s": stats(run_s), "kernel_share": stats(share),
                            # per repeat: the loop's other work stays, the kernel's share shrinks by the ratio
                            "per_run_ratio_estimate": stats(1 - np.minimum(share, 1.0) * (1 - lanes_ratio)),
                            # the share is at most 1: a run in lanes costs at least the kernel's ratio
                            "per_run_ratio_bound": common.median(lanes_ratio)},
        }
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--out", default=str(HERE.parent / "docs" / "lanes_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    with tempfile.TemporaryDirectory() as work:
        result = measure(args.repeats, work)
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    for name, case in result["cases"].items():
        ns, r = case["ns_per_run_step"], case["ratio_to_scalar"]
        print(f"{name} ({case['variant']}): scalar {ns['scalar']['median']:.0f} ns, AVX2 lanes "
              f"{ns['avx2']['median']:.0f} ns ({r['avx2']['median']:.2f}x), baseline lanes "
              f"{ns['generic']['median']:.0f} ns ({r['generic']['median']:.2f}x) per run-step; compile "
              f"{case['compile_cpu_s']['scalar']:.1f} s scalar, {case['compile_cpu_s']['vector']:.1f} s lanes; the "
              f"kernel is {case['metrics_run']['kernel_share']['median']:.0%} of a metrics-only run: a run in lanes "
              f"costs about {case['metrics_run']['per_run_ratio_estimate']['median']:.2f} of a plain run, at least "
              f"{case['metrics_run']['per_run_ratio_bound']:.2f}")
    print(f"measured on {result['machine']['cpu']}, {result['machine']['cores']} cores, {result['machine']['date']}")


if __name__ == "__main__":
    main()
