"""The navigation filter replayed over a recorded run (docs/navigation.md §4).

The EKF of ``derivation/navigation.py`` (its CasADi functions, in-process) is run on the measurements
that a run with ``[sensors]`` on recorded (the filter's raw record ``raw_*`` where the filter was in the
loop, else ``meas_*``, the held samples its controller read), and compared with the run's true state. This is the reference the compiled filter is to be
held to, and the harness of its consistency checks: normalised estimation error squared (NEES) and
normalised innovations squared (NIS) against their chi-square bands (Bar-Shalom, Li and Kirubarajan
2001, Estimation with Applications to Tracking and Navigation, §5.4).

The filter steps at the greatest common divisor of the sensors' sample periods (the gyros' 20 Hz with
the defaults): at each instant it predicts from the last one, with the gyros' samples of the two instants
as its input, then updates with the sample of every sensor sampled at that instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..exceptions import ArgumentError
from ..signals.environment import SENSOR_GROUPS
from .noise import UPDATES, NoiseModel, gates, noise_model  # noqa: F401  (NoiseModel: the replay's API)

#: The states NEES is computed over: those the updates measure, whose truth the run records (the first eight
#: of derivation.navigation.NAV_STATES).
KINEMATIC = tuple(name for names in UPDATES.values() for name in names)


def default_noise(sensors, velocity_walk=0.5):
    """:func:`auvsim.navigation.noise.noise_model` of ``[sensors]`` with the given velocity walk."""
    return noise_model(sensors, velocity_walk=velocity_walk)


def without_bias_states(noise, sensors):
    """``noise`` as a filter that does not model the sensors' biases: the bias states held at 0 (no initial
    variance, no noise) and each bias's variance added to its measurement's (docs/navigation.md §4's first
    measurement, kept to show what it cost)."""
    from derivation.layout import NAV_NOISE, NAV_STATES  # noqa: PLC0415

    measured = set(KINEMATIC)  # the biases of the measured states; the gyros' stay
    Qc = np.array([0.0 if n.startswith("w_b") and n[3:] in measured else q for n, q in zip(NAV_NOISE, noise.Qc)])
    P0 = np.array([0.0 if n.startswith("b_") and n[2:] in measured else v for n, v in zip(NAV_STATES, noise.P0)])
    R = {g: noise.R[g] + np.array(getattr(sensors, f"{g}_bias_std")) ** 2 for g in noise.R}
    return NoiseModel(Qc=Qc, R=R, P0=P0, decay=noise.decay, gate_probability=noise.gate_probability, fused=noise.fused)


@lru_cache(maxsize=2)
def _ekf(process="kinematic"):
    from derivation import navigation  # noqa: PLC0415

    return navigation.build_ekf(navigation.kinematic_model() if process == "kinematic" else navigation.model_aided_model())


@dataclass
class Replay:
    """The filter over a run: ``time`` (its instants), ``estimate`` and ``truth`` (len(time) x the filter's states,
    and x :data:`KINEMATIC`),
    ``P_diag``, ``nees`` (over :data:`KINEMATIC`), and per update group ``nis``, ``accepted`` and ``update_time``."""

    time: np.ndarray
    estimate: np.ndarray
    truth: np.ndarray
    P_diag: np.ndarray
    nees: np.ndarray
    nis: dict
    accepted: dict
    update_time: dict


def replay(ds, sc, noise=None, gyro="linear"):
    """Run the filter over the recorded run ``ds`` of scenario ``sc`` (recorded every step, ``[sensors]`` on).

    ``gyro``: how the prediction integrates the gyros' samples: ``"linear"`` (the filter's, a straight line
    between the samples of two instants) or ``"held"`` (the first sample held over the step, the filter of
    docs/navigation.md §4's first measurement, kept to show what it cost)."""
    if gyro not in ("linear", "held"):
        raise ArgumentError(f"gyro must be 'linear' or 'held', got {gyro!r}")
    from derivation import navigation  # noqa: PLC0415

    if not sc.sensors.enabled:
        raise ArgumentError(f"scenario {sc.name!r}: sensors.enabled is false; the filter needs the measurements")
    steps = sc.sensors.periods(sc.integrator.h)
    every = int(ds.attrs.get("record_every", 1))
    if every != 1:
        raise ArgumentError(f"the run was recorded every {every} steps; the filter needs every step (record_every=1)")
    if noise is None:
        noise = sc.navigation.noise(sc.sensors) if sc.navigation.enabled else default_noise(sc.sensors)
    process = sc.navigation.filter if sc.navigation.enabled else "kinematic"
    period = {g: steps[names[0]] for g, names in UPDATES.items()}
    base = sc.navigation.every(steps)  # the loop's filter period: the gcd of the sample periods
    ekf = _ekf(process)
    if process == "model_aided":  # the controller's model and the applied surge force of every step
        from derivation.layout import NAV_MODEL  # noqa: PLC0415

        named = dict(zip(sc.layouts.param.names, sc.param_vector()))
        k = np.concatenate([noise.decay, [named[n] for n in NAV_MODEL]])
        force = ds["tau_u"].values
    else:
        k = noise.decay
    gate = gates(noise)
    # the samples: the filter's raw record where the run had one in its loop, else what its controller saw
    source = "raw" if "raw_x" in ds else "meas"
    meas = {n: ds[f"{source}_{n}"].values for names in SENSOR_GROUPS.values() for n in names}
    truth_all = np.column_stack([ds[n].values for n in KINEMATIC])
    n = ds.sizes["time"]
    kin = [navigation.NAV_STATES.index(k) for k in KINEMATIC]
    x = np.zeros(len(navigation.NAV_STATES))  # the first samples; biases and current at 0
    x[kin] = [meas[k][0] for k in KINEMATIC]
    P = np.asarray(navigation.initial_covariance(noise.P0))
    dt = base * sc.integrator.h
    heading = KINEMATIC.index("psi")
    times, est, pd, nees = [], [], [], []
    nis = {g: [] for g in UPDATES}
    accepted = {g: [] for g in UPDATES}
    update_time = {g: [] for g in UPDATES}
    t = ds["time"].values
    lost = {g: sc.sensors.lost(g, t) for g in UPDATES}  # the instants where a group gave no sample
    # the loop samples before a step: the last row holds an older sample, and is no instant of the filter
    for i in range(0, n - 1, base):
        if i > 0:  # from the last instant to this one, the gyros' samples of the two as straight lines
            end = i if gyro == "linear" else i - base
            start, stop = [meas["q"][i - base], meas["r"][i - base]], [meas["q"][end], meas["r"][end]]
            if process == "model_aided":  # the mean force the loop applied since the last instant, at both ends
                mean = float(np.sum(force[i - base:i]) / base)
                start, stop = start + [mean], stop + [mean]
            x, P = ekf["predict"](x, P, start + stop, dt, noise.Qc, k)
            x, P = np.asarray(x).ravel(), np.asarray(P)
        for g, names in UPDATES.items():
            # the first samples are the prior (as in the loop: derivation.navigation.build_loop_filter)
            if g in noise.fused and i % period[g] == 0 and i > 0 and not lost[g][i]:
                x, P, _, v, a = ekf[f"update_{g}"](x, P, [meas[k][i] for k in names], noise.R[g], gate[g])
                x, P = np.asarray(x).ravel(), np.asarray(P)
                nis[g].append(float(v))
                accepted[g].append(bool(float(a)))
                update_time[g].append(t[i])
        e = x[kin] - truth_all[i]
        e[heading] = (e[heading] + math.pi) % (2 * math.pi) - math.pi
        times.append(t[i])
        est.append(x.copy())
        pd.append(np.diag(P).copy())
        nees.append(float(e @ np.linalg.solve(P[np.ix_(kin, kin)], e)))
    return Replay(time=np.array(times), estimate=np.array(est), truth=truth_all[::base][:len(times)],
                  P_diag=np.array(pd), nees=np.array(nees), nis={g: np.array(v) for g, v in nis.items()},
                  accepted={g: np.array(v) for g, v in accepted.items()},
                  update_time={g: np.array(v) for g, v in update_time.items()})
