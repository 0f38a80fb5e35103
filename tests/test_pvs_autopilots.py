"""PythonVehicleSimulator's REMUS 100 autopilots (family ``pvs_autopilots``, docs/baselines.md §2.5) against
PVS's own code.

The reference ``tests/reference/pvs_remus100_autopilots.npz`` is the trajectory of PVS's
``remus100('depthHeadingAutopilot', 30, 50, 1525, V_c, 170)`` run by PVS's own main loop
(``tests/reference/make_pvs_remus100_autopilots.py``, PVS commit c717e07; the SHA-256 of each PVS file
it ran is stored with it). auvsim flies the same autopilots with PVS's gains on its own REMUS 100
(``remus100_pvs_depth_heading``). The two differ by the model departures of docs/remus100.md §2 (auvsim
follows MSS's remus100.m; PVS has no heave and pitch cross-flow, the unscaled spheroid's mass, g = 9.81,
Oswald factor 0.7, the advance speed on the speed over the ground) and by the integration (PVS: forward
Euler at 0.02 s for the plant and the autopilots; auvsim: RK4 at 0.02 s with the autopilots in
continuous time). The tolerances below are those differences' size, measured (docs/baselines.md §6).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.exceptions import ScenarioError

REFERENCE = Path(__file__).parent / "reference" / "pvs_remus100_autopilots.npz"


def _pvs(case):
    ref = np.load(REFERENCE)
    columns = list(ref["columns"])
    return ref["t"], {name: ref[case][:, j] for j, name in enumerate(columns)}


def _auvsim(case):
    sc = auvsim.load_scenario("remus100_pvs_depth_heading")
    if case == "current":  # PVS's own demonstration: 0.5 m/s towards 170 deg
        sc = sc.updated({"current": {"type": "constant", "speed": 0.5, "direction_deg": 170.0}})
    ds = auvsim.simulate(sc)
    assert ds.attrs["completed"], ds.attrs.get("event")
    return ds


def _at(ds, t):
    idx = np.searchsorted(ds["time"].values, t - 1e-9)
    assert np.allclose(ds["time"].values[idx], t, atol=1e-9, rtol=0)
    return lambda name: ds[name].values[idx]


@pytest.fixture(scope="module")
def still():
    t, pvs = _pvs("still")
    return t, pvs, _at(_auvsim("still"), t)


def test_depth_pitch_and_heading_follow_pvs_in_still_water(still):
    """200 s from rest at the surface to 30 m and 50 deg: the whole responses agree (measured: depth 0.038 m,
    pitch 0.54 deg, heading 0.56 deg, surge 0.023 m/s at worst, all in the first 6 s when the shaft spins up)."""
    t, pvs, ours = still
    limits = {"z": 0.06, "theta": np.radians(0.8), "psi": np.radians(0.8), "u": 0.03, "w": 0.004, "q": 0.011,
              "r": 0.011}
    for name, limit in limits.items():
        worst = np.max(np.abs(ours(name) - pvs[name]))
        assert worst < limit, f"{name}: {worst:.3g} from PVS (limit {limit:.3g})"
    # both settle on the commands: the integrators remove the steady error
    assert abs(ours("psi")[-1] - np.radians(50.0)) < 1e-4 and abs(pvs["psi"][-1] - np.radians(50.0)) < 1e-4
    assert abs(ours("z")[-1] - pvs["z"][-1]) < 0.01
    assert np.all(ours("z") < 30.0) and np.all(pvs["z"] < 30.0)  # no overshoot in either


def test_the_fins_follow_pvs_in_still_water(still):
    """The fins do the same work. Measured: the stern planes peak at 12.6 deg (PVS 11.2 deg) in the first
    second, while the shaft spins up; after 3 s they differ by 0.73 deg at most, the rudder by 0.42 deg; the
    steady trims differ by the departures' moments (0.24 deg of stern plane, 0.32 deg of rudder)."""
    t, pvs, ours = still
    late = t > 3.0
    assert np.max(np.abs(ours("delta_s_act") - pvs["delta_s"])[late]) < np.radians(0.9)
    assert np.max(np.abs(ours("delta_r_act") - pvs["delta_r"])[late]) < np.radians(0.6)
    for name, pvs_name in (("delta_s_act", "delta_s"), ("delta_r_act", "delta_r")):
        assert np.max(np.abs(ours(name) - pvs[pvs_name])) < np.radians(3.5)
        assert np.max(np.abs(ours(name))) <= np.radians(15.0) + 1e-12
    assert np.max(np.abs(ours("n_act") - pvs["n"])) < 6.0 and abs(ours("n_act")[-1] - 1525.0) < 1e-6


def test_depth_and_heading_follow_pvs_in_its_current():
    """PVS's demonstration, 0.5 m/s towards 170 deg. The depth (1.05 m at worst, at 11.5 s) and the heading
    (0.34 deg) still agree; the surge does not (0.1 m/s in the end): PVS's propeller advance speed is
    0.944 times the speed over the ground, auvsim's through the water (docs/remus100.md §2, D2), so in
    this head-on current PVS's propeller thrusts more."""
    t, pvs = _pvs("current")
    ours = _at(_auvsim("current"), t)
    assert np.max(np.abs(ours("z") - pvs["z"])) < 1.5
    assert np.max(np.abs(ours("psi") - pvs["psi"])) < np.radians(0.5)
    assert abs(ours("z")[-1] - pvs["z"][-1]) < 0.05 and abs(ours("psi")[-1] - pvs["psi"][-1]) < 1e-5
    assert 0.05 < pvs["u"][-1] - ours("u")[-1] < 0.15


@pytest.mark.skipif(not os.environ.get("AUVSIM_PVS_DIR"), reason="AUVSIM_PVS_DIR names no PythonVehicleSimulator "
                    "checkout (PVS is not on PyPI)")
def test_the_stored_reference_is_pvs_own_output():
    """Where a PVS checkout is given, its files are those the reference was made with, and running them gives
    the stored trajectory to rounding. Not bit for bit: PVS's matrix products go through NumPy's BLAS, whose
    kernel the CPU chooses (measured: identical with this machine's, 1.9e-15 relative with OpenBLAS's
    Prescott and Sandybridge kernels, OPENBLAS_CORETYPE)."""
    import importlib.util  # noqa: PLC0415

    spec = importlib.util.spec_from_file_location("make_pvs", REFERENCE.with_name("make_pvs_remus100_autopilots.py"))
    make = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make)
    ref = np.load(REFERENCE)
    package = Path(os.environ["AUVSIM_PVS_DIR"]) / "src" / "python_vehicle_simulator"
    for name, digest in zip(ref["files"], ref["sha256"]):
        assert hashlib.sha256((package / str(name)).read_bytes()).hexdigest() == digest, name
    t, still_run = make.run(os.environ["AUVSIM_PVS_DIR"], 0.0)
    assert np.array_equal(t, ref["t"])
    assert np.all(np.abs(still_run - ref["still"]) <= 1e-12 * np.maximum(1.0, np.abs(ref["still"])))


@pytest.mark.parametrize("changes, message", [
    ({"controller": {"family": "pvs_autopilots"}},
     r"controller\.family: is 'pvs_autopilots', which commands the REMUS 100's fins, but the plant is 'paper'"),
])
def test_pvs_autopilots_on_a_plant_without_fins_names_the_key(changes, message):
    with pytest.raises(ScenarioError, match=message):
        auvsim.load_scenario("paper_exact").updated(changes)


def test_pvs_autopilots_refuse_forces_and_sampled_control():
    with pytest.raises(ScenarioError, match=r"controller\.family: is 'pvs_autopilots'.* inputs 'forces'"):
        auvsim.load_scenario("remus100").updated({"controller": {"family": "pvs_autopilots"}})
    with pytest.raises(ScenarioError, match=r"integrator\.sample_period: is 0\.1 s, but family 'pvs_autopilots' "
                                            r"commands the fins continuously"):
        auvsim.load_scenario("remus100_fins_pvs_autopilots").updated({"integrator": {"sample_period": 0.1}})
