"""Results as labeled datasets (xarray), with units and descriptions; NetCDF and CSV."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from .. import plants
from ..files import atomic_path

__all__ = ["event_of", "load", "load_result", "save", "scenario_of", "to_csv"]

#: name -> (units, description).  Every recorded variable has an entry: the common ones here, and each
#: plant's own (:attr:`auvsim.plants.base.PlantType.variables`).
VARIABLES = {
    "x": ("m", "north position (NED)"),
    "y": ("m", "east position"),
    "z": ("m", "depth (down positive)"),
    "theta": ("rad", "pitch angle"),
    "psi": ("rad", "yaw angle (unwrapped)"),
    "u": ("m/s", "surge velocity"),
    "v": ("m/s", "sway velocity"),
    "w": ("m/s", "heave velocity"),
    "q": ("rad/s", "pitch rate"),
    "r": ("rad/s", "yaw rate"),
    "S_u": ("m/s", "shunting-model output regulating e_u (Eq. 28)"),
    "S_q": ("rad/s", "shunting-model output regulating e_q (Eq. 28)"),
    "S_r": ("rad/s", "shunting-model output regulating e_r (Eq. 28)"),
    "what_u": ("N", "estimate of the surge disturbance"),
    "what_q": ("N m", "estimate of the pitch disturbance"),
    "what_r": ("N m", "estimate of the yaw disturbance"),
    "xf_q": ("rad/s", "command-filter output tracking q_d"),
    "xf_q_dot": ("rad/s^2", "command-filter derivative (the law's q_d' where derivatives are filtered)"),
    "xf_r": ("rad/s", "command-filter output tracking r_d"),
    "xf_r_dot": ("rad/s^2", "command-filter derivative (the law's r_d' where derivatives are filtered)"),
    "tau_u_cmd": ("N", "surge force commanded by the law, before limits"),
    "tau_q_cmd": ("N m", "pitch moment commanded by the law, before limits"),
    "tau_r_cmd": ("N m", "yaw moment commanded by the law, before limits"),
    "tau_u": ("N", "surge force applied to the plant"),
    "tau_q": ("N m", "pitch moment applied to the plant"),
    "tau_r": ("N m", "yaw moment applied to the plant"),
    "e_x": ("m", "body-frame position error, x (Eq. 6)"),
    "e_y": ("m", "body-frame position error, y (Eq. 6)"),
    "e_z": ("m", "body-frame position error, z (Eq. 6)"),
    "e_theta": ("rad", "pitch error theta - theta_d"),
    "e_psi": ("rad", "yaw error psi - psi_d, wrapped to (-pi, pi]"),
    "e_u": ("m/s", "surge velocity error u - u_d (Eq. 18)"),
    "e_q": ("rad/s", "pitch rate error q - q_d (Eq. 24)"),
    "e_r": ("rad/s", "yaw rate error r - r_d (Eq. 24)"),
    "e_alpha": ("m/s", "virtual velocity error alpha - alpha_d (Eq. 18)"),
    "e_beta": ("m/s", "virtual velocity error beta - beta_d (Eq. 18)"),
    "u_d": ("m/s", "desired surge velocity (Eq. 17)"),
    "q_d": ("rad/s", "desired pitch rate (Eq. 23)"),
    "r_d": ("rad/s", "desired yaw rate (Eq. 23)"),
    "alpha_d": ("m/s", "desired virtual velocity alpha (Eq. 17)"),
    "beta_d": ("m/s", "desired virtual velocity beta (Eq. 17)"),
    "u_d_dot": ("m/s^2", "total time derivative of u_d (automatic differentiation)"),
    "q_d_dot": ("rad/s^2", "total time derivative of q_d at the solved tau"),
    "r_d_dot": ("rad/s^2", "total time derivative of r_d at the solved tau"),
    "alpha_d_dot": ("m/s^2", "total time derivative of alpha_d"),
    "beta_d_dot": ("m/s^2", "total time derivative of beta_d"),
    "q_d_dot_used": ("rad/s^2", "the q_d' the law uses (exact, or the command filter's)"),
    "r_d_dot_used": ("rad/s^2", "the r_d' the law uses (exact, or the command filter's)"),
    "decoupling_det": ("1", "det(I - G) of the implicit law tau = F + G tau (docs/law.md §5)"),
    "G_qu": ("1", "decoupling matrix entry d tau_q / d tau_u"),
    "G_qq": ("1", "decoupling matrix entry d tau_q / d tau_q"),
    "G_qr": ("1", "decoupling matrix entry d tau_q / d tau_r"),
    "G_ru": ("1", "decoupling matrix entry d tau_r / d tau_u"),
    "G_rq": ("1", "decoupling matrix entry d tau_r / d tau_q"),
    "G_rr": ("1", "decoupling matrix entry d tau_r / d tau_r"),
    "V5": ("mixed", "Lyapunov function V5 (Eq. 39, weights c_i/(2 m_ii), docs/law.md §7)"),
    "E": ("m", "overall position error sqrt(e_x^2 + e_y^2 + e_z^2) (Fig. 8)"),
    "theta_d": ("rad", "desired pitch angle (Eq. 5)"),
    "psi_d": ("rad", "desired yaw angle atan2(yd', xd') (Eq. 5, docs/reference.md §3)"),
    "v_t": ("m/s", "horizontal reference speed"),
    "v_p": ("m/s", "reference speed"),
    **{f"tau_act_{a}": (unit, f"actuator output for tau_{a} (first-order lag, when [actuators] is on)")
       for a, unit in (("u", "N"), ("q", "N m"), ("r", "N m"))},
    **{f"tau_{a}_demand": (unit, f"tau_{a} demanded of the actuators (after the zero-order hold)")
       for a, unit in (("u", "N"), ("q", "N m"), ("r", "N m"))},
    **{f"omega_{a}": (unit, f"disturbance on {a} (constant, sinusoids, Gauss-Markov and waves)")
       for a, unit in (("u", "N"), ("v", "N"), ("w", "N"), ("q", "N m"), ("r", "N m"))},
    "current_n": ("m/s", "current velocity, north (earth frame)"),
    "current_e": ("m/s", "current velocity, east (earth frame)"),
    "current_d": ("m/s", "current velocity, down (earth frame)"),
    "current_u": ("m/s", "current velocity along the body x axis"),
    "current_v": ("m/s", "current velocity along the body y axis"),
    "current_w": ("m/s", "current velocity along the body z axis"),
    "u_r": ("m/s", "surge velocity relative to the water"),
    "v_r": ("m/s", "sway velocity relative to the water"),
    "w_r": ("m/s", "heave velocity relative to the water"),
    **{f"meas_{n}": (unit, f"{n} as the controller sees it (measured when [sensors] is on)")
       for n, unit in (("x", "m"), ("y", "m"), ("z", "m"), ("theta", "rad"), ("psi", "rad"), ("u", "m/s"),
                       ("v", "m/s"), ("w", "m/s"), ("q", "rad/s"), ("r", "rad/s"))},
    "x_d": ("m", "reference north position"),
    "y_d": ("m", "reference east position"),
    "z_d": ("m", "reference depth"),
    # the path-frame errors (every family) and the baselines' states and commands (docs/baselines.md)
    "e_along": ("m", "along-track error: p - p_d along the reference's direction p_d'"),
    "e_cross": ("m", "cross-track error: p - p_d to starboard of the reference's path"),
    "e_vertical": ("m", "vertical-track error: p - p_d below the reference's path"),
    "theta_cmd": ("rad", "pitch the law steers to: a baseline's guidance command, theta_d for the paper's law"),
    "psi_cmd": ("rad", "heading the law steers to: a baseline's guidance command, psi_d for the paper's law"),
    "int_u": ("m", "baseline: integral of the surge speed error"),
    "int_theta": ("rad s", "baseline: integral of the pitch error"),
    "int_psi": ("rad s", "baseline: integral of the heading error"),
    "ilos_y": ("m", "baseline: integral-LOS state of the cross-track error"),
    "ilos_z": ("m", "baseline: integral-LOS state of the vertical-track error"),
    "crab_h": ("rad", "baseline: adaptive-LOS estimate of the horizontal crab angle"),
    "crab_v": ("rad", "baseline: adaptive-LOS estimate of the vertical crab angle"),
    "psi_ref": ("rad", "baseline: heading reference model output"),
    "psi_ref_rate": ("rad/s", "baseline: heading reference model rate"),
    "psi_ref_acc": ("rad/s^2", "baseline: heading reference model acceleration"),
    "theta_ref": ("rad", "baseline: pitch reference model output"),
    "theta_ref_rate": ("rad/s", "baseline: pitch reference model rate"),
    "theta_ref_acc": ("rad/s^2", "baseline: pitch reference model acceleration"),
    "depth_cmd_filtered": ("m", "pvs_autopilots: the low-passed depth command z_f"),
    "int_depth": ("m s", "pvs_autopilots: integral of the depth error z - z_f"),
}


VARIABLES.update({name: entry for plant in plants.all_types() for name, entry in plant.variables.items()})


def make_dataset(time, states, outputs, state_names, output_names, reference_xyz, attrs, monitor=None,
                 navigation=None):
    """Assemble the dataset of one run; ``attrs`` must be NetCDF-storable.

    The variables are views into the recorded arrays (no copies): a long
    run's memory is the record itself.  ``monitor`` (:class:`auvsim.core.monitor.Monitor`)
    adds the online statistics that the metrics are computed from; ``navigation``, ``(rows, names)``,
    the navigation filter's record (:func:`navigation_variable`).
    """
    data = {}
    columns = [(n, states[:, i]) for i, n in enumerate(state_names)]
    columns += [(n, outputs[:, i]) for i, n in enumerate(output_names)]
    columns += [(n, reference_xyz[:, i]) for i, n in enumerate(("x_d", "y_d", "z_d"))]
    if navigation is not None:
        rows, names = navigation
        for i, n in enumerate(names):
            data[n] = ("time", rows[:, i], dict(zip(("units", "long_name"), navigation_variable(n))))
    for name, values in columns:
        units, description = VARIABLES[name]
        data[name] = ("time", values, {"units": units, "long_name": description})
    coords = {"time": ("time", time, {"units": "s", "long_name": "simulated time"})}
    if monitor is not None:
        variables, monitor_coords = monitor.as_variables()
        data.update(variables)
        coords.update(monitor_coords)
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(attrs)
    return ds


#: The units of the navigation filter's state entries (derivation.layout.NAV_STATES).
_NAV_UNITS = {"x": "m", "y": "m", "z": "m", "theta": "rad", "psi": "rad", "u": "m/s", "v": "m/s", "w": "m/s",
              "c_n": "m/s", "c_e": "m/s", "q": "rad/s", "r": "rad/s", "phi": "rad", "p": "rad/s"}


def _nav_unit(entry):
    """The unit of a filter state: a sensor's bias b_<state> has its state's."""
    return _NAV_UNITS[entry[2:] if entry.startswith("b_") else entry]
_NAV_GROUPS = {"position": "the position fix", "depth": "the depth", "attitude": "the AHRS attitude",
               "velocity": "the DVL velocity"}


def navigation_variable(name):
    """(units, description) of a variable of the navigation filter's record (the manifest's navigation
    ``record`` layout, docs/navigation.md §5)."""
    if name == "nav_cov_x_y":
        return "m^2", "the filter's covariance of x and y, after the updates"
    kind, _, entry = name.partition("_")
    if kind == "raw":
        return _nav_unit(entry), f"sensor sample of {entry} (held between samples), before the filter"
    if name.startswith("nav_var_"):
        entry = name[len("nav_var_"):]
        return f"({_nav_unit(entry)})^2", f"the filter's variance of {entry}, after the updates"
    if kind == "nav":
        return _nav_unit(entry), f"the filter's estimate of {entry}, after the updates"
    if kind == "innov":
        return _nav_unit(entry), f"innovation of {entry} (measurement - prediction; NaN: no update)"
    if kind == "nis":
        return "1", f"normalised innovation squared of {_NAV_GROUPS[entry]} (NaN: no update)"
    if name == "nees":
        return "1", "normalised estimation error squared of the measured states against the truth"
    if kind == "accepted":
        return "1", f"1 where the gate accepted {_NAV_GROUPS[entry]}, 0 where it rejected it (NaN: no update)"
    raise KeyError(f"not a navigation record variable: {name!r}")


#: HDF5 compression of every variable: zlib level 1 with byte shuffling halves the file (83 MB ->
#: 39 MB for the 1600-s default recorded every step) for about 0.6 s; higher levels gain < 2 %.
COMPRESSION = {"zlib": True, "complevel": 1, "shuffle": True}


def save(ds, path, compress=True):
    """Write NetCDF (HDF5-based, via h5netcdf), compressed, through a temporary file and a rename.

    A save that is killed leaves no half-written file at ``path`` (and the
    previous file there, if any, intact).

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`auvsim.simulate`).
    path : str or Path
        The file to write (conventionally ``result.nc``); its folder is made if it does not exist, and a file
        already there is replaced.
    compress : bool
        Compress every data variable (:data:`COMPRESSION`: zlib level 1 with shuffle); False writes them as
        they are.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    encoding = {name: dict(COMPRESSION) for name in ds.data_vars} if compress else None
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    return path


def load(path):
    """Read a result written by :func:`save` (fully into memory).

    Unchecked: :func:`load_result` says, in one line, what is wrong with a file that is not a result.

    Parameters
    ----------
    path : str or Path
        The NetCDF file.

    Returns
    -------
    xarray.Dataset
    """
    # phony_dims given: h5netcdf warns of its changed default on an HDF5 file that is not NetCDF
    with xr.open_dataset(path, engine="h5netcdf", phony_dims="access") as ds:
        return ds.load()


def to_csv(ds, path):
    """Export every time series as one CSV column (units in the header), through a temporary file.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`auvsim.simulate`): its variables of dimension ``time`` become the columns, after
        ``time [s]``, each headed ``name [units]``, in 10 significant digits (the monitor's statistics,
        which have no time dimension, are left out).
    path : str or Path
        The file to write; its folder is made if it does not exist (as :func:`save` does), and a file already
        there is replaced.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = [n for n in ds.data_vars if ds[n].dims == ("time",)]  # the time series, not the monitor
    header = ",".join(["time [s]"] + [f"{n} [{ds[n].attrs.get('units', '')}]" for n in names])
    table = np.column_stack([ds["time"].values] + [ds[n].values for n in names])
    with atomic_path(path) as tmp:
        np.savetxt(tmp, table, delimiter=",", header=header, comments="", fmt="%.10g")
    return path


def event_of(ds):
    """The event dict stored in a result's attributes, or None for a completed run.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`auvsim.simulate`, :func:`load`): its ``event_json`` attribute is read.

    Returns
    -------
    dict or None
        ``name``, ``time`` (s), ``message``, ``detail`` and ``state`` (the last accepted state by name) of
        the event that ended the run (:class:`auvsim.core.events.Event`); None when the run completed.
    """
    return event_of_attributes(ds.attrs)


def event_of_attributes(attrs):
    """The event dict of a run's attributes (:func:`event_of` without the dataset)."""
    text = attrs.get("event_json", "")
    return json.loads(text) if text else None


# ----------------------------------------------------------------------------------------------------
# results as the commands read them (auvsim report, auvsim animate): the file checked, the scenario rebuilt.
# Their imports are here, with them, so that the head of the module stays as it was.

from ..exceptions import AuvsimError  # noqa: E402
from ..scenario import from_dict  # noqa: E402  (no cycle: auvsim.scenario imports nothing of auvsim.core)


def load_result(path, what="RESULT"):
    """Read a result file written by ``auvsim run`` (:func:`save`), checked.

    Parameters
    ----------
    path : str or Path
        The ``result.nc``.
    what : str
        How the messages name the file (the command line's argument).

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    AuvsimError
        One line naming the file, when it is missing or not a result.
    """
    path = Path(path)
    if not path.is_file():
        raise AuvsimError(f"{what} {path}: no such file (a result.nc written by auvsim run)")
    try:
        ds = load(path)
    except Exception as exc:  # noqa: BLE001  (h5py/xarray raise many kinds)
        raise AuvsimError(f"{what} {path}: cannot be read as a result ({type(exc).__name__}: {exc})") from None
    missing = [n for n in ("x", "y", "z", "theta", "psi", "x_d", "y_d", "z_d", "E") if n not in ds]
    if "time" not in ds.dims or missing:
        raise AuvsimError(f"{what} {path}: not an auvsim result (missing {', '.join(missing) or 'time'})")
    for name in ("scenario_json", "event_json"):
        text = ds.attrs.get(name)
        if name == "scenario_json" and text is None:
            raise AuvsimError(f"{what} {path}: not an auvsim result (no scenario_json attribute: the scenario it "
                              "was run with)")
        try:
            value = json.loads(text) if text else {}
        except (TypeError, ValueError) as exc:
            raise AuvsimError(f"{what} {path}: its {name} attribute is not valid JSON ({exc})") from None
        if not isinstance(value, dict):
            raise AuvsimError(f"{what} {path}: its {name} attribute is not a JSON object")
    return ds


def scenario_of(ds):
    """The scenario a result was run with, rebuilt from its ``scenario_json`` attribute.

    Parameters
    ----------
    ds : xarray.Dataset
        A result (:func:`auvsim.simulate`, :func:`load_result`).

    Returns
    -------
    Scenario
        Named after the result's scenario, its source ``"NAME (result)"``.

    Raises
    ------
    KeyError
        When ``ds`` has no ``scenario_json`` attribute (not an auvsim result: :func:`load_result` checks).
    ScenarioError
        When the stored scenario is not valid in this version of auvsim.
    """
    return from_dict(json.loads(ds.attrs["scenario_json"]), source=f"{ds.attrs.get('scenario', 'result')} (result)")
