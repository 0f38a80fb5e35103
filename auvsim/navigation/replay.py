"""The navigation filter replayed over a recorded run (docs/navigation.md §4).

The EKF of ``derivation/navigation.py`` (its CasADi functions, in-process) is run on the measurements
that a run with ``[sensors]`` on recorded (``meas_*``, the held samples of the loop's own seeded sensor
processes), and compared with the run's true state. This is the reference the compiled filter is to be
held to, and the harness of its consistency checks: normalised estimation error squared (NEES) and
normalised innovations squared (NIS) against their chi-square bands (Bar-Shalom, Li and Kirubarajan
2001, Estimation with Applications to Tracking and Navigation, §5.4).

The filter steps at the greatest common divisor of the sensors' sample periods (the gyros' 20 Hz with
the defaults), with the gyros' latest sample as its input; at a sensor's instants it updates with that
sensor's sample, after the prediction to that instant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache, reduce

import numpy as np

from ..exceptions import ArgumentError
from ..signals.environment import SENSOR_GROUPS

#: The sensor groups the filter updates with (docs/environment.md §3), and what each measures: every group
#: but the gyros' rates, its inputs.
UPDATES = {group: names for group, names in SENSOR_GROUPS.items() if group != "rates"}
#: The states NEES is computed over: those the updates measure, whose truth the run records (the first eight
#: of derivation.navigation.NAV_STATES).
KINEMATIC = tuple(name for names in UPDATES.values() for name in names)


@dataclass(frozen=True)
class NoiseModel:
    """The filter's noise: process PSDs ``Qc`` (derivation.navigation.NAV_NOISE order), measurement variances
    per group, the initial covariance's diagonal and the gate's probability."""

    Qc: np.ndarray
    R: dict
    P0: np.ndarray
    gate_probability: float = 0.9973


def default_noise(sensors, velocity_walk=0.5):
    """Noise derived from ``[sensors]``: each measurement's variance is its white noise's plus its bias's (the
    filter does not model the Gauss-Markov biases); the gyros' white noise of std sigma sampled at f is a
    PSD sigma^2 / f, their bias a random walk of PSD 2 sigma_b^2 / tau (the Gauss-Markov process's); the
    velocity a random walk of ``velocity_walk`` m/s per sqrt(s) (at 0.05 the filter gates the position fixes
    out, docs/navigation.md §4); the current one of 1e-3 m/s per sqrt(s)."""
    s = sensors
    gyro = [sd ** 2 / s.rates_rate_hz for sd in s.rates_std]
    bias = [2 * sb ** 2 / s.rates_bias_time for sb in s.rates_bias_std]
    Qc = np.array([*gyro, *[velocity_walk ** 2] * 3, *bias, 1e-6, 1e-6])
    R = {g: np.array(getattr(s, f"{g}_std")) ** 2 + np.array(getattr(s, f"{g}_bias_std")) ** 2 for g in UPDATES}
    P0 = np.array([*R["position"], *R["depth"], *R["attitude"], *R["velocity"], *[s ** 2 for s in s.rates_bias_std],
                   0.25, 0.25])
    return NoiseModel(Qc=Qc, R=R, P0=P0)


@lru_cache(maxsize=1)
def _ekf():
    from derivation import navigation  # noqa: PLC0415

    return navigation.build_ekf(navigation.kinematic_model())


@dataclass
class Replay:
    """The filter over a run: ``time`` (its instants), ``estimate`` and ``truth`` (len(time), 12 and 8),
    ``P_diag``, ``nees`` (over :data:`KINEMATIC`), and per update group ``nis``, ``accepted`` and ``update_time``."""

    time: np.ndarray
    estimate: np.ndarray
    truth: np.ndarray
    P_diag: np.ndarray
    nees: np.ndarray
    nis: dict
    accepted: dict
    update_time: dict


def replay(ds, sc, noise=None):
    """Run the filter over the recorded run ``ds`` of scenario ``sc`` (recorded every step, ``[sensors]`` on)."""
    from scipy.stats import chi2  # noqa: PLC0415

    from derivation import navigation  # noqa: PLC0415

    if not sc.sensors.enabled:
        raise ArgumentError(f"scenario {sc.name!r}: sensors.enabled is false; the filter needs the measurements")
    steps = sc.sensors.periods(sc.integrator.h)
    every = int(ds.attrs.get("record_every", 1))
    if every != 1:
        raise ArgumentError(f"the run was recorded every {every} steps; the filter needs every step (record_every=1)")
    noise = noise or default_noise(sc.sensors)
    period = {g: steps[names[0]] for g, names in UPDATES.items()}
    period["rates"] = steps["q"]
    base = reduce(math.gcd, period.values())
    ekf = _ekf()
    gates = {g: chi2.ppf(noise.gate_probability, len(names)) for g, names in UPDATES.items()}
    meas = {n: ds[f"meas_{n}"].values for names in SENSOR_GROUPS.values() for n in names}
    truth_all = np.column_stack([ds[n].values for n in KINEMATIC])
    n = ds.sizes["time"]
    kin = [navigation.NAV_STATES.index(k) for k in KINEMATIC]
    x = np.zeros(len(navigation.NAV_STATES))  # the first samples; biases and current at 0
    x[kin] = [meas[k][0] for k in KINEMATIC]
    P = np.diag(noise.P0)
    dt = base * sc.integrator.h
    heading = KINEMATIC.index("psi")
    times, est, pd, nees = [], [], [], []
    nis = {g: [] for g in UPDATES}
    accepted = {g: [] for g in UPDATES}
    update_time = {g: [] for g in UPDATES}
    t = ds["time"].values
    for i in range(0, n, base):
        for g, names in UPDATES.items():
            if i % period[g] == 0 and i < n - 1:  # the loop samples before a step: the last row holds an older sample
                x, P, _, v, a = ekf[f"update_{g}"](x, P, [meas[k][i] for k in names], noise.R[g], gates[g])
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
        if i + base < n:
            gyro = [meas["q"][i], meas["r"][i]]
            x, P = ekf["predict"](x, P, gyro, dt, noise.Qc)
            x, P = np.asarray(x).ravel(), np.asarray(P)
    return Replay(time=np.array(times), estimate=np.array(est), truth=truth_all[::base][:len(times)],
                  P_diag=np.array(pd), nees=np.array(nees), nis={g: np.array(v) for g, v in nis.items()},
                  accepted={g: np.array(v) for g, v in accepted.items()},
                  update_time={g: np.array(v) for g, v in update_time.items()})
