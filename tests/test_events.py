"""Each event fires on a state crafted for it; the partial result is kept and saved."""

import json

import numpy as np
import pytest

import auvsim
from auvsim.commands import cli
from auvsim.core import results
from auvsim.core.backend import get_backend

M22_OVER_M11 = 265.0 / 215.0  # det(I - G) vanishes on the track at u = (m22/m11) v_t (docs/law.md §5)

EVENTS = {
    "non_finite_state": {"initial": {"velocity": [1e200, 0.0, 0.0, 0.0, 0.0]}},
    "theta_limit": {"limits": {"tau_max": [500.0, 100.0, 100.0]}, "events": {
        "det_threshold": 0.0, "det_sign_change": False, "theta_limit_deg": 20.0}},
    "decoupling_singularity": {"initial": {"velocity": [M22_OVER_M11, 0.0, 0.0, 0.0, 0.0]}},
    "wall_time_limit": {"events": {"wall_time_limit": 1e-9}},
}


@pytest.mark.parametrize("name", sorted(EVENTS))
def test_event_fires_and_partial_result_is_kept(on_spiral, name):
    sc = on_spiral.updated(EVENTS[name]).updated({"integrator": {"t_final": 60.0}})
    if name == "theta_limit":
        sc = sc.updated({"initial": {"position": [10.0, 90.0, 10.0], "velocity": [0.0] * 5,
                                     "attitude_deg": [0.0, 0.0]}})
    ds = auvsim.simulate(sc, chunk_steps=500)
    assert ds.attrs["completed"] == 0
    assert ds.attrs["event"] == name
    event = results.event_of(ds)
    assert event["name"] == name and name in ds.attrs["event_message"]
    t_end = ds["time"].values[-1]
    assert event["time"] == pytest.approx(t_end)
    assert t_end < 60.0
    # the last record is the last accepted state, finite, and it is the event's state
    last = {n: ds[n].values[-1] for n in auvsim.STATE_NAMES}
    assert all(np.isfinite(v) for v in last.values())
    assert last["x"] == pytest.approx(event["state"]["x"])
    if name == "theta_limit":
        assert abs(np.degrees(last["theta"])) >= 20.0
        assert np.all(np.abs(np.degrees(ds["theta"].values[:-1])) < 20.0)
    if name == "decoupling_singularity":
        assert abs(ds["decoupling_det"].values[-1]) < sc.events.det_threshold
        assert t_end == 0.0
    if name == "wall_time_limit":
        assert ds.attrs["steps_done"] == 500  # stopped after the first chunk


def test_det_sign_change_is_an_event(paper_exact):
    ds = auvsim.simulate(paper_exact.updated({"events": {"det_threshold": 0.0}, "integrator": {"t_final": 5.0}}))
    assert ds.attrs["event"] == "decoupling_singularity"
    det = ds["decoupling_det"].values
    assert np.all(det[:-1] > 0)  # positive until the step where it changed sign


def test_interrupt_keeps_partial_result(on_spiral):
    class InterruptAfterFirstChunk:
        name = "interrupting"

        def __init__(self):
            self.inner = get_backend("compiled")
            self.calls = 0
            self.evaluate = self.inner.evaluate

        def rollout(self, **arguments):
            self.calls += 1
            if self.calls > 1:
                raise KeyboardInterrupt
            return self.inner.rollout(**arguments)

    ds = auvsim.simulate(on_spiral.updated({"integrator": {"t_final": 30.0}}), backend=InterruptAfterFirstChunk(),
                         chunk_steps=250)
    assert ds.attrs["event"] == "interrupted"
    assert ds["time"].values[-1] == pytest.approx(2.5)
    assert ds.sizes["time"] == 251


def test_cli_saves_result_of_a_run_that_ends_early(tmp_path, capsys):
    scenario = tmp_path / "singular.toml"
    scenario.write_text(
        "[initial]\nposition = [0.0, 100.0, 0.0]\nvelocity = [1.0, 0.0, 0.0, 0.0, 0.0]\n"
        "attitude_deg = [-5.710593137499643, 0.0]\n[limits]\ntau_max = [500.0, 100.0, 100.0]\n"
        "[integrator]\nt_final = 3.0\n[events]\ntheta_limit_deg = 5.0\n"
        "[output]\nfigures = false\n")
    sc = auvsim.load_scenario(scenario)
    out = tmp_path / "out"
    status = cli.main(["run", str(scenario), "--out", str(out), "--no-progress"])
    assert status == 0
    text = capsys.readouterr().out
    ds = results.load(out / "result.nc")
    metrics = json.loads((out / "metrics.json").read_text())
    assert ds.attrs["event"] == metrics["event"]["name"] == "theta_limit"
    assert "theta_limit" in text
    assert metrics["completed"] is False and metrics["t_end"] < sc.integrator.t_final
