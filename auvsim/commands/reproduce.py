"""``auvsim reproduce``: the paper's Section 5 and Appendix, claim by claim.

Runs the built-in ``paper_remedied`` scenario (the configuration chosen in
docs/study.md), the faithful exact law and the study's cases, the linear
regulator on the same scenario, and the Xu-type law of the Appendix with
corner b at 89 deg; writes Figs. 3-17, ``report.md``, ``claims.json`` and the
table of study cases (``variants.md``, ``variants.json``).
"""

from __future__ import annotations

import math
import time

import numpy as np
from tqdm import tqdm

from .. import files
from ..core import metrics
from ..core.simulation import simulate
from ..formatting import markdown_cell
from ..outputs import paper_figures
from ..scenario import load_scenario
from ..signals import references

EVENTS_OFF = {"det_threshold": 0.0, "det_sign_change": False}
#: paper_remedied -> the paper's own law (paper_exact's controller, reference start and limits).
EXACT = {"controller": {"derivatives": "exact", "position_coupling": "raw", "velocity_feedforward": "sway_heave",
                        "estimate_bounds": [math.inf] * 3, "virtual_velocity_max": math.inf},
         "reference": {"initial_blend_time": 0.0}, "limits": {"tau_max": [math.inf] * 3}}


def _merge(*changes):
    out = {}
    for change in changes:
        for section, values in change.items():
            out.setdefault(section, {}).update(values)
    return out


#: The study cases: name -> (description, changes to the built-in paper_remedied scenario).
STUDY_CASES = {
    "exact": ("exact law (docs/law.md §3, §5), no limits: the faithful paper", EXACT),
    "exact, det events off": ("same, decoupling events off", _merge(EXACT, {"events": EVENTS_OFF})),
    "exact, limits 500/100/100": ("exact law, input limits (500 N, 100 N m, 100 N m), det events off",
                                  _merge(EXACT, {"limits": {"tau_max": [500.0, 100.0, 100.0]}, "events": EVENTS_OFF})),
    "exact, limits 300/100/100": ("exact law, input limits (300 N, 100 N m, 100 N m), det events off",
                                  _merge(EXACT, {"limits": {"tau_max": [300.0, 100.0, 100.0]}, "events": EVENTS_OFF})),
    "exact, limits 500/100/100, projection": (
        "exact law, limits (500, 100, 100), estimates projected onto (1, 0.5, 0.5), det events off",
        _merge(EXACT, {"limits": {"tau_max": [500.0, 100.0, 100.0]}, "events": EVENTS_OFF,
                       "controller": {"estimate_bounds": [1.0, 0.5, 0.5]}})),
    "filtered only, limits 500/100/100": (
        "paper law with command-filtered q_d', r_d' (w = 10, zeta = 1) and nothing else, limits (500, 100, 100)",
        _merge(EXACT, {"controller": {"derivatives": "filtered", "estimate_bounds": [1.0, 0.5, 0.5]},
                       "limits": {"tau_max": [500.0, 100.0, 100.0]}})),
    "remedy, no shaped start": ("the default without the shaped start (R1)", {"reference": {"initial_blend_time": 0.0}}),
    "remedy, limits 500/100/100": ("the default with a 100 N m yaw limit", {"limits": {"tau_max": [500.0, 100.0, 100.0]}}),
    "remedy, yaw limit 160": ("the default with a 160 N m yaw limit", {"limits": {"tau_max": [500.0, 100.0, 160.0]}}),
    "remedy, no limits": ("the default without input limits", {"limits": {"tau_max": [math.inf] * 3}}),
    "remedy, filter w = 3": ("the default with a 3 rad/s command filter", {"controller": {"filter_omega": 3.0}}),
    "remedy, filter w = 50": ("the default with a 50 rad/s command filter", {"controller": {"filter_omega": 50.0}}),
    "default (paper_remedied)": ("the built-in paper_remedied scenario (docs/default_scenario.md)", {}),
}
DEFAULT = "default (paper_remedied)"
LINEAR = "default, linear regulation"

#: Appendix: corner b at 89 deg, then 90 deg corners (Figs. 16-17).
APPENDIX_HEADINGS_DEG = (180.0, 91.0, 181.0, 271.0, 181.0, 91.0)
APPENDIX_LENGTHS = (50.0, 150.0, 50.0, 150.0, 50.0, 150.0)


def appendix_reference():
    """Spiral dive, then a polyline from a whose first turn (b) is 89 deg and the others 90 deg."""
    points = [np.array(references.SECTION5_POINTS[0][1])]
    for heading, length in zip(APPENDIX_HEADINGS_DEG, APPENDIX_LENGTHS):
        h = math.radians(heading)
        points.append(points[-1] + length * np.array([math.cos(h), math.sin(h), 0.0]))
    labels = ("a", "b (89 deg)", "c", "d", "e", "f", "end")
    line = references.Waypoints(points=tuple(map(tuple, points)), speed=1.0, t_start=1000.0, labels=labels)
    spiral = references.Helix(radius=100.0, omega=0.01, climb=0.1)
    return references.Sequence(starts=(-np.inf, 1000.0), pieces=(spiral, line), corners=(("a", 1000.0),) + line.corners)


def _appendix_scenarios(base):
    """The Xu-type law (Eq. 47) on the Appendix reference.

    "xu appendix": the default scenario with Eq. (47) in place of Eq. (23)
    (same remedies, same shaped start); "xu appendix, exact": the exact Xu
    law, started on the spiral, limits (500, 100, 200), det events off.
    """
    sc = base.updated({"controller": {"virtual_rates": "eq47"}})
    shaped = references.ShapedStart(base=appendix_reference(), start=tuple(sc.initial.position),
                                    duration=sc.reference.initial_blend_time, t0=sc.integrator.t_start)
    exact = load_scenario("on_spiral").updated({
        "controller": {"virtual_rates": "eq47"}, "events": EVENTS_OFF, "limits": {"tau_max": [500.0, 100.0, 200.0]}})
    return {"xu appendix": _with_trajectory(sc, shaped),
            "xu appendix, exact": _with_trajectory(exact, appendix_reference())}


def _with_trajectory(sc, trajectory):
    from dataclasses import replace  # noqa: PLC0415

    return replace(sc, trajectory=trajectory)


def variant_row(name, description, ds, sc):
    m = metrics.compute(ds, sc)
    event = m["event"]
    return {
        "variant": name,
        "description": description,
        "outcome": "completes" if m["completed"] else f"{event['name']} at {event['time']:.2f} s",
        "corner_E_max_m": {k: v["E_max"] for k, v in m["corners"].items()},
        "theta_max_deg": m["theta_max_deg"],
        "theta_below_90_deg": m["theta_max_deg"] < 90.0,
        "decoupling_det_min": m["decoupling_det_min"],
        "peak_inputs": {k: v["peak_commanded"] for k, v in m["inputs"].items()},
        "time_at_limits_s": {k: v["time_beyond_limit_s"] for k, v in m["inputs"].items()},
        "E_max_on_spiral_after_100s": _window_max(ds, "E", 100.0, 1000.0),
    }


def _window_max(ds, name, t0, t1, absolute=True):
    t = ds["time"].values
    v = ds[name].values[(t >= t0) & (t < t1)]
    v = v[np.isfinite(v)]
    if v.size == 0:
        return None
    return float(np.max(np.abs(v) if absolute else v))


def _overshoot(ds_bio, ds_lin, axis, windows):
    """Peak |S| against peak |e| (same run), and bio against linear regulation, over windows."""
    def peak(ds, name):
        values = [_window_max(ds, name, a, b) for a, b in windows]
        values = [v for v in values if v is not None]
        return max(values) if values else None

    e_bio, s_bio, e_lin = peak(ds_bio, f"e_{axis}"), peak(ds_bio, f"S_{axis}"), peak(ds_lin, f"e_{axis}")
    return {
        "peak_abs_e_bio": e_bio, "peak_abs_S_bio": s_bio, "peak_abs_e_linear": e_lin,
        "reduction_S_vs_e": None if not e_bio else 1.0 - s_bio / e_bio,
        "reduction_bio_vs_linear": None if not e_lin else 1.0 - e_bio / e_lin,
    }


def _verdict(ok, partly=False):
    return "reproduced" if ok else ("partly" if partly else "not reproduced")


def claims(runs):
    """One record per claim of Section 5 and the Appendix (docs/claims.md)."""
    sc, ds = runs[DEFAULT]
    _, lin = runs[LINEAR]
    m = metrics.compute(ds, sc)
    right_angles = {k: m["corners"][k]["E_max"] for k in "bcdef"}
    worst = max(v for v in right_angles.values() if v is not None) if all(right_angles.values()) else None
    exact_sc, exact_ds = runs["exact"]
    exact_m = metrics.compute(exact_ds, exact_sc)
    out = []
    out.append({
        "claim": "tracks the spiral and the five right-angle corners; position error within 2 m at the corners "
                 "(Figs. 3-7)",
        "paper": "within 2 m", "ours": f"default: max E at b-f {worst:.2f} m, completes 1600 s, "
                                      f"max |theta| {m['theta_max_deg']:.1f} deg; the exact law: "
                                      f"{'completes' if exact_m['completed'] else exact_m['event']['name'] + ' at ' + format(exact_m['event']['time'], '.2f') + ' s'}",
        "verdict": _verdict(worst is not None and worst <= 2.0 and m["completed"], partly=m["completed"]),
        "evidence": "fig03-fig07, variants.md; only with the departures of docs/study.md",
    })
    t = ds["time"].values
    ends = [1050.0, 1200.0, 1250.0, 1400.0, 1450.0, 1600.0]
    before = [float(ds["E"].values[np.searchsorted(t, te - 1.0)]) for te in ends]
    yaw = []
    for _, tc in sc.trajectory.corners[1:]:
        j0, j1 = sc.trajectory.jet([tc - 1e-6])[0], sc.trajectory.jet([tc])[0]
        jump = math.degrees(math.atan2(j1[4], j1[3]) - math.atan2(j0[4], j0[3]))
        yaw.append((jump + 180) % 360 - 180)
    e_psi_peaks = [_window_max(ds, "e_psi", tc, tc + 5.0) for _, tc in sc.trajectory.corners[1:]]
    spiral = _window_max(ds, "E", 100.0, 1000.0)
    out.append({
        "claim": "E and the position errors go to (near) zero between corners; five yaw errors of +-90 deg "
                 "(Figs. 8-9)",
        "paper": "near zero; five +-90 deg", "ours": f"E on the spiral after 100 s <= {spiral:.3f} m; E 1 s before "
        f"each corner and at the end: {', '.join(f'{v:.3f}' for v in before)} m; yaw-error peaks after b-f: "
        f"{', '.join(f'{math.degrees(v):.1f}' for v in e_psi_peaks)} deg (reference turns "
        f"{', '.join(f'{v:+.0f}' for v in yaw)} deg)",
        "verdict": _verdict(max(before) < 0.1 and all(abs(abs(v) - 90) < 1e-6 for v in yaw)),
        "evidence": "fig08, fig09",
    })
    dv = {n: max(_window_max(ds, n, tc, tc + 50.0) or 0.0 for _, tc in sc.trajectory.corners[1:])
          for n in ("v", "w", "q", "r")}
    du = max(_window_max(ds, "u", tc, tc + 50.0) or 0.0 for _, tc in sc.trajectory.corners[1:])
    out.append({
        "claim": "velocities change moderately at the corners (Figs. 10-11); control inputs (Fig. 12)",
        "paper": "moderate (qualitative)", "ours": f"at the corners: max u {du:.2f} m/s, max |v| {dv['v']:.2f} m/s, "
        f"max |w| {dv['w']:.3f} m/s, max |q| {dv['q']:.2f} rad/s, max |r| {dv['r']:.2f} rad/s; inputs at their "
        f"limits {m['inputs']['tau_u']['time_beyond_limit_s']:.1f} / {m['inputs']['tau_q']['time_beyond_limit_s']:.1f}"
        f" / {m['inputs']['tau_r']['time_beyond_limit_s']:.1f} s",
        "verdict": "partly", "evidence": "fig10-fig12 (a qualitative claim; inputs saturate at the corners)",
    })
    corners = [(tc, tc + 50.0) for _, tc in sc.trajectory.corners[1:]]
    for axis, claimed, windows, where in (("u", 0.25, corners, "at the corners"),
                                          ("q", 0.28, [(995.0, 1050.0)], "spiral-to-plane transition"),
                                          ("r", 0.26, corners, "at each corner")):
        o = _overshoot(ds, lin, axis, windows)
        a, b = o["reduction_S_vs_e"], o["reduction_bio_vs_linear"]
        fmt = lambda v: "n/a" if v is None else f"{100 * v:.0f} %"  # noqa: E731
        out.append({
            "claim": f"peak reduction of the {axis}-error overshoot {where}: about {100 * claimed:.0f} % "
                     f"(Fig. {13 + 'uqr'.index(axis)})",
            "paper": f"{100 * claimed:.0f} %",
            "ours": f"peak |S_{axis}| vs peak |e_{axis}| (same run): {fmt(a)}; bio vs linear regulation (peak "
                    f"|e_{axis}|): {fmt(b)}",
            "verdict": _verdict(a is not None and abs(a - claimed) < 0.05, partly=a is not None and a > 0),
            "evidence": f"fig{13 + 'uqr'.index(axis)}, {o}",
        })
    summaries = {}
    for name in ("xu appendix", "xu appendix, exact"):
        xu_sc, xu = runs[name]
        xm = metrics.compute(xu, xu_sc)
        b_err = xm["corners"]["b (89 deg)"]["E_max"]
        end = xm["t_end"]
        outcome = "completes" if xm["completed"] else f"{xm['event']['name']} at {xm['event']['time']:.2f} s"
        summaries[name] = (b_err, end, outcome)
    b_err, end, outcome = summaries["xu appendix"]
    c_time = dict(runs["xu appendix"][0].trajectory.corners)["c"]
    passes_b = b_err is not None and b_err < 10.0 and end >= c_time
    fails_at_c = c_time <= end < c_time + 50.0
    eb, ee, oe = summaries["xu appendix, exact"]
    out.append({
        "claim": "the Xu-type law passes the 89 deg corner b, diverges at the 90 deg corners c and d; its inputs "
                 "chatter after about 1200 s (Figs. 16-17)",
        "paper": "passes b, diverges at c, d",
        "ours": f"Eq. (47) in the default scenario: max E after b {b_err:.2f} m, then {outcome} "
                f"({end - c_time:.2f} s after c); the exact Xu law from the spiral: max E after b "
                f"{'-' if eb is None else format(eb, '.2f')} m, {oe}",
        "verdict": _verdict(passes_b and fails_at_c, partly=fails_at_c or passes_b),
        "evidence": "fig16, fig17 (default scenario with Eq. 47)",
    })
    return out



def _table(rows):
    corners = list(rows[0]["corner_E_max_m"])
    head = ["variant", "outcome"] + [f"E {c} [m]" for c in corners] + ["max abs theta [deg]", "min det(I-G)",
                                                                       "peak tau (N, N m)", "time at limits [s]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    f = lambda v, p=2: "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.{p}f}"  # noqa: E731
    for r in rows:
        cells = [r["variant"], r["outcome"]] + [f(r["corner_E_max_m"][c]) for c in corners]
        cells += [f(r["theta_max_deg"], 1), f(r["decoupling_det_min"], 3),
                  " / ".join(f"{v:.3g}" for v in r["peak_inputs"].values()),
                  " / ".join(f"{v:.1f}" for v in r["time_at_limits_s"].values())]
        lines.append("| " + " | ".join(markdown_cell(c) for c in cells) + " |")
    return "\n".join(lines)


def run(outdir, progress=False):
    """Run everything and write the outputs into ``outdir``; return the claims, the study rows, the figures.

    The outputs are staged and moved into ``outdir`` together at the end
    (``auvsim.files.StagedOutputs``): an interrupted reproduction leaves the
    previous one as it was.
    """
    started = time.perf_counter()
    folder = files.check_folder(outdir)
    base = load_scenario("paper_remedied")
    scenarios = {name: (description, base.updated(changes) if changes else base)
                 for name, (description, changes) in STUDY_CASES.items()}
    scenarios[LINEAR] = ("the default with linear regulation (docs/law.md §6)",
                         base.updated({"controller": {"regulator": "linear"}}))
    scenarios.update({name: ("Appendix", sc) for name, sc in _appendix_scenarios(base).items()})
    runs, rows = {}, []
    for name, (description, sc) in tqdm(scenarios.items(), desc="reproduce", unit="run", disable=not progress):
        # the study's rows need no per-step record; the figures' runs do
        ds = simulate(sc, progress=False, record_every=10 if name in STUDY_CASES and name != DEFAULT else 1)
        runs[name] = (sc, ds)
        if description != "Appendix":
            rows.append(variant_row(name, description, ds, sc))
    found = claims(runs)
    with files.StagedOutputs(folder) as staged:
        paper_figures.write_all(runs, DEFAULT, "xu appendix", staged.path)
        files.write_text_atomic(staged.path("claims.json"), metrics.to_json(found))
        files.write_text_atomic(staged.path("variants.json"), metrics.to_json(rows))
        table = _table(rows)
        files.write_text_atomic(staged.path("variants.md"), "# Study cases\n\n" + table + "\n")
        figure_names = [n for n in staged.names if n.endswith(".png")]
        lines = ["# Reproduction of Section 5 and the Appendix", "",
                 f"Generated by `auvsim reproduce` in {time.perf_counter() - started:.0f} s. The default is the "
                 "built-in `paper_remedied` scenario (docs/default_scenario.md); the faithful exact law is the row "
                 "`exact`.", "",
                 "## Claims (docs/claims.md)", "", "| claim | paper | ours | verdict | evidence |",
                 "|---|---|---|---|---|"]
        for c in found:
            cells = (c["claim"], c["paper"], c["ours"], c["verdict"], c["evidence"].split(", {")[0])
            lines.append("| " + " | ".join(markdown_cell(x) for x in cells) + " |")
        lines += ["", "## Study cases", "", table, "", "## Figures", ""] + [f"- {n}" for n in figure_names]
        files.write_text_atomic(staged.path("report.md"), "\n".join(lines) + "\n")
        written, _ = staged.commit()
    figures = [p for p in written if p.suffix == ".png"]
    return found, rows, figures
