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
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

T_FINAL = 200.0
PAGE = " ".join((Path(__file__).resolve().parent.parent / "docs" / "export.md").read_text().split())
SAMPLED = {"sensors": {"enabled": True}, "integrator": {"sample_period": 0.1}}


class _Slave:
    """One FMU under FMPy, FMI 2.0 or 3.0, with the calls the master makes."""

    def __init__(self, path, name):
        md = fmpy.read_model_description(str(path))
        self.version = int(md.fmiVersion[0])
        kind = FMU2Slave if self.version == 2 else FMU3Slave
        self.fmu = kind(guid=md.guid, unzipDirectory=fmpy.extract(str(path)),
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        if self.version == 2:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.refs = {v.name: v.valueReference for v in md.modelVariables}

    def get(self, refs):
        return self.fmu.getReal(refs) if self.version == 2 else self.fmu.getFloat64(refs)

    def set(self, refs, values):
        (self.fmu.setReal if self.version == 2 else self.fmu.setFloat64)(refs, values)

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def cosimulate(sc, folder, version=2):
    """The master: at every step the plant's state, sampled by the sensors (or as it is), and the jet go to the
    controller, its command and the environment to the plant, then both step. Returns the loop's state per step."""
    paths = export_fmu.write_fmus(sc, folder)
    controller_fmu, plant_fmu = paths[:2] if version == 2 else paths[2:]
    info = json.loads((folder / "export.json").read_text())
    ctl, pla = _Slave(controller_fmu, "controller"), _Slave(plant_fmu, "plant")
    C, P, L = info["controller"], info["plant"], sc.layouts
    vr = lambda slave, entries: [slave.refs[e["name"]] for e in entries]  # noqa: E731
    at = lambda entries: [e["position"] for e in entries]  # noqa: E731
    y_in, tau_out, xc_out = vr(ctl, C["measurement"]) + vr(ctl, C["jet"]), vr(ctl, C["command"]), vr(ctl, C["state"])
    xp_out, u_w_in = vr(pla, P["state"]), vr(pla, P["demand"]) + vr(pla, P["environment"])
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
        ctl.set(y_in, [*y, *e0[jet]])
        pla.set(u_w_in, [*ctl.get(tau_out), *e0[env]])
        t = sc.integrator.t_start + i * h
        ctl.step(t, h)
        pla.step(t, h)
        x[at(P["state"])] = pla.get(xp_out)
        x[at(C["state"])] = ctl.get(xc_out)
        states.append(x.copy())
    ctl.close()
    pla.close()
    return np.array(states)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmu")
    return export_fmu.write_fmus(auvsim.load_scenario("paper_remedied"), folder)


def test_fmpy_validates_both_fmus_of_both_versions(fmus):
    assert [str(p.relative_to(fmus[0].parent)) for p in fmus] == [
        "auvsim_controller.fmu", "auvsim_plant.fmu", "fmi3/auvsim_controller.fmu", "fmi3/auvsim_plant.fmu"]
    for path in fmus:
        assert validate_fmu(str(path)) == [], path
    assert fmpy.read_model_description(str(fmus[2])).fmiVersion == "3.0"
    md = fmpy.read_model_description(str(fmus[0]))
    names = {v.name: v for v in md.modelVariables}
    assert names["tau_u"].causality == "output" and names["tau_u"].unit == "N"
    assert names["x"].causality == "input" and names["k1"].causality == "parameter"


def test_fmpy_validates_the_fmus_of_a_law_on_the_remus100_s_fins(tmp_path):
    paths = export_fmu.write_fmus(auvsim.load_scenario("remus100_fins"), tmp_path / "fins")
    controller, plant = paths[:2]
    for path in paths:
        assert validate_fmu(str(path)) == [], path.name
    variables = {v.name: v for v in fmpy.read_model_description(str(controller)).modelVariables}
    assert variables["n_cmd"].unit == "rpm" and variables["water_n"].causality == "input"
    assert {v.name for v in fmpy.read_model_description(str(plant)).modelVariables} >= {"n_cmd", "delta_r_cmd"}


@pytest.mark.slow
@pytest.mark.parametrize("changes, position_tolerance, state_tolerance, version", [
    (SAMPLED, 1e-5, 1e-4, 2),
    ({}, 1e-2, 2.0, 2),
    (SAMPLED, 1e-5, 1e-4, 3),
], ids=["sampled_with_sensors", "default", "sampled_with_sensors_fmi3"])
def test_the_two_fmus_stepped_together_reproduce_the_simulation(tmp_path, changes, position_tolerance,
                                                                 state_tolerance, version):
    sc = auvsim.load_scenario("paper_remedied").updated({**changes, "integrator": {
        **changes.get("integrator", {}), "t_final": T_FINAL}})
    cosimulated = cosimulate(sc, tmp_path / "fmu", version)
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
