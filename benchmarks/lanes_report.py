"""Runs in SIMD lanes (issue 26), a section of docs/performance.md, from docs/lanes_performance.json
(benchmarks/lanes.py: the kernels) and docs/lanes_runs_performance.json (benchmarks/lanes_runs.py: the batch path
in campaigns) alone.

report.py appends :func:`section` to the document it renders; tests/test_performance_doc.py renders it again
from the file and fails when the document says something else.
"""

from __future__ import annotations

import json
from pathlib import Path

from build_report import machine_text as _machine

#: A campaign's run in lanes at most this fraction of one plain metrics-only run (issue 26).
PER_RUN_TARGET = 0.5
#: The 1000-run robustness campaign on two cores at most this long, s (issue 26, on the machine where one run
#: takes 0.24 s).
CAMPAIGN_TARGET_S = 60.0


def section(docs_dir):
    """The lines of the section, or none where the file does not exist."""
    path = Path(docs_dir) / "lanes_performance.json"
    if not path.exists():
        return []
    d = json.loads(path.read_text())
    out = ["", "## Runs in SIMD lanes", "",
           "derivation/lanes_c.py writes a variant's closed-loop RK4 step as C on vectors of 4 doubles, one run per "
           "lane (AVX2; the baseline build in two passes of 2), every lane the scalar kernel's bits "
           "(tests/test_lanes.py: 160 input sets per variant, a 1-ulp change fails it). Arithmetic, comparisons, "
           "selections and the square root (exactly rounded) are vector instructions, and so are fmax and fmin, "
           "written as the C library's selections (the kernels are compiled with -fno-builtin-fmax/-fmin, so that "
           "GCC neither swaps nor merges their operands: C leaves fmax(+0, -0) and the NaN of two NaNs "
           "unspecified, and a test holds both forms on signed zeros, infinities and NaNs). The C library's "
           "transcendental functions (sin, cos, atan, atan2, exp, pow) are called lane by lane: no vector libm "
           "gives the scalar one's bits, and a correctly rounded libm would change every stored reference. "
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
        out += ["", "What the batch path over these kernels can give a campaign's run: the kernel's share of a "
                "metrics-only run of the scenario in the simulation's loop (the scalar kernel's ns per step times "
                "the steps the run made, over the run's wall time; runs and kernels timed in turn, per repeat: "
                "median and range, above 100 % where the two timings' noise on this shared machine puts it), the "
                "per-run cost in lanes that gives (1 - share x (1 - ratio) per repeat, the share at most 1: the "
                "loop's own work, the exogenous rows and the monitor, do not shrink), and its lower bound, the "
                "lanes' ratio itself (a run cannot gain more than its kernel); and the compiler's CPU time for the "
                "kernel's C, scalar and in lanes (each file alone, the extension's flags: what the lanes add to the "
                "extension's build; one sample each):", "",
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
            text = (f"The robustness campaign runs `paper_remedied`: by its kernel, a run of it in lanes costs "
                    f"about {m['per_run_ratio_estimate']['median']:.2f} of a plain run and at least "
                    f"{m['per_run_ratio_bound']:.2f} (the target of {PER_RUN_TARGET}: {_verdict(m)}; the batch path "
                    "measured: below). ")
        added = sum(c["compile_cpu_s"]["vector"] for c in with_run.values())
        text += (f"The lanes run the arithmetic 4 wide and call the C library's transcendental functions lane by "
                 f"lane, as the scalar code calls them (their bits). The lanes of these {len(with_run)} variants add "
                 f"{added:.0f} s of compiler CPU to the build")
        build = Path(docs_dir) / "compile_performance.json"
        if build.exists():
            c = json.loads(build.read_text())
            text += (f", whose {c['total_cpu_s']:.0f} s of CPU need at best {c['two_cores_at_best_s']:.0f} s on two "
                     "cores (the section on the build below)")
        out += ["", text + "."]
    out += _batch(Path(docs_dir) / "lanes_runs_performance.json")
    return out


def _batch(path):
    """The batch path's measurement (benchmarks/lanes_runs.py), or nothing where it has not been made."""
    if not path.exists():
        return []
    d = json.loads(path.read_text())
    single, one, ratio = d["single_run_s"]["median"], d["one_core"], d["campaign_ratio"]
    per_run = d["campaign_per_run_over_single"]
    walls = d["campaign_s"]
    met = lambda ok: "met" if ok else "**not met**"  # noqa: E731
    out = ["", "### The batch path", "",
           "auvsim.core.lanes runs a metrics-only campaign's runs 4 at a time through one lanes step (the C loop "
           "`rollout_lanes`, auvsim/core/_lanes_loop.h): each lane has its own state, parameters, hold, exogenous "
           "rows, sensors, events and monitor, the call returns when any lane's run ends, and the lane takes the "
           "task's next run; every run's metrics are those of the run alone, bit for bit "
           "(tests/test_lanes_runs.py). "
           f"`python benchmarks/lanes_runs.py` ({_machine(d['machine'])}; the `{d['lanes_build']}` build), on "
           f"`{d['campaign']}` ({d['campaign_runs']:,} runs of paper_remedied, {d['runs_per_task']} per task): one "
           f"plain metrics-only run of its base takes {single:.3f} s here (median of 5); its first {d['runs']} runs "
           f"one after the other and in lanes on one core, in turn, {d['repeats']} times; the whole campaign on "
           f"{d['workers']} worker threads, in lanes and one by one (`lanes=False`), in turn "
           f"({len(walls['lanes']['all'])} time{'s' if len(walls['lanes']['all']) > 1 else ''}):", "",
           "| measurement | one by one, s | in lanes, s | ratio | per run in lanes / one plain run | target |",
           "|---|---|---|---|---|---|",
           f"| {d['runs']} runs, one core | {one['alone_s']['median']:.2f} | {one['lanes_s']['median']:.2f} | "
           f"{one['ratio']['median']:.2f} ({one['ratio']['min']:.2f}-{one['ratio']['max']:.2f}) | "
           f"{one['per_run_over_single']['median']:.2f} | per run {PER_RUN_TARGET}: "
           f"{met(one['per_run_over_single']['median'] <= PER_RUN_TARGET)} |",
           f"| {d['campaign_runs']:,}-run campaign, {d['workers']} threads | {walls['alone']['median']:.1f} | "
           f"{walls['lanes']['median']:.1f} | {ratio['median']:.2f} ({ratio['min']:.2f}-{ratio['max']:.2f}) | "
           f"{per_run['lanes']:.2f} (one by one {per_run['alone']:.2f}) | {CAMPAIGN_TARGET_S:.0f} s: "
           f"{met(walls['lanes']['median'] <= CAMPAIGN_TARGET_S)} |"]
    if d.get("load_at_end"):
        out += ["", f"The load averages were {' / '.join(f'{v:.1f}' for v in d['load_at_end'])} at the end "
                "(1, 5, 15 minutes): on this shared machine other work (another engineer's tests, a helper's "
                "builds) takes cores, and it slows the two sides of a pair unequally; the ratios are taken pair by "
                "pair."]
    alone_each = one["alone_s"]["median"] / d["runs"]
    out += ["", "The ratios are the figures to read: each is taken within a pair timed in turn. The per-run columns "
            f"divide by the one plain run timed at the start ({single:.3f} s), while the {d['runs']} runs one by "
            f"one took {alone_each:.3f} s each (median): the campaign's runs differ from its base (events end "
            "some early), and this machine's speed drifts between minutes. The campaign's per-run figure is its "
            "wall time x the workers / the runs. The issue's campaign target is stated for a machine where one "
            f"run takes 0.24 s; here the one plain run took {single:.3f} s.",
            "", "Multi-condition tuning (`auvsim tune --conditions`) does not run in lanes: every evaluation of its "
            "objective needs the gradient of every condition's run, whose tangent kernels already fill the 4 lanes "
            "of a vector with directions (docs/tuning.md); runs in lanes there would need the sensitivity loops "
            "over runs x directions, which are not built. The variants without a lanes step "
            "(derivation/lanes_c.py LANES_VARIANTS), runs with a navigation filter and campaigns that keep "
            "trajectories run one by one as before."]
    return out


def _verdict(m):
    """The target against what the kernels allow (what the batch path gives is measured in its own table)."""
    if m["per_run_ratio_bound"] > PER_RUN_TARGET:
        return "out of reach of the kernel"
    if m["per_run_ratio_estimate"]["median"] <= PER_RUN_TARGET:
        return "within reach"
    return "out of reach with the loop's other work"
