"""``auvsim export --fmu`` (docs/export.md §5): FMPy validates the controller's and the plant's FMI 2.0
Co-Simulation FMUs, and a small master that steps the two together, with the sensors sampled as the simulation's
loop samples them, reproduces ``auvsim.simulate`` within the tolerances docs/export.md states and explains:

* sampled control with sensors: within 1e-5 m and 1e-4 in every state over 200 s; not bit for bit because the
  controller FMU sees the reference only at communication points and extrapolates its jet to t + h/2 and t + h
  from its own derivatives (the simulation evaluates the reference there);
* the default scenario, whose law the simulation integrates as a continuous-time controller (its command
  changes within a step): the FMU's discrete controller holds its command over the step, and the runs differ by
  up to 1 cm in position over 200 s.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim.core.exogenous import ExoRows
from auvsim.export import fmu as export_fmu
from auvsim.scenario import run_inputs

fmpy = pytest.importorskip("fmpy", reason="FMPy validates and runs the FMUs (pip install fmpy; the test extra has it)")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

T_FINAL = 200.0
PAGE = " ".join((Path(__file__).resolve().parent.parent / "docs" / "export.md").read_text().split())
SAMPLED = {"sensors": {"enabled": True}, "integrator": {"sample_period": 0.1}}


def _slave(path, name):
    md = fmpy.read_model_description(str(path))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, {v.name: v.valueReference for v in md.modelVariables}


def cosimulate(sc, folder):
    """The master: at every step the plant's state, sampled by the sensors (or as it is), and the jet go to the
    controller, its command and the environment to the plant, then both step. Returns the loop's state per step."""
    controller_fmu, plant_fmu = export_fmu.write_fmus(sc, folder)
    info = json.loads((folder / "export.json").read_text())
    ctl, ctl_vr = _slave(controller_fmu, "controller")
    pla, pla_vr = _slave(plant_fmu, "plant")
    C, P, L = info["controller"], info["plant"], sc.layouts
    vr = lambda refs, entries: [refs[e["name"]] for e in entries]  # noqa: E731
    at = lambda entries: [e["position"] for e in entries]  # noqa: E731
    y_in, tau_out, xc_out = vr(ctl_vr, C["measurement"]) + vr(ctl_vr, C["jet"]), vr(ctl_vr, C["command"]), \
        vr(ctl_vr, C["state"])
    xp_out, u_w_in = vr(pla_vr, P["state"]), vr(pla_vr, P["demand"]) + vr(pla_vr, P["environment"])
    seen, jet, env = at(C["measurement"]), at(C["jet"]), at(P["environment"])
    settings = run_inputs.loop_settings(sc)
    periods = [int(settings[L.loop.index(f"period_{L.state.names[j]}")]) for j in seen]
    noise = [L.exo.index(f"noise_{L.state.names[j]}") for j in seen]
    n, h = sc.integrator.steps, sc.integrator.h
    rows = ExoRows(sc, n).rows(0, n)
    x = sc.initial_state().copy()
    states, measured = [x.copy()], np.zeros(len(seen))
    for i in range(n):
        e0 = rows[2 * i]
        if sc.sensors.enabled:
            for c, j in enumerate(seen):
                if periods[c] > 0 and i % periods[c] == 0 and not np.isnan(e0[noise[c]]):
                    measured[c] = x[j] + e0[noise[c]]
        y = measured if sc.sensors.enabled else x[seen]
        ctl.setReal(y_in, [*y, *e0[jet]])
        pla.setReal(u_w_in, [*ctl.getReal(tau_out), *e0[env]])
        t = sc.integrator.t_start + i * h
        assert ctl.doStep(currentCommunicationPoint=t, communicationStepSize=h) is None
        pla.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        x[at(P["state"])] = pla.getReal(xp_out)
        x[at(C["state"])] = ctl.getReal(xc_out)
        states.append(x.copy())
    for slave in (ctl, pla):
        slave.terminate()
        slave.freeInstance()
    return np.array(states)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    return export_fmu.write_fmus(auvsim.load_scenario("paper_remedied"), folder)


def test_fmpy_validates_both_fmus(fmus):
    assert [p.name for p in fmus] == ["auvsim_controller.fmu", "auvsim_plant.fmu"]
    for path in fmus:
        assert validate_fmu(str(path)) == [], path.name
    md = fmpy.read_model_description(str(fmus[0]))
    names = {v.name: v for v in md.modelVariables}
    assert names["tau_u"].causality == "output" and names["tau_u"].unit == "N"
    assert names["x"].causality == "input" and names["k1"].causality == "parameter"


@pytest.mark.slow
@pytest.mark.parametrize("changes, position_tolerance, state_tolerance", [
    (SAMPLED, 1e-5, 1e-4),
    ({}, 1e-2, 2.0),
], ids=["sampled_with_sensors", "default"])
def test_the_two_fmus_stepped_together_reproduce_the_simulation(tmp_path, changes, position_tolerance,
                                                                 state_tolerance):
    sc = auvsim.load_scenario("paper_remedied").updated({**changes, "integrator": {
        **changes.get("integrator", {}), "t_final": T_FINAL}})
    cosimulated = cosimulate(sc, tmp_path / "fmu")
    ds = auvsim.simulate(sc, record_every=1, progress=False)
    simulated = np.column_stack([ds[n].values for n in sc.layouts.state.names])
    assert cosimulated.shape == simulated.shape
    position = np.linalg.norm(cosimulated[:, :3] - simulated[:, :3], axis=1)
    assert position.max() < position_tolerance
    assert np.abs(cosimulated - simulated).max() < state_tolerance
    assert position.max() > 0  # not bit for bit: the reasons are in the module's docstring
    # docs/export.md §6 gives the two largest differences
    assert f"{position.max():.2e} m" in PAGE and f"{np.abs(cosimulated - simulated).max():.2e}" in PAGE
    assert np.linalg.norm(simulated[-1, :3] - simulated[0, :3]) > 50  # the vehicle went somewhere
