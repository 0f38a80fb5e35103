"""What every benchmark script shares: the benchmark scenario and small helpers."""

from __future__ import annotations

import statistics

import auvsim

#: Time step and horizon of the benchmark: 1600 s at h = 0.01 s.
H = 0.01
T_FINAL = 1600.0
N_FULL = 160_000

#: The brief's start: on the spiral at its design speed, singularity events off.
SPIRAL_START = {
    "initial": {"position": [0.0, 100.0, 0.0], "velocity": [1.0, 0.0, 0.0, 0.0, 0.0],
                "attitude_deg": [-5.710593137499643, 0.0]},
    "events": {"det_threshold": 0.0, "det_sign_change": False},
}

#: The benchmark scenario: the paper scenario with the exact law (vehicle, exact corrected law,
#: bio regulator, gains, disturbance, no limits, h, 1600 s) started on the
#: spiral, with the reference the paper's spiral dive itself (helix R = 100 m,
#: omega = 0.01 rad/s, climb 0.1 m/s) over the whole horizon: with the paper's
#: corners the vehicle pitches past 85 deg at a corner for every input-limit
#: setting tried (run.py records the attempts in docs/performance.json).
SCENARIO_CHANGES = {**SPIRAL_START, "reference": {"type": "helix"}}

#: Settings tried with the paper's own reference (spiral, then corners a-f).
CORNER_ATTEMPTS = {
    "no limits": {},
    "tau_max 500/100/100": {"limits": {"tau_max": [500.0, 100.0, 100.0]}},
    "tau_max 200/50/50": {"limits": {"tau_max": [200.0, 50.0, 50.0]}},
    "tau_max 1000/200/200": {"limits": {"tau_max": [1000.0, 200.0, 200.0]}},
    "tau_max 500/100/100, linear regulator": {"limits": {"tau_max": [500.0, 100.0, 100.0]},
                                              "controller": {"regulator": "linear"}},
}


def base_name():
    """The built-in scenario with the paper's exact law: "paper_exact" where the default
    "paper" scenario has become the remedied law (docs/study.md), else "paper"."""
    from auvsim.scenario import builtin_names  # noqa: PLC0415

    return "paper_exact" if "paper_exact" in builtin_names() else "paper"


def scenario(extra=None):
    sc = auvsim.load_scenario(base_name()).updated(SCENARIO_CHANGES)
    return sc.updated(extra) if extra else sc


def corner_scenario(extra):
    sc = auvsim.load_scenario(base_name()).updated(SPIRAL_START)
    return sc.updated(extra) if extra else sc


def default_scenario():
    """The built-in "paper" scenario exactly as shipped (whatever law it uses)."""
    return auvsim.load_scenario("paper")


def batch_scenarios(n, t_final=T_FINAL):
    """n scenarios with different parameters (gains, disturbance, vehicle mass) on the same track."""
    out = []
    for i in range(n):
        out.append(scenario({
            "controller": {"k": [2.0 * (1 + 0.05 * i), 0.5 * (1 + 0.03 * i), 1.0, 0.5, 0.5]},
            "disturbance": {"constant": [0.5 * (1 + 0.1 * i), 0.0, 0.0, 0.1, 0.1 * (1 - 0.05 * i)]},
            "vehicle": {"m11": 215.0 * (1 + 0.01 * i)},
            "integrator": {"t_final": t_final},
        }))
    return out


def median(values):
    return statistics.median(values)


def spread(values):
    """(min, max) of a list, for the tables."""
    return min(values), max(values)
