"""Results: labeled dataset, NetCDF round trip, CSV export."""

import numpy as np

import auvsim
from auvsim.core import results


def test_every_recorded_variable_has_units_and_description(on_spiral):
    ds = auvsim.simulate(on_spiral.updated({"integrator": {"t_final": 1.0}}))
    for name in list(ds.data_vars) + ["time"]:
        assert ds[name].attrs["units"], name
        assert ds[name].attrs["long_name"], name
    assert set(auvsim.STATE_NAMES) <= set(ds.data_vars)
    assert set(auvsim.OUTPUT_NAMES) <= set(ds.data_vars)


def test_netcdf_and_csv_round_trip(on_spiral, tmp_path):
    ds = auvsim.simulate(on_spiral.updated({"integrator": {"t_final": 2.0}}))
    back = results.load(results.save(ds, tmp_path / "r.nc"))
    for name in ds.data_vars:
        np.testing.assert_array_equal(back[name].values, ds[name].values)
    assert back.attrs["completed"] == 1 and back.attrs["variant"] == "exact_bio"
    table = np.loadtxt(results.to_csv(ds, tmp_path / "r.csv"), delimiter=",", skiprows=1)
    series = [n for n in ds.data_vars if ds[n].dims == ("time",)]
    assert table.shape == (ds.sizes["time"], 1 + len(series)) and len(series) > 60
    np.testing.assert_allclose(table[:, 1], ds["x"].values, rtol=1e-9)


def test_csv_makes_its_folder_as_netcdf_does(tmp_path):
    ds = auvsim.simulate(auvsim.load_scenario("on_spiral").updated({"integrator": {"t_final": 0.05}}))
    path = results.to_csv(ds, tmp_path / "new" / "folder" / "result.csv")
    assert path.read_text().startswith("time [s],")
