"""Runs in SIMD lanes (issue 26), a section of docs/performance.md, from docs/lanes_performance.json
(benchmarks/lanes.py) alone.

report.py appends :func:`section` to the document it renders; tests/test_performance_doc.py renders it again
from the file and fails when the document says something else.
"""

from __future__ import annotations

import json
from pathlib import Path

from build_report import machine_text as _machine

#: A campaign's run in lanes at most this fraction of one plain metrics-only run (issue 26).
PER_RUN_TARGET = 0.5


def section(docs_dir):
    """The lines of the section, or none where the file does not exist."""
    path = Path(docs_dir) / "lanes_performance.json"
    if not path.exists():
        return []
    d = json.loads(path.read_text())
    out = ["", "## Runs in SIMD lanes", "",
           "derivation/lanes_c.py writes a variant's closed-loop RK4 step as C on vectors of 4 doubles, one run per "
           "lane (AVX2; the baseline build in two passes of 2), every lane the scalar kernel's bits "
           "(tests/test_lanes.py: 160 input sets per variant, a 1-ulp change fails it). The C library's functions "
           "(sin, cos, atan2, exp, pow, sqrt where CasADi calls it) are called lane by lane: no vector libm gives "
           "the scalar one's bits, and a correctly rounded libm would change every stored reference. "
           f"`python benchmarks/lanes.py` ({_machine(d['machine'])}; {d['compiler']}; `{d['flags']}`; "
           f"{d['repeats']} repeats), ns per run and step, medians, the ratios taken within each repeat:", "",
           "| case | variant | scalar | AVX2 lanes | ratio | baseline lanes | ratio |",
           "|---|---|---|---|---|---|---|"]
    cases = d["cases"]
    for name, c in cases.items():
        ns, r = c["ns_per_run_step"], c["ratio_to_scalar"]
        out.append(f"| {name} | `{c['variant']}` | {ns['scalar']['median']:.0f} | {ns['avx2']['median']:.0f} | "
                   f"{r['avx2']['median']:.2f} ({r['avx2']['min']:.2f}-{r['avx2']['max']:.2f}) | "
                   f"{ns['generic']['median']:.0f} | {r['generic']['median']:.2f} |")
    with_run = {n: c for n, c in cases.items() if "metrics_run" in c}
    if with_run:
        out += ["", "What a batch loop over these kernels could give a campaign's run: the kernel's share of a "
                "metrics-only run of the scenario in the simulation's loop (the scalar kernel's ns per step times "
                "the steps the run made, over the run's wall time; runs and kernels timed in turn, per repeat: "
                "median and range, above 100 % where the two timings' noise on this shared machine puts it), the "
                "per-run cost in lanes that gives (1 - share x (1 - ratio) per repeat, the share at most 1: the "
                "loop's own work, the exogenous rows and the monitor, do not shrink), and its lower bound, the "
                "lanes' ratio itself (a run cannot gain more than its kernel); and the compiler's CPU time for the "
                "kernel's C, scalar and in lanes (each file alone, the extension's flags: what generating the lanes "
                "into the extension would add to its build; one sample each):", "",
                "| case | run, s | steps | kernel share | per-run cost in lanes | at least | target | compile scalar, "
                "CPU s | compile lanes, CPU s | lines scalar / lanes |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for name, c in with_run.items():
            m = c["metrics_run"]
            share, cost, bound = m["kernel_share"], m["per_run_ratio_estimate"], m["per_run_ratio_bound"]
            out.append(f"| {name} | {m['wall_s']['median']:.3f} | {m['steps']:,} | "
                       f"{share['median']:.0%} ({share['min']:.0%}-{share['max']:.0%}) | "
                       f"{cost['median']:.2f} ({cost['min']:.2f}-{cost['max']:.2f}) | {bound:.2f} | "
                       f"{PER_RUN_TARGET}: {_verdict(m)} | "
                       f"{c['compile_cpu_s']['scalar']:.1f} | {c['compile_cpu_s']['vector']:.1f} | "
                       f"{c['lines']['scalar']:,} / {c['lines']['vector']:,} |")
        text = ""
        if "paper_remedied" in with_run:
            m = with_run["paper_remedied"]["metrics_run"]
            text = (f"The robustness campaign runs `paper_remedied`: a run of it in lanes would cost about "
                    f"{m['per_run_ratio_estimate']['median']:.2f} of a plain run and at least "
                    f"{m['per_run_ratio_bound']:.2f}, against the target of {PER_RUN_TARGET}: "
                    f"{_verdict(m)}. ")
        added = sum(c["compile_cpu_s"]["vector"] for c in with_run.values())
        text += (f"The lanes run the arithmetic 4 wide and call the C library's functions lane by lane, as the "
                 f"scalar code calls them (their bits). Generating the lanes of these {len(with_run)} variants would "
                 f"add {added:.0f} s of compiler CPU to the build")
        build = Path(docs_dir) / "compile_performance.json"
        if build.exists():
            c = json.loads(build.read_text())
            text += (f", whose {c['total_cpu_s']:.0f} s of CPU need at best {c['two_cores_at_best_s']:.0f} s on two "
                     "cores (the section on the build below)")
        out += ["", text + "."]
    return out


def _verdict(m):
    """The target against what the kernels allow: a batch loop over them is not built, so nothing is met."""
    if m["per_run_ratio_bound"] > PER_RUN_TARGET:
        return "**not met**, out of reach of the kernel"
    if m["per_run_ratio_estimate"]["median"] <= PER_RUN_TARGET:
        return "within reach (no batch loop is built)"
    return "**not met** with the loop's other work"
