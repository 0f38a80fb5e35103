"""docs/extending.md, followed: a toy reference type (§2) and a toy metric (§3), added through exactly the
steps the page gives, in the test only (registered with monkeypatch, as the page's files would hold them)."""

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import auvsim
from auvsim import checks, libm
from auvsim.checks import POSITIVE, number, setting
from auvsim.core import metrics, simulation
from auvsim.metric_spec import Metric, Value
from auvsim.scenario import reference
from auvsim.signals import references
from auvsim.signals.references import COLUMN, Reference, jet_output


# --- §2 step 1: the trajectory (what auvsim/signals/references.py would hold) ----------------------
@dataclass(frozen=True)
class Sway(Reference):
    """x = x0 + v t, y = y0 + a sin(w t), z = z0: a level line with a sinusoidal sway."""

    start: tuple = (10.0, 90.0, 10.0)
    speed: float = 1.0
    amplitude: float = 2.0
    omega: float = 0.05
    corners: tuple = (("mid", 10.0),)

    def jet(self, t, out=None):
        t = np.asarray(t, dtype=float)
        out = jet_output(t.size, out)
        a, w = self.amplitude, self.omega
        s, c = libm.sin(w * t), libm.cos(w * t)  # elementary functions from auvsim.libm
        out[:, COLUMN[0][0]] = self.start[0] + self.speed * t
        out[:, COLUMN[0][1]] = self.start[1] + a * s
        out[:, COLUMN[0][2]] = self.start[2]
        out[:, COLUMN[1][0]] = self.speed
        out[:, COLUMN[1][1]] = a * w * c
        out[:, COLUMN[2][1]] = -a * w * w * s
        out[:, COLUMN[3][1]] = -a * w * w * w * c
        return out


# --- §2 step 2: its settings (what auvsim/scenario/reference.py would hold) ------------------------
@dataclass(frozen=True)
class SwayReference(reference.ReferenceSettings):
    """type = "sway": a level line with a sinusoidal sway."""

    type: str = setting("sway", checks.STRING)
    speed: float = setting(1.0, number(**POSITIVE), "m/s", "speed along x")
    amplitude: float = setting(2.0, number(), "m", "sway amplitude")
    omega: float = setting(0.05, number(**POSITIVE), "rad/s", "sway angular rate")

    def build(self, where):
        return Sway(speed=self.speed, amplitude=self.amplitude, omega=self.omega)


@pytest.fixture
def sway_type(monkeypatch):
    # §2 step 3: its entry in REFERENCE_TYPES
    monkeypatch.setitem(reference.REFERENCE_TYPES, "sway", SwayReference)
    return SwayReference


def test_a_new_reference_type_through_the_documented_steps(sway_type):
    base = auvsim.load_scenario("paper_remedied")
    sc = base.updated({"reference": {"type": "sway", "amplitude": 3.0, "initial_blend_time": 0.0},
                       "integrator": {"t_final": 20.0}})
    assert isinstance(sc.reference, SwayReference) and sc.reference.amplitude == 3.0
    assert sc.trajectory.corners == (("mid", 10.0),)
    ds = auvsim.simulate(sc, progress=False)
    t = ds["time"].values
    # the jet reached the loop: the recorded reference is the toy's, and the vehicle follows it
    np.testing.assert_array_equal(ds["x_d"].values, 10.0 + t)
    np.testing.assert_allclose(ds["y_d"].values, 90.0 + 3.0 * np.sin(0.05 * t), rtol=0, atol=1e-12)
    assert ds.attrs["completed"] and 0.0 < float(np.max(ds["E"].values)) < 0.5  # it starts on the line and follows
    with pytest.raises(auvsim.ScenarioError, match="reference.radius: not used by type 'sway'"):
        base.updated({"reference": {"type": "sway", "radius": 1.0}})
    # a blended start onto the new type needs nothing more
    blended = base.updated({"reference": {"type": "sway", "initial_blend_time": 5.0}, "integrator": {"t_final": 8.0}})
    assert isinstance(blended.trajectory, references.ShapedStart)


def test_without_the_registration_the_type_is_refused():
    with pytest.raises(auvsim.ScenarioError, match="reference.type: is 'sway'"):
        auvsim.load_scenario("paper_remedied").updated({"reference": {"type": "sway"}})


# --- §3: a metric, declared once (what auvsim/core/metrics.py's METRICS would hold) -----------------
E_MEAN = Metric(("tracking", "E_mean"), "E_mean", "m", "time-averaged E over the run",
                Value(lambda r: r.monitor.total("E") / float(np.sum(r.monitor.counts)), reads={"sum": ("E",)}))


@pytest.fixture
def e_mean(monkeypatch):
    monkeypatch.setattr(metrics, "METRICS", metrics.METRICS + (E_MEAN,))
    return E_MEAN


def test_a_new_metric_through_the_documented_step(e_mean):
    sc = auvsim.load_scenario("paper_remedied").updated({"integrator": {"t_final": 30.0}})
    ds, m = simulation.simulate_with_metrics(sc, progress=False)
    want = float(np.mean(ds["E"].values))
    assert m["tracking"]["E_mean"] == pytest.approx(want, rel=1e-12)
    # derived: the flat metric, its campaign units, and what a metrics-only run accumulates
    assert metrics.flatten(m)["E_mean"] == m["tracking"]["E_mean"]
    assert metrics.METRIC_INFO["E_mean"] == ("m", "time-averaged E over the run")
    assert "E" in metrics.MONITOR_STATISTICS["sum"]
    only = simulation.simulate_metrics(sc)
    assert only["tracking"]["E_mean"] == m["tracking"]["E_mean"]
    assert list(m["tracking"])[-1] == "E_mean"  # after the common tracking metrics, in declaration order


def test_the_new_metric_becomes_a_campaign_variable(e_mean, tmp_path):
    from auvsim import campaign  # noqa: PLC0415

    spec = campaign.from_dict({"campaign": {"base": "paper_remedied", "samples": 2, "seed": 3, "t_final": 20.0},
                               "vary": {"controller.k": {"distribution": "uniform", "low": [1.8, 0.45, 0.9, 0.45, 0.45],
                                                          "high": [2.2, 0.55, 1.1, 0.55, 0.55]}}},
                              source="<test>")
    ds = campaign.run(spec, tmp_path / "c", executor="threads", workers=1, progress=False)
    assert ds["E_mean"].attrs["units"] == "m" and np.all(np.isfinite(ds["E_mean"].values))
    assert np.all(ds["E_mean"].values < ds["E_max"].values)


def test_without_the_declaration_there_is_no_such_metric():
    assert "E_mean" not in metrics.METRIC_INFO
    assert dataclasses.is_dataclass(E_MEAN) and math.isfinite(1.0)


REPO = Path(__file__).resolve().parent.parent
PAGE = (REPO / "docs" / "extending.md").read_text()


def test_the_page_names_files_that_exist():
    """Every path the page names is in the repository (a ``<plant>`` placeholder: its folder is)."""
    paths = re.findall(r"`((?:auvsim|derivation|tests|generated|docs)/[\w/.<>-]*)`", PAGE)
    assert len(paths) >= 25
    for path in paths:
        target = REPO / (path.split("<")[0].rsplit("/", 1)[0] if "<" in path else path)
        assert target.exists(), f"docs/extending.md names {path}, which does not exist"


def test_the_page_names_what_the_code_defines():
    """Every name the page puts in code type is defined in auvsim/ or derivation/: a module, a function, a
    class, a constant, a field or a method (the page cannot name what was renamed)."""
    source = "\n".join(p.read_text() for folder in ("auvsim", "derivation") for p in (REPO / folder).rglob("*.py"))
    modules = {p.stem for folder in ("auvsim", "derivation") for p in (REPO / folder).rglob("*.py")}
    modules |= {p.name for folder in ("auvsim", "derivation") for p in (REPO / folder).rglob("*") if p.is_dir()}
    names = set()
    for token in re.findall(r"`([^`]+)`", PAGE):
        if "/" in token or " " in token or token.startswith(("[", '"')):
            continue
        last = token.split("(")[0].rstrip("=").split(".")[-1]
        if re.fullmatch(r"[A-Za-z_]\w*", last):
            names.add(last)
    assert len(names) >= 40
    python = {"super", "json", "toml", "exp", "sin", "power", "aux", "type"}  # Python's, NumPy's or a key's
    for name in sorted(names - python):
        defined = name in modules or f'name == "{name}"' in source or re.search(  # (a module's __getattr__)
            rf"^\s*(def|class) {name}\b|^\s*{name}\s*[:=]|\b{name}=", source, re.M)
        assert defined, f"docs/extending.md names `{name}`, which nothing in auvsim/ or derivation/ defines"
