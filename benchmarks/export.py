"""What the exported controller's step costs on this machine (docs/export.md §6).

    python benchmarks/export.py [--rounds 7] [--out docs/export_performance.json]

Exports ``paper_remedied`` (``auvsim export``), builds ``benchmarks/export_timing.c`` on the library with the
Makefile's flags, and in each round, in an order that rotates, runs: the C timing driver over the 1600 s horizon
(the closed loop of ``auvsim_controller_step`` and ``auvsim_plant_step``, then the controller's steps alone on
that loop's measurements), and a metrics-only run of the same scenario in the simulation's loop
(``auvsim.core.simulation.simulate_metrics``: the generated closed-loop step, the law evaluated at every RK4
stage, with the monitor). The ratios are taken within each round. A measurement, not a test.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common

import auvsim
from auvsim import files
from auvsim.core import simulation
from auvsim.export import write_library

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
import export_harness  # noqa: E402  (the harness's input file, shared with the tests)


def measure(rounds, work):
    sc = auvsim.load_scenario("paper_remedied")
    folder = Path(work) / "export"
    write_library(sc, folder)
    info = json.loads((folder / "export.json").read_text())
    seen = [e["position"] for e in info["controller"]["measurement"]]
    if [e["position"] for e in info["plant"]["state"]][:len(seen)] != seen:
        raise SystemExit("the timing driver reads the measurement as the plant state's first entries")
    cc = export_harness.host_compiler()
    subprocess.run(["make", f"CC={cc}"], cwd=folder, check=True, capture_output=True)
    driver = Path(work) / "export_timing"
    subprocess.run([cc, "-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-I", str(folder / "include"),
                    str(HERE / "export_timing.c"), "-L", str(folder), "-lauvsim_controller", "-lauvsim_plant", "-lm",
                    "-o", str(driver)], check=True)
    inputs = export_harness.write_inputs(sc, info, Path(work) / "inputs.bin", 1, sc.integrator.steps)
    n = sc.integrator.steps

    def exported():
        out = subprocess.run([str(driver), str(inputs), "1"], check=True, capture_output=True, text=True).stdout
        loop, alone = out.split()[:2]
        return float(loop), float(alone)

    def in_loop():
        started = time.perf_counter()
        simulation.simulate_metrics(sc)
        return 1e9 * (time.perf_counter() - started) / n

    exported(), in_loop()  # warm: the files cached, the extension loaded, the reference jet cached
    times = {"exported": [], "loop": []}
    tasks = [("exported", exported), ("loop", in_loop)]
    for k in range(rounds):
        for name, task in tasks[k % 2:] + tasks[:k % 2]:
            times[name].append(task())
    closed = [a for a, _ in times["exported"]]
    alone = [b for _, b in times["exported"]]
    ratio = [b / c for (_, b), c in zip(times["exported"], times["loop"])]
    return {
        "machine": common.machine(), "rounds": rounds, "scenario": sc.name, "steps": n,
        "compiler": subprocess.run([cc, "--version"], capture_output=True, text=True).stdout.splitlines()[0],
        "ns_per_controller_step": {"median": common.median(alone), "min": min(alone), "max": max(alone)},
        "ns_per_exported_closed_loop_step": {"median": common.median(closed), "min": min(closed), "max": max(closed)},
        "ns_per_simulation_loop_step": {"median": common.median(times["loop"]), "min": min(times["loop"]),
                                        "max": max(times["loop"])},
        "ratio_controller_step_to_loop_step": {"median": common.median(ratio), "min": min(ratio),
                                               "max": max(ratio)},
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--out", default=str(HERE.parent / "docs" / "export_performance.json"))
    args = parser.parse_args(argv)
    if not Path(args.out).parent.is_dir():  # checked before the work, not after it
        parser.error(f"--out {args.out}: no folder {Path(args.out).parent}")
    with tempfile.TemporaryDirectory() as work:
        result = measure(args.rounds, work)
    files.write_text_atomic(Path(args.out), json.dumps(result, indent=1) + "\n")
    for key in ("ns_per_controller_step", "ns_per_exported_closed_loop_step", "ns_per_simulation_loop_step",
                "ratio_controller_step_to_loop_step"):
        r = result[key]
        print(f"{key}: median {r['median']:.3f} (min {r['min']:.3f}, max {r['max']:.3f})")
    print(f"measured on {result['machine']['cpu']}, {result['machine']['cores']} cores, {result['machine']['date']}, "
          f"{result['rounds']} rounds")


if __name__ == "__main__":
    main()
