"""The command line writes every promised output; the fallback warns."""

import json

import numpy as np
import pytest

import auvsim
from auvsim.commands import cli
from auvsim.core import backend, results

FIGURES = ("path_3d", "path_xy", "path_xz", "errors", "velocities", "inputs", "regulation")


def test_run_writes_result_metrics_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    status = cli.main(["run", "paper_exact", "--out", str(out), "--t-final", "5", "--csv", "--no-progress"])
    assert status == 0
    stdout = capsys.readouterr().out
    assert "decoupling_singularity" in stdout  # the exact law ends with this event (docs/law.md §5)
    ds = results.load(out / "result.nc")
    assert ds.attrs["scenario"] == "paper_exact" and ds.attrs["event"] == "decoupling_singularity"
    assert ds["tau_u"].attrs["units"] == "N" and "long_name" in ds["E"].attrs
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["event"]["name"] == "decoupling_singularity"
    assert set(metrics["corners"]) == set("abcdef")
    assert metrics["corners"]["a"]["E_max"] is None  # not reached
    assert metrics["inputs"]["tau_u"]["peak_commanded"] > 1000.0
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    header = (out / "result.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],x [m],")


def test_metrics_per_corner_are_those_of_every_step(on_spiral):
    """Metrics come from the online monitor: a run recorded every 10th step has the metrics of
    every step (not of its record), equal to those computed from a record of every step."""
    sc = on_spiral.updated({"integrator": {"t_final": 1100.0}, "limits": {"tau_max": [500.0, 100.0, 100.0]},
                            "events": {"det_threshold": 0.0, "det_sign_change": False}})
    from auvsim.core import metrics  # noqa: PLC0415

    sparse = auvsim.simulate(sc, record_every=10)
    full = auvsim.simulate(sc, record_every=1)
    m = metrics.compute(sparse, sc)
    t, E = full["time"].values, full["E"].values
    window = (t >= 1000.0) & (t < 1050.0)
    assert m["corners"]["a"]["E_max"] == E[window].max()
    t10, E10 = sparse["time"].values, sparse["E"].values
    assert m["corners"]["a"]["E_max"] > E10[(t10 >= 1000.0) & (t10 < 1050.0)].max()  # the record misses the peak
    assert m["corners"]["c"]["E_max"] is None
    assert m["tracking"]["E_max_after_100s"] == E[t >= 100.0].max()
    assert m["tracking"]["E_rms"] == pytest.approx(np.sqrt(np.mean(E**2)), rel=1e-12)
    assert m["inputs"]["tau_u"]["limit"] == 500.0
    beyond = np.count_nonzero(np.abs(full["tau_u_cmd"].values) > 500.0) * 0.01
    assert m["inputs"]["tau_u"]["time_beyond_limit_s"] == pytest.approx(beyond) and beyond > 0
    assert m["inputs"]["tau_u"]["peak_commanded"] == np.abs(full["tau_u_cmd"].values).max()
    assert m["velocity_errors"]["e_r"]["peak"] == np.abs(full["e_r"].values).max()
    assert m == metrics.compute(full, sc) | {"wall_time_s": m["wall_time_s"]}
    json.loads(metrics.to_json(m))  # strict JSON


def test_the_rms_of_the_applied_inputs_is_that_of_the_inputs_within_the_limits(on_spiral):
    """Guards metrics.json ``inputs.tau_<a>.rms_applied`` (campaign: ``tau_<a>_rms_applied``): the RMS of the
    *applied* input, the commanded tau of Eq. (29)-(30) after the limits tau_max (docs/environment.md §4), not
    of the command. Independent expectation: sqrt(mean(tau^2)) of a record of every step, as E_rms above.
    The limits cut the command here, so an RMS of the command instead of the applied input fails."""
    sc = on_spiral.updated({"integrator": {"t_final": 1100.0}, "limits": {"tau_max": [500.0, 100.0, 100.0]},
                            "events": {"det_threshold": 0.0, "det_sign_change": False}})
    from auvsim.core import metrics  # noqa: PLC0415

    full = auvsim.simulate(sc, record_every=1)
    m = metrics.compute(full, sc)
    cut = []
    for i, a in enumerate("uqr"):
        applied, commanded = full[f"tau_{a}"].values, full[f"tau_{a}_cmd"].values
        assert np.all(np.abs(applied) <= sc.limits.tau_max[i]), a  # the applied input is within its limit
        rms = np.sqrt(np.mean(applied**2))
        assert m["inputs"][f"tau_{a}"]["rms_applied"] == pytest.approx(rms, rel=1e-12), a
        cut.append(np.sqrt(np.mean(commanded**2)) > 1.001 * rms)
    assert any(cut), "the limits do not cut the command: the check has no teeth"


def test_fallback_warns_and_matches(monkeypatch, paper_exact):
    def broken():
        raise ImportError("simulated missing extension")

    backend.get_backend.cache_clear()
    monkeypatch.setattr(backend, "CompiledBackend", broken)
    try:
        with pytest.warns(RuntimeWarning, match="falling back to in-process CasADi"):
            be = backend.get_backend("auto")
        assert be.name == "casadi"
    finally:
        backend.get_backend.cache_clear()
    a = auvsim.evaluate(paper_exact, 1.0, paper_exact.initial_state(), backend=be)
    b = auvsim.evaluate(paper_exact, 1.0, paper_exact.initial_state(), backend="compiled")
    np.testing.assert_allclose(a["tau"], b["tau"], rtol=1e-13)


def test_import_from_the_source_folder_works_or_says_what_to_do(tmp_path):
    """`python -c "import auvsim"` in a clone's root imports the source folder, which has no
    `_generated/` and (without an editable install) no extension: it must still work."""
    import shutil  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    repo = Path(__file__).resolve().parent.parent
    clone = tmp_path / "clone"
    for folder in ("auvsim", "derivation", "generated"):
        shutil.copytree(repo / folder, clone / folder, ignore=shutil.ignore_patterns("_generated", "*.so"))
    code = ("import warnings, auvsim\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    warnings.simplefilter('always')\n"
            "    out = auvsim.evaluate('paper_exact', 0.0, auvsim.load_scenario('paper_exact').initial_state())\n"
            "print(auvsim.__file__, auvsim.manifest.from_source_tree(), round(out['tau'][0]))\n"
            "print(' '.join(str(x.message) for x in w))\n")
    # -S: no site processing, so an editable install's import hook cannot take over; the
    # dependencies come from site-packages by path, auvsim from the clone's source folder.
    import os  # noqa: PLC0415
    import sysconfig  # noqa: PLC0415

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(clone), sysconfig.get_paths()["purelib"],
                                                       sysconfig.get_paths()["platlib"]]))
    proc = subprocess.run([sys.executable, "-S", "-c", code], cwd=clone, capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    first, warning = proc.stdout.splitlines()[:2]
    path, from_source, tau_u = first.split()
    assert path.startswith(str(clone)) and from_source == "True"
    assert tau_u == "-2134"  # the exact law's initial demand (docs/law.md §5), by the CasADi fallback
    assert "source folder" in warning and "outside the repository" in warning
