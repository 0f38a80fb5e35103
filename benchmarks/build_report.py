"""The build and the test suite, the last section of docs/performance.md (issue 26), from
docs/compile_performance.json (benchmarks/compile.py), docs/step_build_performance.json
(benchmarks/step_build.py) and docs/test_durations.json (benchmarks/test_durations.py) alone.

report.py appends :func:`section` to the document it renders; tests/test_performance_doc.py renders it
again from the two files and fails when the document says something else.
"""

from __future__ import annotations

import json
from pathlib import Path

#: README's two commands: the compile on two cores and pytest, at most (issue 26).
COMPILE_TARGET_S = 40.0
PYTEST_TARGET_S = 150.0
#: The label of test_durations.json that README's test command gives (pyproject's addopts), and the one
#: it is compared with.
DEFAULT_LABEL, SERIAL_LABEL = "two_workers", "serial"
#: Rows of the slowest-tests table.
SLOWEST_ROWS = 30
#: What the heaviest test files check, for the paragraph on what limits the suite.
HEAVY_FILES = {
    "tests/test_crosscheck.py": "the SymPy twin of every variant at random points, derived and lambdified per "
                                "variant",
    "tests/test_export_targets.py": "the exported controller cross-compiled for Cortex-M4F and M7, and its harness "
                                    "under qemu-aarch64 with instruction counts",
    "tests/test_export.py": "the exported controller and plant against `simulate` bit for bit",
    "tests/test_interrupts.py": "a signal at every moment of a run, of a campaign and of a tuning, in child processes",
    "tests/test_cross_target.py": "the generated step on aarch64 under qemu, bit for bit",
}
#: The kernels' run time may grow by this factor at most for a faster compile (issue 26).
RUNTIME_BOUND = 1.05


def _load(docs_dir, name):
    path = Path(docs_dir) / name
    return json.loads(path.read_text()) if path.exists() else None


def machine_text(m):
    """The machine, date and code of a measurement, as the pages name them."""
    code = f", code {m['revision']}" if m.get("revision") else ""
    load = f", load {' / '.join(f'{v:.1f}' for v in m['load'])} as it started" if m.get("load") else ""
    return f"{m['cpu']}, {m.get('cores', '?')} cores, {m['date']}{code}{load}"


def _pf(ok):
    return "**met**" if ok else "**not met**"


def _compile_lines(c):
    out = ["### The compile, file by file", "",
           f"`python benchmarks/compile.py` ({machine_text(c['machine'])}; {c['compiler']}; {c['rounds']} round(s), "
           "every file compiled alone, one after the other, with the build's flags"
           + (f" and `{' '.join(c['flags'])}`" if c.get("flags") else "") + ")."]
    compare = c.get("compare")
    head = "| file | lines | s | CPU s |"
    rule = "|---|---|---|---|"
    if compare:
        flags = " ".join(compare["flags"])
        head += f" CPU s with `{flags}` | ratio |"
        rule += "---|---|"
        other = {row["file"]: row for row in compare["files"]}
    out += ["", head, rule]
    for row in c["files"]:
        line = f"| `{row['file']}` | {row['lines']:,} | {row['median_s']:.1f} | {row['median_cpu_s']:.1f} |"
        if compare:
            o = other[row["file"]]
            line += f" {o['median_cpu_s']:.1f} | {o['median_cpu_s'] / row['median_cpu_s']:.2f} |"
        out.append(line)
    line = (f"| all {len(c['files'])} files | {c['lines']:,} | {c['total_s']:.0f} | {c['total_cpu_s']:.0f} |")
    if compare:
        line += f" {compare['total_cpu_s']:.0f} | {compare['total_cpu_s'] / c['total_cpu_s']:.2f} |"
    out += [line, ""]
    best = c["two_cores_at_best_s"]
    out.append(f"On two cores the build needs at best {best:.0f} s (half the total, or the longest file if that "
               f"is more): target {COMPILE_TARGET_S:.0f} s, {_pf(best <= COMPILE_TARGET_S)}.")
    return out


def _levers_lines(sb):
    out = ["", "### Levers on one kernel: compile time against run time and bits", "",
           f"`python benchmarks/step_build.py` ({machine_text(sb['machine'])}; {sb['compiler']}; {sb['repeats']} repeats, "
           "the builds timed in turn in one harness): the closed-loop step of a variant as the extension has it "
           "(one SX function, the four RK4 stages inlined) and as four calls of the variant's rhs (each stage "
           "compiled once), with other flags. *ratio*: ns per step over the extension's build, median of the "
           "per-repeat ratios; *differing*: of 2,000 random inputs, those whose outputs are not the extension's "
           "bits.", "",
           "| variant | build | flags | lines | compile, CPU s | ns per step | ratio | differing |",
           "|---|---|---|---|---|---|---|---|"]
    for variant, v in sb["variants"].items():
        for name, row in v["builds"].items():
            out.append(f"| `{variant}` | {row['shape']} | `{' '.join(row['flags'])}` | {row['lines']:,} | "
                       f"{row['compile_cpu_s']:.2f} | {row['median_ns_per_step']:.0f} | "
                       f"{row['ratio_to_extension']:.2f} | {row['differing_inputs_of_2000']} |")
    return out


def _limits_lines(c, sb):
    """What the measurements say limits the compile target, every number computed from the two files."""
    total = c["total_cpu_s"]
    sens = [r for r in c["files"] if r["file"].startswith("generated/auvsim_sensitivity_")]
    fins = [r for r in sens if "remus100_fins" in r["file"]]
    sens_cpu, fins_cpu = sum(r["median_cpu_s"] for r in sens), sum(r["median_cpu_s"] for r in fins)
    rest = max((total - sens_cpu) / 2, max(r["median_cpu_s"] for r in c["files"] if r not in sens))
    out = ["", "### What limits the compile", "",
           f"- The {len(sens)} files of forward-sensitivity and tangent kernels (the tuning's exact gradients) are "
           f"{sens_cpu:.0f} s of the {total:.0f} s of CPU ({sens_cpu / total:.0%}); the REMUS 100's fin variants "
           f"alone {fins_cpu:.0f} s ({fins_cpu / total:.0%}). Without any of them the two cores would need at "
           f"best {rest:.0f} s of CPU each: {'within' if rest <= COMPILE_TARGET_S else 'above'} the "
           f"{COMPILE_TARGET_S:.0f} s target."]
    compare = c.get("compare")
    if compare:
        out.append(f"- `{' '.join(compare['flags'])}` (another strategy of GCC's register allocator) changes the "
                   f"total CPU by a factor {compare['total_cpu_s'] / total:.2f}.")
    if sb is not None:
        for variant, v in sb["variants"].items():
            ref = next(iter(v["builds"].values()))
            parts, kept = [], []
            for name, row in list(v["builds"].items())[1:]:
                compile_ratio = row["compile_cpu_s"] / ref["compile_cpu_s"]
                ok = row["ratio_to_extension"] <= RUNTIME_BOUND and row["differing_inputs_of_2000"] == 0
                parts.append(f"`{name}` compiles in {compile_ratio:.2f} of the time and runs at "
                             f"{row['ratio_to_extension']:.2f}" + (f", {row['differing_inputs_of_2000']} inputs "
                                                                   "with other bits" if row["differing_inputs_of_2000"]
                                                                   else ""))
                if ok:
                    kept.append((compile_ratio, name))
            verdict = (f"within the {RUNTIME_BOUND - 1:.0%} bound and the same bits: "
                       + ", ".join(f"`{n}` ({r:.2f})" for r, n in sorted(kept))) if kept else (
                f"none keeps both the run time within {RUNTIME_BOUND - 1:.0%} and the bits")
            out.append(f"- `{variant}`: " + "; ".join(parts) + f". {verdict[0].upper() + verdict[1:]}.")
        names = [list(v["builds"])[1:] for v in sb["variants"].values()]
        common = [n for n in names[0] if all(n in other for other in names[1:])]
        good = [n for n in common if all(v["builds"][n]["ratio_to_extension"] <= RUNTIME_BOUND
                                         and v["builds"][n]["differing_inputs_of_2000"] == 0
                                         for v in sb["variants"].values())]
        out.append("- A build's flags are every variant's: a lever counts where it holds on each variant measured. "
                   + (f"Those that do: {', '.join(f'`{n}`' for n in good)}." if good else "None does.")
                   + " Compile times here are one sample each.")
    out += ["", "What would meet it changes what the build holds, not how it is compiled: fewer kernels (the fin "
            "variants' sensitivities built only for the variants a user tunes, or at first use), or a derivation "
            "that gives smaller expressions. Both are decisions about features and stay open (issue 26)."]
    return out


def _tests_lines(t):
    out = ["", "### The test suite", ""]
    labels = [label for label in (SERIAL_LABEL, DEFAULT_LABEL) if label in t]
    out += ["| run | command | wall time | summed test time | tests | load at start / end | machine |",
            "|---|---|---|---|---|---|---|"]
    for label in labels:
        r = t[label]
        shown = [a for a in r["command"][3:] if not a.startswith("--junitxml=")]  # a temporary file's name
        out.append(f"| {label} | `{' '.join(shown)}` | {r['wall_s']:.0f} s | {r['summed_test_s']:.0f} s | "
                   f"{r['summary_line'].strip('= ')} | {r['load_average_at_start']:.1f} / "
                   f"{r['load_average_at_end']:.1f} | {machine_text(r['machine'])} |")
    for label in labels:
        failed = t[label].get("failed")
        if failed is None:
            out += ["", f"`{label}`: its failed tests were not recorded (an older benchmarks/test_durations.py)."]
        elif failed:
            out += ["", f"`{label}` failed: " + "; ".join(f"`{node}` ({(message.splitlines() or [''])[0][:160]})"
                                                         for node, message in failed) + "."]
    if DEFAULT_LABEL in t:
        wall = t[DEFAULT_LABEL]["wall_s"]
        out += ["", f"README's test command runs pytest as `{DEFAULT_LABEL}` does (pyproject.toml's addopts): "
                f"{wall:.0f} s of pytest against the target of {PYTEST_TARGET_S:.0f} s, {_pf(wall <= PYTEST_TARGET_S)}."]
    if SERIAL_LABEL in t:
        serial = t[SERIAL_LABEL]
        files = sorted(serial["per_file_s"].items(), key=lambda kv: -kv[1])
        top = files[:5]
        top_s = sum(s for _, s in top)
        out += ["", f"What limits it: the tests' own work is {serial['summed_test_s']:.0f} s in one process, so two "
                f"workers need at best {serial['summed_test_s'] / 2:.0f} s; "
                f"{PYTEST_TARGET_S:.0f} s on two cores allows {2 * PYTEST_TARGET_S:.0f} s of it. Five files hold "
                f"{top_s:.0f} s ({top_s / serial['summed_test_s']:.0%}): "
                + ", ".join(f"`{name.removeprefix('tests/')}` {s:.0f} s"
                            + (f" ({HEAVY_FILES[name]})" if name in HEAVY_FILES else "") for name, s in top)
                + "."]
    if SERIAL_LABEL in t:
        serial = t[SERIAL_LABEL]
        others = {label: dict(map(tuple, t[label]["slowest"])) for label in labels if label != SERIAL_LABEL}
        head = "| test (serial's slowest) | serial, s |" + "".join(f" {label}, s |" for label in others)
        out += ["", head, "|---|---|" + "---|" * len(others)]
        for node, seconds in serial["slowest"][:SLOWEST_ROWS]:
            cells = "".join(f" {others[label][node]:.1f} |" if node in others[label] else " (not among its "
                            f"{len(t[label]['slowest'])} slowest) |" for label in others)
            out.append(f"| `{node}` | {seconds:.1f} |{cells}")
        out += ["", "Setup, call and teardown summed per test (pytest's JUnit report); the numbers of one run on a "
                "shared machine, not a bound."]
    return out


def section(docs_dir):
    """The lines of the section, or none where neither file exists."""
    c = _load(docs_dir, "compile_performance.json")
    t = _load(docs_dir, "test_durations.json")
    sb = _load(docs_dir, "step_build_performance.json")
    if c is None and t is None and sb is None:
        return []
    out = ["", "## The build and the test suite", "",
           "What README's two commands spend (issue 26): the compile of the generated C, which each of them does "
           "once, and the test suite. Rendered from `docs/compile_performance.json` "
           "(`python benchmarks/compile.py`), `docs/step_build_performance.json` (`python benchmarks/step_build.py`) "
           "and `docs/test_durations.json` (`python benchmarks/test_durations.py`) alone.", ""]
    if c is not None:
        out += _compile_lines(c)
    if sb is not None:
        out += _levers_lines(sb)
    if c is not None:
        out += _limits_lines(c, sb)
    if t is not None:
        out += _tests_lines(t)
    return out + [""]
