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


def test_the_measured_table_of_docs_navigation():
    """docs/navigation.md §4's table (the filter is not yet consistent): every number recomputed, to the digits
    the page gives."""
    import re  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    page = (Path(__file__).resolve().parent.parent / "docs" / "navigation.md").read_text()
    table = page.split("| quantity | seed 3 | seed 4 | consistent value |")[1].split("\n\n")[0]
    rows = {m.group(1): (m.group(2), m.group(3)) for m in re.finditer(r"^\| ([^|]+) \| ([^|]+) \| ([^|]+) \|", table, re.M)}
    for column, seed in enumerate((3, 4)):
        sc, ds = _run(seed)
        r = R.replay(ds, sc)
        raw = np.column_stack([ds[f"meas_{n}"].values for n in ("x", "y")])[::5][:len(r.time)]
        values = {
            "position RMS, fused (x, y)": np.sqrt(np.mean((r.estimate[:, :2] - r.truth[:, :2]) ** 2, axis=0)),
            "position RMS, raw fix (x, y)": np.sqrt(np.mean((raw - r.truth[:, :2]) ** 2, axis=0)),
            **{f"{g} NIS mean ({len(R.UPDATES[g])} dof)": [r.nis[g].mean()] for g in R.UPDATES},
            "attitude fixes accepted by the 99.73 % gate": [100 * r.accepted["attitude"].mean()],
            "NEES mean (8 dof)": [r.nees.mean()],
        }
        assert set(values) == set(rows), set(values) ^ set(rows)
        for name, computed in values.items():
            stated = re.findall(r"[\d.]+", rows[name][column])
            assert len(stated) == len(computed), name
            for text, value in zip(stated, computed):
                digits = len(text.split(".")[1]) if "." in text else 0
                assert round(float(value), digits) == float(text), (name, seed, text, value)


def test_what_docs_navigation_says_breaks_the_attitude_channel(monkeypatch):
    """docs/navigation.md §4: with velocity_walk = 0.05 the position fixes are gated out (1.3 % accepted); the
    attitude channel's NIS is the same without the other updates (32.1) and worse without the biases (205)."""
    sc, ds = _run(3)
    narrow = R.replay(ds, sc, R.default_noise(sc.sensors, velocity_walk=0.05))
    assert round(100 * narrow.accepted["position"].mean(), 1) == 1.3
    noise = R.default_noise(sc.sensors)
    monkeypatch.setattr(R, "UPDATES", {"attitude": R.UPDATES["attitude"]})
    assert round(R.replay(ds, sc, noise).nis["attitude"].mean(), 1) == 32.1
    sc, ds = _run(3, attitude_bias_std=[0.0, 0.0], rates_bias_std=[0.0, 0.0])
    monkeypatch.undo()
    assert round(R.replay(ds, sc).nis["attitude"].mean()) == 205
