"""The navigation filter replayed over recorded runs (auvsim/navigation/replay.py, docs/navigation.md §4).

On the paper's default scenario with the typical sensor set of docs/environment.md §3: with noise-free
sensors the estimate is the fixes at their instants (the filter's wiring to the loop's samples); with the
defaults' noise the fused position is better than the raw fix. The filter's consistency is not yet
asserted: docs/navigation.md §4 gives what was measured.
"""

import numpy as np
import pytest

import auvsim
from auvsim.exceptions import ArgumentError
from auvsim.navigation import replay as R

ZERO_NOISE = {f"{g}_{k}": [0.0] * n for g, n in (("position", 2), ("depth", 1), ("attitude", 2), ("velocity", 3),
                                                 ("rates", 2)) for k in ("std", "bias_std")}


def _run(seed, **sensors):
    sc = auvsim.load_scenario("paper_remedied").updated(
        {"sensors": {"enabled": True, **sensors}, "integrator": {"t_final": 150.0}, "scenario": {"seed": seed}})
    return sc, auvsim.simulate(sc, record_every=1)


def test_with_noise_free_sensors_the_estimate_is_each_fix():
    sc, ds = _run(0, **ZERO_NOISE)
    noise = R.default_noise(sc.sensors, velocity_walk=0.5)
    # a process noise far above the measurements' (and no gate): every update takes the fix
    noise = R.NoiseModel(Qc=noise.Qc + 1e-6, R={g: np.full(len(v), 1e-12) for g, v in noise.R.items()},
                         P0=noise.P0 + 1e-6, gate_probability=1.0)
    r = R.replay(ds, sc, noise)
    for group, names, tol in (("position", ("x", "y"), 1e-3), ("depth", ("z",), 1e-3),
                              ("attitude", ("theta", "psi"), 1e-4), ("velocity", ("u", "v", "w"), 1e-3)):
        at = np.isin(r.time, r.update_time[group])
        assert at.sum() == len(r.update_time[group]) > 10
        for name in names:
            j = R.KINEMATIC.index(name)
            assert np.max(np.abs(r.estimate[at, j] - r.truth[at, j])) < tol, (group, name)
        assert r.accepted[group].all()


@pytest.mark.parametrize("seed", [3, 4])
def test_the_fused_position_is_better_than_the_fix(seed):
    sc, ds = _run(seed)
    r = R.replay(ds, sc, R.default_noise(sc.sensors, velocity_walk=0.5))
    raw = np.column_stack([ds[f"meas_{n}"].values for n in ("x", "y", "z")])[:len(ds["time"])][::5][:len(r.time)]
    fused = np.sqrt(np.mean((r.estimate[:, :3] - r.truth[:, :3]) ** 2, axis=0))
    fix = np.sqrt(np.mean((raw - r.truth[:, :3]) ** 2, axis=0))
    assert np.all(fused < fix), (fused, fix)
    assert r.accepted["position"].mean() > 0.95


def test_the_replay_refuses_what_it_cannot_use():
    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 1.0}})
    with pytest.raises(ArgumentError, match="sensors.enabled is false"):
        R.replay(auvsim.simulate(sc), sc)
    sc, _ = _run(0)
    short = sc.updated({"integrator": {"t_final": 2.0}})
    with pytest.raises(ArgumentError, match="record_every=1"):
        R.replay(auvsim.simulate(short, record_every=10), short)
