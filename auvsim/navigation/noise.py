"""The navigation filter's noise, derived from ``[sensors]`` and ``[navigation]`` (docs/navigation.md §1, §5).

:func:`noise_model` gives the filter's process noise (power spectral densities), its measurement variances,
its initial covariance and its gate; :func:`parameter_vector` lays them out as the filter kernel in the loop
reads them (the manifest's navigation ``param`` layout).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..signals.environment import SENSOR_GROUPS

#: The sensor groups the filter updates with (docs/environment.md §3), and what each measures: every group
#: but the gyros' rates, its inputs.
UPDATES = {group: names for group, names in SENSOR_GROUPS.items() if group != "rates"}


#: The sensor group of each biased state (derivation.layout.NAV_BIASED), whose [sensors] keys give its bias.
BIAS_GROUP = {n: group for group, names in SENSOR_GROUPS.items() for n in names}


@dataclass(frozen=True)
class NoiseModel:
    """The filter's noise: process PSDs ``Qc`` (derivation.layout.NAV_NOISE order), the biases' decay rates
    ``decay`` (NAV_DECAY order), measurement variances ``R`` per group, the initial variances ``P0``
    (NAV_STATES order), the gate's probability (1: no gate) and the update groups the filter fuses."""

    Qc: np.ndarray
    R: dict
    P0: np.ndarray
    decay: np.ndarray
    gate_probability: float = 0.9973
    fused: tuple = tuple(UPDATES)


def noise_model(sensors, velocity_walk=0.5, current_walk=1e-3, initial_current_std=0.5, gate_probability=0.9973,
                fused=tuple(UPDATES)):
    """The noise derived from ``[sensors]`` and the filter's own settings (``[navigation]``'s keys).

    - Each measurement's variance is its white noise's: the filter estimates each sensor's bias as the
      Gauss-Markov process of docs/environment.md §3, b' = -b / tau + w_b with PSD 2 sigma_b^2 / tau (its
      stationary variance sigma_b^2), starting at 0 with that variance.
    - The gyros' white noise of std sigma sampled at f is a PSD sigma^2 / f.
    - The velocity is a random walk of ``velocity_walk`` m/s per sqrt(s), the current one of ``current_walk``.
    - The initial variances of the measured states are their sensors' noise plus bias variances (the filter
      starts at the first samples); the current's is ``initial_current_std`` squared.
    """
    from derivation.layout import NAV_BIASED, NAV_STATES  # noqa: PLC0415

    s = sensors
    std = {n: getattr(s, f"{g}_std")[j] for g, names in SENSOR_GROUPS.items() for j, n in enumerate(names)}
    bias = {n: getattr(s, f"{g}_bias_std")[j] for g, names in SENSOR_GROUPS.items() for j, n in enumerate(names)}
    tau = {n: getattr(s, f"{BIAS_GROUP[n]}_bias_time") for n in NAV_BIASED}
    walk = np.broadcast_to(np.asarray(velocity_walk, dtype=float), (3,))  # one value, or one per axis u, v, w
    Qc = np.array([*(std[n] ** 2 / s.rates_rate_hz for n in ("q", "r")), *(walk ** 2),
                   current_walk ** 2, current_walk ** 2, *(2 * bias[n] ** 2 / tau[n] for n in NAV_BIASED)])
    R = {g: np.array([std[n] ** 2 for n in names]) for g, names in UPDATES.items()}
    initial = {n: std[n] ** 2 + bias[n] ** 2 for names in UPDATES.values() for n in names}
    initial.update({"c_n": initial_current_std ** 2, "c_e": initial_current_std ** 2})
    initial.update({f"b_{n}": bias[n] ** 2 for n in NAV_BIASED})
    return NoiseModel(Qc=Qc, R=R, P0=np.array([initial[n] for n in NAV_STATES]),
                      decay=np.array([1.0 / tau[n] for n in NAV_BIASED]), gate_probability=gate_probability,
                      fused=tuple(fused))


def gates(noise):
    """The chi-square gate of each update group: the quantile of ``noise.gate_probability`` for the group's
    dimension (inf at probability 1: nothing is rejected)."""
    from scipy.stats import chi2  # noqa: PLC0415

    return {g: float(chi2.ppf(noise.gate_probability, len(names))) for g, names in UPDATES.items()}


def parameter_vector(noise, dt, param_layout, model_aided=False, model=None):
    """The filter kernel's settings in ``param_layout`` (the manifest's navigation ``param``): the filter step
    ``dt`` (s), the process model, the groups fused, the decay rates, the controller's model of the vehicle
    (``model``: the loop's parameters by name, whose ``model_*`` it takes; 0 without it), the PSDs, the
    variances, the gates and the initial variances."""
    values = {"nav_dt": dt, "model_aided": float(model_aided)}
    values.update({n: float((model or {}).get(n, 0.0)) for n in param_layout.group_names("model")})
    values.update({f"fuse_{g}": float(g in noise.fused) for g in UPDATES})
    values.update({name: k for name, k in zip(param_layout.group_names("decay"), noise.decay)})
    values.update({name: q for name, q in zip(param_layout.group_names("process_noise"), noise.Qc)})
    for group, names in UPDATES.items():
        values.update({f"R_{n}": r for n, r in zip(names, noise.R[group])})
    values.update({f"gate_{g}": v for g, v in gates(noise).items()})
    values.update({name: v for name, v in zip(param_layout.group_names("initial_variance"), noise.P0)})
    return np.array([float(values[n]) for n in param_layout.names])
