"""The hardening pass, second round (issue 22): every bad input is one line before any work.

Each case was accepted, hung or ended in a traceback before its fix.
"""

import time

import pytest

from auvsim.commands import cli


def _one_line_error(capsys, argv, words, within_s=15):
    started = time.perf_counter()
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - started < within_s  # refused before the work
    assert err.startswith("auvsim: error: ") and err.count("\n") == 1, err
    assert words in err, err


# --- item 6: the animation's options, before the simulation -----------------------------
@pytest.mark.parametrize("options, words", [
    (["--fps", "0"], "--fps: must be a finite positive number"),
    (["--zoom", "-1"], "--zoom: must be a finite positive number"),
    (["--speed", "nan"], "--speed: must be a finite positive number"),
    (["--corner-speed", "inf"], "--corner-speed: must be a finite positive number"),
    (["--fps", "1e9"], "--fps: at most 240"),
    (["--speed", "1e-9", "--corner-speed", "1e-9"], "frames (at most 100,000)"),
])
def test_run_animate_options_are_checked_before_the_run(tmp_path, capsys, options, words):
    # paper_remedied's whole run: a refusal within seconds did not simulate it and draw its figures
    _one_line_error(capsys, ["run", "--out", str(tmp_path / "o"), "--animate", "--no-progress", *options], words)
    assert not (tmp_path / "o" / "result.nc").exists()


@pytest.fixture(scope="module")
def short_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("short")
    assert cli.main(["run", "on_spiral", "--t-final", "4", "--out", str(out), "--no-figures", "--no-progress"]) == 0
    return out / "result.nc"


@pytest.mark.parametrize("options, words", [
    (["--start", "nan"], "--start: must be a finite time"),
    (["--stop", "inf"], "--stop: must be a finite time"),
    (["--out", ""], "--out: the path is empty"),
    (["--out", "a" * 250 + ".gif"], "a file name of 254 bytes; at most"),
    (["--fps", "1e9"], "--fps: at most 240"),
])
def test_animate_options_are_checked(short_result, capsys, options, words):
    _one_line_error(capsys, ["animate", str(short_result), "--no-progress", *options], words)


@pytest.mark.parametrize("out, words", [
    ("", "--out: the path is empty"),
    ("a" * 300, "File name too long"),
    ("a" * 300 + "/b", "File name too long"),
])
def test_run_output_names_are_checked(tmp_path, capsys, monkeypatch, out, words):
    monkeypatch.chdir(tmp_path)
    _one_line_error(capsys, ["run", "on_spiral", "--t-final", "2", "--out", out, "--no-progress"], words)
    assert not (tmp_path / "result.nc").exists()


# --- hangs and poles in expressions -------------------------------------------------------
TOWER = "t + (((((((((9**8)**8)**8)**8)**8)**8)**8)**8)**8)**8"


@pytest.mark.parametrize("section", ["reference", "current"])
def test_an_exponent_tower_is_refused_at_once(tmp_path, section):
    from auvsim import load_scenario
    from auvsim.exceptions import ScenarioError

    path = tmp_path / "tower.toml"
    table = {"reference": f'[reference]\ntype = "expression"\nx = "{TOWER}"\ny = "0"\nz = "10"\n',
             "current": f'[current]\ntype = "expression"\nn = "{TOWER}"\n'}[section]
    path.write_text(f'[scenario]\nbase = "on_spiral"\n{table}')
    started = time.perf_counter()
    with pytest.raises(ScenarioError, match=r"is beyond \+-1e308"):
        load_scenario(path)
    assert time.perf_counter() - started < 5  # 8 levels took 30 s, 10 levels a billion digits


@pytest.mark.parametrize("section, text, at", [
    ("reference", "tan(t)", "1.5708"),
    ("reference", "t + 1/(t - 0.50001)", "0.50001"),  # between two steps and two points of the check grid
    ("reference", "t + sqrt(1.25 - t)", "1.25"),  # the edge of its domain
    ("current", "0.1*tan(t/10)", "15.708"),
])
def test_a_pole_between_the_steps_is_refused(tmp_path, monkeypatch, section, text, at):
    """SymPy proves where it is not continuous. Its deadline (2 s) is lengthened here: on a loaded machine the
    proof ran out of time and the grid's scan refused the file instead, with its own message (CI, 2026-12-25)."""
    from auvsim import load_scenario
    from auvsim.exceptions import ScenarioError
    from auvsim.signals import expressions

    monkeypatch.setattr(expressions, "CONTINUITY_DEADLINE_S", 60.0)

    path = tmp_path / "pole.toml"
    table = {"reference": f'[reference]\ntype = "expression"\nx = "{text}"\ny = "0.5*t"\nz = "10"\n',
             "current": f'[current]\ntype = "expression"\nn = "{text}"\n'}[section]
    path.write_text(f'[scenario]\nbase = "on_spiral"\n{table}[integrator]\nt_final = 20.0\n')
    with pytest.raises(ScenarioError, match=rf"{section}\..*is not continuous at t = {at} s"):
        load_scenario(path)


# --- memory and disk, estimated or said in one line ------------------------------------------
TRAJECTORIES = """
[campaign]
name = "traj"
base = "paper_remedied"
design = "random"
samples = 80
seed = 7
keep = "trajectories"
record_every = {k}

[vary."vehicle.m11"]
distribution = "uniform"
scale = "relative"
low = 0.8
high = 1.2

[compare]
"controller.regulator" = ["bio", "linear"]
"""


def test_kept_trajectories_that_do_not_fit_are_refused_with_an_interval_that_fits(tmp_path):
    from auvsim.campaign import design, execute, spec
    from auvsim.exceptions import ArgumentError

    path = tmp_path / "traj.toml"
    path.write_text(TRAJECTORIES.format(k=1))
    c = spec.load(path)
    plan = design.plan(c)
    allowed = 3e9  # a 3 GB address-space limit: the runs ended in a MemoryError, and so did the rerun
    with pytest.raises(ArgumentError, match=r"record_every = 1: 160 runs .* record_every = (\d+) or more fits") as e:
        execute.check_trajectory_memory(c, plan, workers=2, allowed=allowed)
    proposal = int(str(e.value).split("record_every = ")[-1].split()[0])
    path.write_text(TRAJECTORIES.format(k=proposal))
    c = spec.load(path)
    execute.check_trajectory_memory(c, design.plan(c), workers=2, allowed=allowed)  # fits


@pytest.mark.parametrize("argv, words", [
    (["--max-record-mb", "1e-9"], "below the smallest record of a run (2.8 kB"),
    (["--max-record-mb", "1"], "needs 147.2 MB of memory (limit 1.0 MB"),
])
def test_record_limits_say_what_fits(tmp_path, capsys, argv, words):
    _one_line_error(capsys, ["run", "--out", str(tmp_path / "o"), "--no-progress", *argv], words)


def test_a_shaped_start_too_fine_to_hold_is_refused(tmp_path, capsys):
    path = tmp_path / "fine.toml"
    path.write_text('[scenario]\nbase = "paper_remedied"\n[integrator]\nh = 1e-7\nt_final = 60.0\n')
    # 6e8 steps recorded every 1e8: a record of 7 rows, but 1.2e9 rows of the shaped start's weights (MemoryError)
    _one_line_error(capsys, ["run", str(path), "--record-every", "100000000", "--out", str(tmp_path / "o")],
                    "1,200,000,001 rows of weights")


def test_a_step_count_beyond_a_billion_is_refused(tmp_path, capsys):
    path = tmp_path / "tiny.toml"
    path.write_text('[scenario]\nbase = "paper_remedied"\n[integrator]\nh = 1e-12\n')
    _one_line_error(capsys, ["run", str(path), "--record-every", str(10**15), "--out", str(tmp_path / "o")],
                    "makes 1.6e+15 steps of the horizon 1600 s (allowed: at most 1e+09 steps")


def test_a_full_disk_during_the_save_is_one_line_and_keeps_the_previous_result(tmp_path, capsys, monkeypatch):
    import errno

    from auvsim.core import results

    out = tmp_path / "o"
    argv = ["run", "on_spiral", "--t-final", "2", "--out", str(out), "--no-figures", "--no-progress"]
    assert cli.main(argv) == 0
    before = (out / "result.nc").read_bytes()
    capsys.readouterr()

    def full(ds, path, **kw):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(results, "save", full)
    _one_line_error(capsys, argv[:3] + ["4"] + argv[4:], "the disk is full (No space left on device)")
    assert (out / "result.nc").read_bytes() == before
    assert not list(out.glob(".auvsim-staging-*"))


def test_memory_that_no_estimate_foresaw_is_one_line(tmp_path, capsys, monkeypatch):
    from auvsim.core import simulation

    def exhausted(*args, **kw):
        raise MemoryError

    monkeypatch.setattr(simulation, "simulate", exhausted)
    _one_line_error(capsys, ["run", "on_spiral", "--out", str(tmp_path / "o"), "--no-progress"], "out of memory")


# --- tracebacks that are one line now ----------------------------------------------------------
def _scenario_files(folder):
    big = "1" * 401
    files = {
        "big_integer": (f'[vehicle]\nm11 = {big}\n', "vehicle.m11: is an integer of about 401 digits"),
        "big_gain": (f'[controller]\nk = [{big}, 1, 1, 1, 1]\n', "controller.k[0]: is an integer of about 401"),
        "nested": ('[controller]\nk = ' + "[" * 50_000 + "1" + "]" * 50_000 + "\n", "nests arrays or tables too"),
        "blend": ('[reference]\ninitial_blend_time = 1e308\n', "reference.initial_blend_time: is 1e+308"),
        "waves": ('[disturbance]\nwaves = "jonswap"\nsignificant_height = 1e300\n',
                  "disturbance.significant_height: is 1e+300"),
        "heading": ('[initial]\nattitude_deg = [0, 1e300]\n', "initial.attitude_deg[1]: is 1e+300"),
        "name": ('[scenario]\nname = "' + "n" * 10_000_000 + '"\n', "is 10,000,000 characters long"),
    }
    out = {}
    for key, (text, words) in files.items():
        head = '[scenario]\nbase = "on_spiral"\n'
        body = text.replace("[scenario]\n", "") if text.startswith("[scenario]") else text
        path = folder / f"{key}.toml"
        path.write_text(head + body if not text.startswith("[scenario]") else head + body)
        out[key] = (path, words)
    for i in range(2000):  # a chain of 2000 bases (RecursionError)
        (folder / f"chain{i}.toml").write_text(f'[scenario]\nbase = "{f"chain{i + 1}.toml" if i < 1999 else "on_spiral"}"\n')
    out["chain"] = (folder / "chain0.toml", "at most 32 bases in a chain")
    (folder / "broken.toml").write_text("[scenario\nname = 1\n")
    (folder / "on_broken.toml").write_text('[scenario]\nbase = "broken.toml"\n')
    out["invalid_base"] = (folder / "on_broken.toml", "on_broken.toml: scenario.base: 'broken.toml': ")
    return out


@pytest.fixture(scope="module")
def scenario_files(tmp_path_factory):
    return _scenario_files(tmp_path_factory.mktemp("files"))


@pytest.mark.parametrize("key", ["big_integer", "big_gain", "nested", "blend", "waves", "heading", "name", "chain",
                                 "invalid_base"])
def test_bad_scenario_files_are_one_line(scenario_files, tmp_path, capsys, key):
    path, words = scenario_files[key]
    _one_line_error(capsys, ["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"], words)


@pytest.mark.parametrize("changes, words", [
    ({"plant": {"parameters": {"rho": -1026}}}, "rho: is -1026 kg/m^3 (allowed: 950 to 1100: the density of water"),
    ({"plant": {"parameters": {"X_udot": 3}}}, "X_udot: is 3 kg (allowed: <= 0: an added mass"),
    ({"plant": {"parameters": {"m": 0}}}, "m: is 0 kg (allowed: > 0"),
    ({"plant": {"fin_angle_max_deg": [400, 400]}}, "plant.fin_angle_max_deg[0]: is 400"),
])
def test_physical_parameters_have_physical_ranges(changes, words):
    import auvsim

    with pytest.raises(auvsim.ScenarioError) as raised:
        auvsim.load_scenario("remus100").updated(changes)
    assert words in str(raised.value)


def _deep(n):
    table = 1
    for _ in range(n):
        table = {"a": table}
    return table


@pytest.mark.parametrize("call, words", [
    (lambda sc: sc.updated({1: {"h": 0.01}}), "the key 1 (int) is not a string"),
    (lambda sc: sc.updated({"integrator": {2: 0.01}}), "integrator: the key 2 (int) is not a string"),
    (lambda sc: sc.updated({"vehicle": {"m11": 10**400}}), "vehicle.m11: is an integer of about 401 digits"),
    (lambda sc: sc.updated({"vehicle": {"m11": 10**5000}}), "vehicle.m11: is an integer of about 5001 digits"),
    (lambda sc: sc.updated({"controller": _deep(5000)}), "tables nested more than 16 deep"),
    (lambda sc: sc.updated({"controller": _deep(50)}), "tables nested more than 16 deep"),
    (lambda sc: __import__("auvsim").simulate(sc, backend=42), "backend must be 'auto', 'compiled', 'casadi'"),
    (lambda sc: __import__("auvsim").simulate(sc, backend="gpu"), "unknown backend 'gpu'"),
    (lambda sc: __import__("auvsim").evaluate(sc, 0.0, sc.initial_state(), hold=list(range(1000))),
     "hold has 1000 entries; expected 15: hold, tau_hold_u"),
])
def test_bad_python_calls_raise_the_projects_error_naming_the_argument(on_spiral, call, words):
    from auvsim.exceptions import AuvsimError

    with pytest.raises(AuvsimError) as raised:
        call(on_spiral.updated({"integrator": {"t_final": 1.0}}))
    assert words in str(raised.value)


@pytest.fixture(scope="module")
def damaged_results(short_result, tmp_path_factory):
    import h5py
    import numpy as np
    import xarray as xr

    folder = tmp_path_factory.mktemp("damaged")
    ds = xr.open_dataset(short_result, engine="h5netcdf").load()
    without = ds.copy()
    del without.attrs["scenario_json"]
    without.to_netcdf(folder / "without.nc", engine="h5netcdf")
    invalid = ds.copy()
    invalid.attrs["scenario_json"] = "{not json"
    invalid.to_netcdf(folder / "invalid.nc", engine="h5netcdf")
    with h5py.File(folder / "plain.h5", "w") as f:
        f["x"] = np.arange(3)
    return folder


@pytest.mark.parametrize("command", ["report", "animate"])
@pytest.mark.parametrize("name, words", [("without.nc", "no scenario_json attribute"),
                                         ("invalid.nc", "its scenario_json attribute is not valid JSON"),
                                         ("plain.h5", "not an auvsim result")])
def test_results_without_their_scenario_are_one_line(damaged_results, tmp_path, capsys, command, name, words):
    import warnings

    out = str(tmp_path / ("a.gif" if command == "animate" else "page"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # h5netcdf's warning of its changed default came before the error
        _one_line_error(capsys, [command, str(damaged_results / name), "--out", out], words)


@pytest.mark.parametrize("where, words", [("file", "is an existing file, not a folder"),
                                          ("proc", "cannot be created")])
def test_generate_checks_its_folder_first(tmp_path, capsys, where, words):
    target = tmp_path / "afile"
    target.write_text("x")
    _one_line_error(capsys, ["generate", "--out", str(target) if where == "file" else "/proc/auvsim/generated"],
                    words, within_s=5)


@pytest.mark.parametrize("address, words", [("not an address", "cannot connect (ValueError"),
                                            ("tcp://127.0.0.1:1", "cannot connect (OSError: Timed out")])
def test_a_bad_scheduler_address_is_one_line(tmp_path, capsys, monkeypatch, address, words):
    from auvsim.campaign import execute

    # the connection's timeout, 10 s in use, shortened: the same refusal without the wait (issue 26)
    monkeypatch.setattr(execute, "CONNECT_TIMEOUT_S", 1)
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\ndesign = "random"\nsamples = 2\nt_final = 2.0\n'
                    '[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\nlow = 0.9\nhigh = 1.1\n')
    _one_line_error(capsys, ["campaign", str(path), "--out", str(tmp_path / "o"), "--scheduler", address,
                             "--no-progress"], f"--scheduler {address}: {words}", within_s=40)


def test_a_campaign_of_fewer_tasks_than_workers_says_so(tmp_path):
    from auvsim import campaign

    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\ndesign = "random"\nsamples = 4\nruns_per_task = 20\n'
                    't_final = 1.0\n[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\n'
                    'low = 0.9\nhigh = 1.1\n')
    lines = []
    campaign.run(campaign.load(path), tmp_path / "o", workers=2, progress=False, log=lines.append)
    assert lines == ["1 task to run on 2 workers: at most 1 at once (runs_per_task = 20; a smaller one spreads "
                     "the runs)"]
    lines.clear()
    campaign.run(campaign.load(path), tmp_path / "o", workers=2, progress=False, log=lines.append)
    assert lines == [f"resuming {tmp_path / 'o'}: 1 of 1 tasks are stored and verified; running 0"]


def test_a_pole_that_sympy_does_not_decide_in_time_is_found_between_two_half_steps(tmp_path):
    """tan(t) over 1600 s has 509 poles; SymPy's deadline passes, and the scan at the loop's half step finds
    the first: the position moves against its rate at both samples."""
    from auvsim import load_scenario
    from auvsim.exceptions import ScenarioError

    path = tmp_path / "tan.toml"
    path.write_text('[scenario]\nbase = "on_spiral"\n[reference]\ntype = "expression"\nx = "t + 0.001*tan(t)"\n'
                    'y = "0.5*t"\nz = "10"\n[integrator]\nt_final = 1600.0\n')
    with pytest.raises(ScenarioError, match=r"has a pole between t = 1.57 s and 1.575 s"):
        load_scenario(path)


def test_a_campaign_that_reaches_no_corner_says_so(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text('[campaign]\nbase = "on_spiral"\ndesign = "random"\nsamples = 2\nt_final = 2.0\n'
                    '[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\nlow = 0.9\nhigh = 1.1\n')
    assert cli.main(["campaign", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "no run reaches a right-angle corner" in captured.out and "0.0 %" not in captured.out.split("complete;")[1]
    assert "warning: no run reaches a right-angle corner" in captured.err
    assert "**No run reaches a right-angle corner**" in (tmp_path / "o" / "report.md").read_text()


@pytest.mark.parametrize("design, samples, extra, runs", [
    ("random", 5, "", 5), ("lhs", 6, "", 6), ("sobol", 8, "", 8), ("saltelli", 4, "", 4 * (2 + 2)),
    ("random", 3, '[compare]\n"controller.regulator" = ["bio", "linear"]\n', 6),
    ("grid", None, '[grid]\n"vehicle.m11" = [180.0, 185.0, 190.0]\n', 3 * 2),
])
def test_the_run_count_is_the_plans_without_building_it(tmp_path, design, samples, extra, runs):
    from auvsim.campaign import design as campaign_design
    from auvsim.campaign import spec

    head = f'[campaign]\nbase = "on_spiral"\ndesign = "{design}"\nt_final = 2.0\n'
    head += f"samples = {samples}\n" if samples else "replicates = 2\n"
    vary = "" if design == "grid" else ('[vary."vehicle.m11"]\ndistribution = "uniform"\nscale = "relative"\n'
                                        'low = 0.9\nhigh = 1.1\n[vary."vehicle.m22"]\ndistribution = "uniform"\n'
                                        'scale = "relative"\nlow = 0.9\nhigh = 1.1\n')
    path = tmp_path / "c.toml"
    path.write_text(head + vary + extra)
    c = spec.load(path)
    assert c.run_count == len(campaign_design.plan(c).runs) == runs


@pytest.mark.parametrize("table", ['samples = 10000000\n[vary."vehicle.m11"]\ndistribution = "uniform"\n'
                                   'scale = "relative"\nlow = 0.9\nhigh = 1.1\n',
                                   '[grid]\n"vehicle.m11" = [' + ", ".join(str(150 + i) for i in range(100))
                                   + ']\n"vehicle.m22" = [' + ", ".join(str(150 + i) for i in range(100))
                                   + ']\n"vehicle.m33" = [' + ", ".join(str(150 + i) for i in range(100)) + ']\n'])
def test_a_campaign_too_large_to_plan_is_refused_at_once(tmp_path, capsys, table):
    design = "random" if "samples" in table else "grid"
    path = tmp_path / "big.toml"
    path.write_text(f'[campaign]\nbase = "on_spiral"\ndesign = "{design}"\nt_final = 2.0\n' + table)
    _one_line_error(capsys, ["campaign", str(path), "--out", str(tmp_path / "o"), "--no-progress"],
                    "(allowed: at most 200,000 runs", within_s=10)


@pytest.mark.parametrize("text, words", [
    ('[campaign]\nsamples = ' + "1" * 5000 + "\n", "cannot be read: Exceeds the limit"),
    ('[campaign]\nname = ' + "[" * 50_000 + '"a"' + "]" * 50_000 + "\n", "nests arrays or tables too deeply"),
])
def test_bad_campaign_files_are_one_line(tmp_path, capsys, text, words):
    """A campaign file is read as a scenario file is (an integer of 5000 digits, arrays nested 50 000 deep)."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    _one_line_error(capsys, ["campaign", str(path), "--out", str(tmp_path / "o"), "--no-progress"], words)


def test_a_folder_without_a_campaign_result_is_one_line(tmp_path):
    from auvsim import campaign
    from auvsim.exceptions import AuvsimError

    with pytest.raises(AuvsimError, match=r"campaign\.nc: no such file"):
        campaign.load_result(tmp_path)
    (tmp_path / "campaign.nc").write_text("not NetCDF")
    with pytest.raises(AuvsimError, match=r"campaign\.nc: cannot be read as a campaign result"):
        campaign.load_result(tmp_path)
    import auvsim

    ds = auvsim.simulate(auvsim.load_scenario("on_spiral").updated({"integrator": {"t_final": 0.1}}))
    auvsim.core.results.save(ds, tmp_path / "campaign.nc")  # a run's result under the campaign's name
    with pytest.raises(AuvsimError, match=r"campaign\.nc: is not a campaign result"):
        campaign.load_result(tmp_path)
