"""Runs in SIMD lanes (issue 26), a section of docs/performance.md, from docs/lanes_performance.json
(benchmarks/lanes.py) alone.

report.py appends :func:`section` to the document it renders; tests/test_performance_doc.py renders it again
from the file and fails when the document says something else.
"""

from __future__ import annotations

import json
from pathlib import Path

#: A campaign's run in lanes at most this fraction of one plain metrics-only run (issue 26).
PER_RUN_TARGET = 0.5


def _machine(m):
    return f"{m['cpu']}, {m.get('cores', '?')} cores, {m['date']}"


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
        out += ["", "What a batch loop over these kernels could give a campaign's run, at best: the kernel's share of a "
                "metrics-only run of the scenario in the simulation's loop (the scalar kernel's ns per step times "
                "the steps the run made, over the run's wall time, runs and kernels timed in turn: per repeat, median and range, where above 100 % "
                "is the noise between the two timings on this shared machine; and of the two timings' minima, the "
                "least disturbed), the per-run cost that the minima's share allows with the lanes' median ratio "
                "(1 - share x (1 - ratio), the share at most 1; the loop's own work, the exogenous rows and the "
                "monitor, do not shrink), and the compiler's CPU time for the kernel's C, scalar and "
                "in lanes (each file alone, the extension's flags: what generating the lanes into the extension "
                "would add to its build):", "",
                "| case | run, s | steps | kernel share per repeat | of the minima | per-run cost in lanes, at best | target | compile scalar, "
                "CPU s | compile lanes, CPU s | lines scalar / lanes |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for name, c in with_run.items():
            m = c["metrics_run"]
            best = m["per_run_ratio_at_best"]
            out.append(f"| {name} | {m['wall_s']['median']:.3f} | {m['steps']:,} | "
                       f"{m['kernel_share']['median']:.0%} ({m['kernel_share']['min']:.0%}-{m['kernel_share']['max']:.0%}) | "
                       f"{m['kernel_share_of_minima']:.0%} | {best:.2f} | {PER_RUN_TARGET} "
                       f"{'**met**' if best <= PER_RUN_TARGET else '**not met**'} | "
                       f"{c['compile_cpu_s']['scalar']:.1f} | {c['compile_cpu_s']['vector']:.1f} | "
                       f"{c['lines']['scalar']:,} / {c['lines']['vector']:,} |")
        best = min(c["metrics_run"]["per_run_ratio_at_best"] for c in with_run.values())
        added = sum(c["compile_cpu_s"]["vector"] for c in with_run.values())
        text = ""
        if "paper_remedied" in with_run:
            paper = with_run["paper_remedied"]["metrics_run"]["per_run_ratio_at_best"]
            text = (f"The robustness campaign runs `paper_remedied`: a run of it in lanes costs at best {paper:.2f} of a "
                    f"plain run, against the target of {PER_RUN_TARGET}, "
                    f"{'**met**' if paper <= PER_RUN_TARGET else '**not met**'}. ")
        text += (f"The best case here costs {best:.2f}: the kernel's library calls stay scalar, lane by lane. "
                 f"Generating the lanes for these {len(with_run)} variants would add {added:.0f} s of compiler CPU to "
                 "a build that is already above its target (the section on the build below).")
        out += ["", text]
    return out
