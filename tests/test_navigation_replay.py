"""The navigation filter replayed over recorded runs (auvsim/navigation/replay.py, docs/navigation.md §4).

On the paper's default scenario with the typical sensor set of docs/environment.md §3: with noise-free
sensors the estimate is the fixes at their instants (the filter's wiring to the loop's samples); with the
defaults' noise the fused position is better than the raw fix; and docs/navigation.md §4's table, what
the filter's two repairs (the sensors' biases as states, the gyros integrated as straight lines) did to the
replayed filter's NIS and NEES, recomputed.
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
                         P0=noise.P0 + 1e-6, decay=noise.decay, gate_probability=1.0)
    noise = R.without_bias_states(noise, sc.sensors)  # noise-free sensors have no bias to estimate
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


def test_a_run_flown_on_raw_measurements_chatters_within_a_gyro_period():
    """docs/navigation.md §4's table, why a replay over a run flown on the raw measurements is not the
    filter's consistency test: the yaw rate's change within one 0.05 s gyro period (median and largest)
    and the largest |q|, with the defaults' noise and with noise-free sensors, as the page states them."""
    import re  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    page = (Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text()
    for label, sensors in (("defaults' noise", {}), ("noise-free sensors", ZERO_NOISE)):
        row = re.search(rf"^\| {label} \| ([\d.]+) rad/s \(([\d.]+)\) \| ([\d.]+) rad/s \|$", page, re.M)
        assert row, label
        _, ds = _run(3, **sensors)
        r, q = ds["r"].values, ds["q"].values
        change = np.array([np.ptp(r[i:i + 5]) for i in range(0, len(r) - 5, 5)])
        for stated, value in zip(row.groups(), (np.median(change), change.max(), np.abs(q).max())):
            digits = len(stated.split(".")[1])
            assert round(value, digits) == float(stated), (label, stated, value)
    assert float(re.search(r"defaults' noise \| ([\d.]+)", page).group(1)) > 10 * 0.0019


#: docs/navigation.md §4's filters: the replayed filter as it is, and without one repair or both (the first filter).
VARIANTS = {"the filter": ("linear", False), "gyro held over the step": ("held", False),
            "no bias states": ("linear", True), "neither (the first filter)": ("held", True)}


def test_the_measured_table_of_docs_navigation():
    """docs/navigation.md §4's table: every number recomputed, to the digits the page gives."""
    import re  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    page = (Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text()
    table = page.split("| replayed filter | seed | position RMS, fused (x, y) |")[1].split("\n\n")[0]
    rows = re.findall(r"^\| ([^|]+) \| (\d) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", table, re.M)
    assert len(rows) == 2 * len(VARIANTS), rows
    runs = {seed: _run(seed) for seed in (3, 4)}
    for label, seed, *stated in rows:
        sc, ds = runs[int(seed)]
        gyro, unbiased = VARIANTS[label.strip()]
        noise = R.default_noise(sc.sensors)
        r = R.replay(ds, sc, R.without_bias_states(noise, sc.sensors) if unbiased else noise, gyro=gyro)
        raw = np.column_stack([ds[f"meas_{n}"].values for n in ("x", "y")])[::5][:len(r.time)]
        computed = [np.sqrt(np.mean((r.estimate[:, :2] - r.truth[:, :2]) ** 2, axis=0)),
                    np.sqrt(np.mean((raw - r.truth[:, :2]) ** 2, axis=0)),
                    [r.nis["position"].mean()], [r.nis["attitude"].mean()], [r.nees.mean()]]
        for text, values in zip(stated, computed):
            numbers = re.findall(r"[\d.]+", text)
            assert len(numbers) == len(values), (label, text)
            for number, value in zip(numbers, values):
                digits = len(number.split(".")[1]) if "." in number else 0
                assert round(float(value), digits) == float(number), (label, seed, number, value)
