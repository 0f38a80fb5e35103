"""Hold the CasADi builders against the independent SymPy derivation.

Every generated variant (``layout.GENERATED_VARIANTS``) has a SymPy twin: its
:class:`~derivation.controller.LawOptions` are mapped, option by option, to a
:class:`derivation.symbolic.Design` (:func:`sympy_design`), whose law and
closed loop ``derivation.symbolic`` derives from the documented equations
(docs/law.md §1-6, §9; docs/default_scenario.md §3). An option or value
without a twin raises :class:`NoTwin`.

At seeded random points (states of both signs, pitch up to 80 deg, every
regulator, estimator and filter state; reference jets with v_t > 0; plant
and model parameters drawn separately, B != D; finite and infinite
projection bounds, virtual-velocity limits and input limits; the hold on
and off), the CasADi quantities that the simulation uses
(``closed_loop.build_closed_loop``: every recorded output of the family's
output layout, the full G and the right-hand side over every state of its
state layout) are compared with the SymPy ones, relative to
max(1, |a|, |b|).

The baselines (``LawOptions.family`` other than "paper", docs/baselines.md) have the twin
:class:`derivation.symbolic.baseline.BaselineDesign` (family and environment); the outputs a
baseline does not have (``baseline.NAN_OUTPUTS``, docs/baselines.md §4) are NaN on both sides and
agree where both are NaN.

``pvs_autopilots`` (PythonVehicleSimulator's autopilots on the REMUS 100's fins, docs/baselines.md
§2.5) exists only on the REMUS 100 with ``inputs="fins"``: its twin is
``Remus100Design(law=BaselineDesign("pvs_autopilots"), inputs="fins")``, whose allocation is the
family's own (n, delta_s, delta_r) and whose tau the forces of its limited commands.

The REMUS 100 variants (``LawOptions.plant = "remus100"``) have the twin
:class:`derivation.symbolic.remus100_closed_loop.Remus100Design`: the same
SymPy law on the 5-DOF part of the state, the SymPy six-DOF plant, the
allocation and the actuators; their points add roll, the plant's six-DOF
parameters (the documented ones scaled by 0.7-1.3, CG and CB offsets in
every axis, ``munk_factor`` in [0, 1]), actuator states and limits.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import casadi as ca
import numpy as np
import sympy as sp

from . import layout, remus100_parameters
from . import symbolic as sym
from .closed_loop import build_closed_loop, output_vector
from .controller import LawOptions
from .symbolic import baseline as baseline_twin
from .symbolic import numeric
from .symbolic import remus100_closed_loop as remus_twin

#: (virtual_rates, cross_terms) -> SymPy law family (``symbolic.LAW_FAMILIES``):
#: Eq. (23) or Appendix Eq. (47); cross terms of docs/law.md §3 or Eq. (29)/(52).
FAMILY_TWINS = {
    ("eq23", "corrected"): "corrected",
    ("eq23", "printed"): "printed",
    ("eq47", "corrected"): "xu",
    ("eq47", "printed"): "xu_printed",
}
#: LawOptions field -> (field of ``symbolic.Design``, {option value: Design value}).
OPTION_TWINS = {
    "regulator": ("regulator", {"bio": "bio", "linear": "linear"}),
    "derivatives": ("derivatives", {"exact": "exact", "filtered": "filtered"}),
    "rate_error": ("rate_error", {"virtual": "virtual", "filter_output": "filter_output"}),
    # V1 = |p_e|^2 / 2 (Eq. 14) gives the cross terms e_i; sqrt(1 + |p_e|^2) - 1 gives e_i / e
    "position_coupling": ("position_lyapunov", {"raw": "quadratic", "normalized": "sqrt"}),
    "velocity_feedforward": ("feedforward", {"sway_heave": True, "none": False}),
    "virtual_velocity_limit": ("velocity_limit", {"none": False, "smooth": True}),
    "environment": ("environment", {"still": "still", "ocean": "ocean"}),
}
#: Option combinations that are not generated but are cross-checked too
#: (each remaining option value, and the remedy's Step 1 under the exact law).
EXTRA_OPTIONS = {
    "remedy_bio_filter_output": dict(layout.GENERATED_VARIANTS["remedy_bio"], rate_error="filter_output"),
    "exact_remedy_bio": dict(position_coupling="normalized", velocity_feedforward="none",
                             virtual_velocity_limit="smooth"),
    "xu_printed_remedy_linear": dict(layout.GENERATED_VARIANTS["xu_remedy_bio"], cross_terms="printed",
                                     regulator="linear"),
}
#: The plant options of the builder and the twin each has (``plant`` -> the twin's class).
PLANT_TWINS = {"paper": "Design", "remus100": "Remus100Design"}
#: The groups of the state layouts whose right-hand sides are reported separately.
STATE_GROUPS = ("position", "attitude", "velocity", "regulator", "estimate", "filter", "actuator", "baseline")
#: Points where |det(I - G)| is below this are skipped: the solve amplifies rounding there.
DET_FLOOR = 1e-2
#: Largest pitch of the random points (80 deg).
PITCH_MAX = np.radians(80.0)
#: Largest attitude error for the Eq. (47) laws, singular at cos(e_psi) = 0.
XU_ANGLE_ERROR_MAX = 1.0


class NoTwin(LookupError):
    """A builder option or value that the SymPy derivation does not have."""


def sympy_design(options):
    """The SymPy twin of a set of builder options.

    Parameters
    ----------
    options : LawOptions

    Returns
    -------
    derivation.symbolic.Design, derivation.symbolic.baseline.BaselineDesign or Remus100Design
        The paper's law, a baseline (:func:`baseline_design`), or either on the REMUS 100.

    Raises
    ------
    NoTwin
        If a field of ``options`` or one of its values has no SymPy twin.
    """
    fields = {f.name for f in dataclasses.fields(options)}
    unknown = fields - {"family", "virtual_rates", "cross_terms", "plant", "inputs"} - set(OPTION_TWINS)
    if unknown:
        raise NoTwin(f"builder options without a SymPy twin: {sorted(unknown)}")
    if options.plant not in PLANT_TWINS:
        raise NoTwin(f"LawOptions.plant={options.plant!r} has no SymPy twin")
    if options.plant == "remus100":
        # the law's twin is that of the same options on the paper's vehicle; a baseline's reads only its family
        # and loop (pvs_autopilots has no paper-vehicle options: LawOptions refuses them)
        # in the loop with sensors ("ocean"): the REMUS 100's law reads the held measurement where they are on
        law = (baseline_design(options, environment="ocean") if options.family != "paper"
               else sympy_design(dataclasses.replace(options, plant="paper", inputs="forces", environment="ocean")))
        return remus_twin.Remus100Design(law=law, inputs=options.inputs)
    if options.family != "paper":
        return baseline_design(options)
    pair = (options.virtual_rates, options.cross_terms)
    if pair not in FAMILY_TWINS:
        raise NoTwin(f"no SymPy law family for (virtual_rates, cross_terms) = {pair}")
    values = {}
    for name, (field, twins) in OPTION_TWINS.items():
        value = getattr(options, name)
        if value not in twins:
            raise NoTwin(f"LawOptions.{name}={value!r} has no SymPy twin")
        values[field] = twins[value]
    return sym.Design(family=FAMILY_TWINS[pair], **values)


def baseline_design(options, environment=None):
    """The SymPy twin of a baseline family: a :class:`derivation.symbolic.baseline.BaselineDesign`
    (docs/baselines.md; the paper's law's own options keep their defaults in a baseline), in the loop
    ``environment`` (default: that of ``options``)."""
    if options.family not in baseline_twin.BASELINE_FAMILIES:
        raise NoTwin(f"LawOptions.family={options.family!r} has no SymPy twin")
    environment = OPTION_TWINS["environment"][1].get(environment or options.environment)
    if environment is None:
        raise NoTwin(f"LawOptions.environment={options.environment!r} has no SymPy twin")
    return baseline_twin.BaselineDesign(family=options.family, environment=environment)


def variant_options(variant):
    """LawOptions of a generated variant, or of an entry of :data:`EXTRA_OPTIONS`."""
    table = {**layout.GENERATED_VARIANTS, **EXTRA_OPTIONS}
    return LawOptions(**table[variant])


def twin(variant):
    """The SymPy :class:`~derivation.symbolic.Design` of a variant (:func:`sympy_design`)."""
    return sympy_design(variant_options(variant))


def sample(options, n, seed):
    """Random points for ``options`` (``symbolic.numeric.random_points``, pitch to 80 deg).

    The input symbols are removed: tau is the unknown of the law, not an input.
    REMUS 100 variants: :func:`remus100_sample` adds what its family has.
    """
    angle = XU_ANGLE_ERROR_MAX if options.virtual_rates == "eq47" else None
    point = numeric.random_points(n=n, seed=seed, angle_error_max=angle, pitch_max=PITCH_MAX)
    for name in sym.symbols().tau:
        point.pop(name.name)
    if options.plant == "remus100":
        point = remus100_sample(point, seed)
    return point


def remus100_sample(point, seed):
    """``point`` with roll, the REMUS 100's parameters, its actuator states and limits.

    The plant's parameters are the documented ones scaled by factors in [0.7, 1.3], with the CG
    and the CB offset in every axis, buoyancy off neutral by up to 3 % and ``munk_factor`` in
    [0, 1]; shaft speeds of both signs, fin angles to 0.4 rad, limits that bind at some points,
    rate limits sometimes infinite.
    """
    n = numeric._size(point)
    rng = np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(1200,)))
    U = lambda a, b: rng.uniform(a, b, n)  # noqa: E731
    out = dict(point)
    out["phi"], out["p"] = U(-0.6, 0.6), U(-0.5, 0.5)
    values = remus100_parameters.values()
    params = {k: v * U(0.7, 1.3) for k, v in values.items()}
    for k in ("x_g", "y_g", "x_b", "y_b", "z_b"):
        params[k] = U(-0.02, 0.02)
    params["munk_factor"] = U(0, 1)
    params["buoyancy"] = params["m"] * params["g"] * U(0.97, 1.03)
    out.update({f"plant_{k}": v for k, v in params.items()})
    out["n_act"], out["delta_s_act"], out["delta_r_act"] = U(-1600, 1600), U(-0.4, 0.4), U(-0.4, 0.4)
    out["n_max"] = U(300, 2000)
    out["delta_s_max"], out["delta_r_max"] = U(0.05, 0.4), U(0.05, 0.4)
    for name, (a, b) in (("n_rate_max", (100, 3000)), ("delta_s_rate_max", (0.2, 2)), ("delta_r_rate_max", (0.2, 2))):
        out[name] = np.where(U(0, 1) < 0.25, np.inf, U(a, b))
    out["T_n"], out["T_delta_s"], out["T_delta_r"] = U(0.2, 2), U(0.02, 0.5), U(0.02, 0.5)
    # demands of the size of the REMUS's forces (the hold's, and the limits of Assumption 1)
    for c, scale in zip("uqr", (60.0, 5.0, 5.0)):
        out[f"tau_hold_{c}"] = U(-scale, scale)
        out[f"tau_max_{c}"] = np.where(U(0, 1) < 0.25, np.inf, U(0.1, 1.5) * scale)
    # the sensors sample roll and its rate too (the law does not read them); drawn last, so that the draws
    # before keep their values
    out["meas_phi"], out["meas_p"] = out["phi"] + U(-0.2, 0.2), out["p"] + U(-0.2, 0.2)
    out["noise_phi"], out["noise_p"] = U(-0.1, 0.1), U(-0.1, 0.1)
    return out


def _column(point, name):
    try:
        return np.asarray(point[name], dtype=float)
    except KeyError:
        raise KeyError(f"layout entry {name!r} has no value in the SymPy points") from None


def casadi_inputs(point, vectors=layout.LAYOUTS):
    """``(x, exo, p, hold)`` arrays (one column per point) from a SymPy point.

    Every entry of the layouts (``vectors``: a family's, ``layout.FAMILY_LAYOUTS``) is looked up by
    its name; the controller's model is the SymPy vehicle ``m11 ..`` and the plant ``plant_m11 ..``.
    """
    def param(name):
        if name.startswith("model_"):
            return _column(point, name[len("model_"):])
        return _column(point, name)

    x = np.array([_column(point, n) for n in vectors["state"].names])
    exo = np.array([_column(point, n) for n in vectors["exo"].names])
    p = np.array([param(n) for n in vectors["param"].names])
    hold = np.array([_column(point, n) for n in vectors["hold"].names])
    return x, exo, p, hold


@lru_cache(maxsize=None)
def _casadi_function(options):
    cl = build_closed_loop(options)
    y = ca.vertcat(output_vector(cl), ca.reshape(cl.quantities["G"].T, 9, 1), cl.x_dot)
    return ca.Function("crosscheck", [cl.x, cl.exo, cl.p, cl.hold], [ca.densify(y)])


def _split(values, vectors=layout.LAYOUTS):
    n_out = len(vectors["output"])
    out = dict(zip(vectors["output"].names, values[:n_out]))
    out["G"] = values[n_out:n_out + 9].reshape(3, 3, -1)
    out["x_dot"] = values[n_out + 9:]
    return out


def casadi_values(options, point):
    """The recorded outputs (by name), ``G`` (3, 3, n) and ``x_dot`` (states, n) from CasADi."""
    vectors = layout.FAMILY_LAYOUTS[options.plant]
    x, exo, p, hold = casadi_inputs(point, vectors)
    f = _casadi_function(options)
    return _split(np.array(f.map(x.shape[1])(x, exo, p, hold)), vectors)


def _sympy_output(name, q, output=layout.OUTPUT):
    """The SymPy twin of the recorded output ``name`` (of the family's ``output`` layout)."""
    axes = "uqr"
    if name.endswith("_cmd") and name.startswith("tau_"):
        return q["tau"][axes.index(name[4])]
    if name.endswith("_demand") and name.startswith("tau_"):
        return q["tau_demand"][axes.index(name[4])]
    if name in ("tau_u", "tau_q", "tau_r"):
        return q["tau_applied"][axes.index(name[4])]
    for group in ("disturbance", "current", "current_body", "relative_velocity", "measured", "allocation",
                  "actuator_command", "produced", "track_errors", "attitude_commands"):
        names = output.group_names(group) if group in output.groups else ()
        if name in names:
            return q[group][names.index(name)]
    if name.startswith("G_"):
        return q["G"][axes.index(name[2]), axes.index(name[3])]
    twins = {"e_psi": "e_psi_wrapped", "decoupling_det": "det"}
    key = twins.get(name, name)
    if key not in q:
        raise NoTwin(f"recorded output {name!r} has no SymPy twin")
    return q[key]


@lru_cache(maxsize=None)
def _sympy_functions(design):
    s = sym.symbols()
    q = baseline_twin.recorded_quantities_of(design)
    exprs = [_sympy_output(name, q) for name in layout.OUTPUT_NAMES]
    exprs += list(q["G"])  # row-major, as the CasADi reshape of G^T
    for name in layout.STATE_NAMES:
        if s.all.get(name) not in q["rhs"]:
            raise NoTwin(f"state {name!r} has no SymPy right-hand side")
        exprs.append(q["rhs"][s.all[name]])
    return numeric.compile_expr(q["tau"]), numeric.compile_expr(sp.Matrix(exprs))


def seen_point(point):
    """``point`` with the state the controller sees: the measurement where ``measuring`` is on."""
    s = sym.symbols()
    on = np.asarray(point["measuring"]) > 0.5
    return dict(point, **{seen.name: np.where(on, point[f"meas_{x.name}"], point[x.name])
                          for seen, x in zip(s.seen, s.plant_state)})


def sympy_values(design, point):
    """The same quantities from the SymPy derivation, at the solved tau."""
    tau_of, values_of = _sympy_functions(design)
    point = seen_point(point)
    tau = tau_of(point)[:, 0, :]
    solved = dict(point, tau_u=tau[0], tau_q=tau[1], tau_r=tau[2])
    return _split(values_of(solved)[:, 0, :])


@lru_cache(maxsize=None)
def _remus100_functions(design):
    """The law's tau (paper symbols) and, at the solved tau, the outputs, G, the kinematics, ``b`` and ``M``
    (``M nu' = b``), the controller states' and the actuators' rates of the REMUS 100 twin."""
    s = sym.symbols()
    q = remus_twin.quantities(design)
    output = layout.FAMILY_LAYOUTS["remus100"]["output"]
    exprs = [_sympy_output(name, q, output) for name in output.names]
    exprs += list(q["G"]) + list(q["kinematics"]) + list(q["b"]) + list(q["M"])
    exprs += [q["controller_rhs"][v] for v in s.S + s.what + s.filter] + list(q["actuator_rhs"])
    exprs += [q["controller_rhs"][v] for v in s.baseline]
    return numeric.compile_expr(baseline_twin.recorded_quantities_of(design.law)["tau"]), remus_twin.compile_exprs(exprs)


def remus100_sympy_values(design, point):
    """The outputs, ``G`` and ``x_dot`` of a REMUS 100 variant from its SymPy twin, at the solved tau
    (``M nu' = b`` solved pointwise)."""
    vectors = layout.FAMILY_LAYOUTS["remus100"]
    tau_of, values_of = _remus100_functions(design)
    point = seen_point(point)
    tau = tau_of(point)[:, 0, :]
    point = dict(point, tau_u=tau[0], tau_q=tau[1], tau_r=tau[2])
    values = values_of(remus_twin.saturation_flags(design, point))
    n_out = len(vectors["output"])
    out = dict(zip(vectors["output"].names, values[:n_out]))
    out["G"] = values[n_out:n_out + 9].reshape(3, 3, -1)
    rest = values[n_out + 9:]
    kinematics, b, M, others = rest[:6], rest[6:12], rest[12:48], rest[48:]
    M = np.moveaxis(M.reshape(6, 6, -1), -1, 0)
    nu_dot = np.moveaxis(np.linalg.solve(M, np.moveaxis(b, -1, 0)[..., None])[..., 0], 0, -1)
    out["x_dot"] = np.vstack([kinematics, nu_dot, others])  # the order of layout.REMUS100_STATE
    return out


def coverage(point, values, family="paper"):
    """How much of the state and of the switching the sample reaches (a baseline ``family``: its
    integrators' anti-windup too, :func:`_baseline_coverage`)."""
    n = numeric._size(point)
    tau_cmd = np.array([values[f"tau_{a}_cmd"] for a in "uqr"])
    tau_max = np.array([point[f"tau_max_{a}"] for a in "uqr"])
    held = point["hold"] > 0.5
    what = np.array([point[f"what_{a}"] for a in "uqr"])
    what_max = np.array([point[f"what_max_{a}"] for a in "uqr"])
    i_what = layout.FAMILY_LAYOUTS["remus100" if "phi" in point else "paper"]["state"].slice("estimate")
    out = {
        "points": n,
        "negative v, w, q, r": min(int(np.sum(point[c] < 0)) for c in "vwqr"),
        "max |pitch| deg": float(np.degrees(np.max(np.abs(point["theta"])))),
        "B != D": int(np.sum(np.any([point[f"B_{a}"] != point[f"D_{a}"] for a in "uqr"], axis=0))),
        "saturated inputs (not held)": int(np.sum((np.abs(tau_cmd) > tau_max) & ~held)),
        "held points": int(np.sum(held)),
        "projected estimates": int(np.sum((np.abs(what) >= what_max) & (values["x_dot"][i_what] == 0))),
        "finite / infinite vmax": (int(np.sum(np.isfinite(point["virtual_velocity_max"]))),
                                   int(np.sum(~np.isfinite(point["virtual_velocity_max"])))),
    } | (_remus100_coverage(point, values) if "phi" in point else {})
    if family != "paper":  # a baseline's estimates are at rest: their projection is not reached
        del out["projected estimates"]
        out |= _baseline_coverage(point, values)
    if family == baseline_twin.PVS:
        out |= _pvs_coverage(point, values)
    return out


def _pvs_coverage(point, values):
    """The switches of ``pvs_autopilots`` (docs/baselines.md §2.5): the heading reference model's rate limit
    (``|psi_ref_rate| >= r_max`` and ``psi_ref_acc psi_ref_rate > 0``), the sliding mode's ``sat(sigma / phi)``
    saturated or linear, the constant shaft speed or the speed law; the point's own values (the controller's
    states), not the CasADi ones."""
    rate, acc = point["psi_ref_rate"], point["psi_ref_acc"]
    limited = (np.abs(rate) >= point["pvs_r_max"]) & (acc * rate > 0)
    lam = point["pvs_lambda"]
    e_psi = np.arctan2(np.sin(point["psi"] - point["psi_ref"]), np.cos(point["psi"] - point["psi_ref"]))
    sigma = point["r"] - rate + 2 * lam * e_psi + lam ** 2 * point["int_psi"]
    ratio = np.abs(sigma / point["pvs_phi"])
    constant = point["pvs_rpm"] > 0
    return {
        "rate limit active / inactive": (int(np.sum(limited)), int(np.sum(~limited))),
        "sat saturated / linear": (int(np.sum(ratio > 1)), int(np.sum(ratio < 1))),
        "constant rpm / speed law": (int(np.sum(constant)), int(np.sum(~constant))),
    }


def _baseline_coverage(point, values):
    """A baseline's switches: integrators stopped by the anti-windup (docs/baselines.md §2.4) and running,
    heading errors that the smallest signed angle wraps."""
    state = layout.FAMILY_LAYOUTS["remus100" if "phi" in point else "paper"]["state"]
    rates = values["x_dot"][state.indices(("int_u", "int_theta", "int_psi"))]
    return {
        "stopped integrators": int(np.sum(rates == 0)),
        "running integrators": int(np.sum(rates != 0)),
        "wrapped heading errors": int(np.sum(np.abs(point["psi"] - values["psi_cmd"]) > np.pi)),
    }


def _remus100_coverage(point, values):
    """The REMUS 100's switches: actuator saturation, the reversing propeller, the allocation's speed floor."""
    alloc = np.array([values[n] for n in layout.ALLOCATION_NAMES])
    limit = np.array([point[f"{a}_max"] for a in layout.REMUS100_ACTUATOR_NAMES])
    return {
        "saturated actuators": int(np.sum(np.abs(alloc) > limit)),
        "unsaturated actuators": int(np.sum(np.abs(alloc) < limit)),
        "reversing shaft": int(np.sum(values["n_alloc"] < 0)),
        "below the speed floor": int(np.sum(values["U_r"] < point["plant_U_alloc_min"])),
    }


def relative_error(a, b, both_nan=False):
    """``numeric.max_rel_error(a, b)`` (NaN counts as inf); with ``both_nan``, a point where both are NaN
    agrees (an output that the family does not have, docs/baselines.md §4)."""
    if both_nan:
        both = np.isnan(a) & np.isnan(b)
        a, b = np.where(both, 0.0, a), np.where(both, 0.0, b)
    return numeric.max_rel_error(a, b)


def compare(variant, n=200, seed=0):
    """Largest relative difference per quantity, CasADi against SymPy.

    Parameters
    ----------
    variant : str
        A key of ``layout.GENERATED_VARIANTS`` or of :data:`EXTRA_OPTIONS`.
    n, seed : int
        Sample size and seed.

    Returns
    -------
    dict
        ``errors`` (quantity -> max |a - b| / max(1, |a|, |b|)): every
        recorded output by name, ``G`` (all nine entries) and ``x_dot[group]``
        for each group of the family's state layout (position, attitude,
        velocity, regulator, estimate, filter, actuator); ``worst``; ``points`` used; ``skipped``
        (near-singular det); ``coverage`` (:func:`coverage`).
    """
    options = variant_options(variant)
    design = sympy_design(options)
    vectors = layout.FAMILY_LAYOUTS[options.plant]
    point = sample(options, n, seed)
    a = casadi_values(options, point)
    keep = np.abs(a["decoupling_det"]) > DET_FLOOR
    b = (remus100_sympy_values if options.plant == "remus100" else sympy_values)(design, point)
    errors = {}
    # the outputs a baseline does not have are NaN on both sides (docs/baselines.md §4)
    undefined = baseline_twin.NAN_OUTPUTS if options.family != "paper" else ()
    for name in vectors["output"].names + ("G",):
        errors[name] = relative_error(a[name][..., keep], b[name][..., keep], both_nan=name in undefined)
    # the groups must tile the state: a new group cannot go unreported
    state = vectors["state"]
    state.tile({g: range(*state.groups[g]) for g in STATE_GROUPS})
    for group in STATE_GROUPS:
        rows = state.slice(group)
        errors[f"x_dot[{group}]"] = numeric.max_rel_error(a["x_dot"][rows][:, keep], b["x_dot"][rows][:, keep])
    return {"errors": errors, "worst": max(errors.values()), "points": int(keep.sum()),
            "skipped": int((~keep).sum()), "coverage": coverage(point, a, options.family)}


#: Orders of magnitude of the paper's vehicle parameters (docs/model.md §4: masses of 100-300 kg, inertias and damping
#: of tens, W GM_L of tens of N m), in layout.VEHICLE_PARAMS order: the random points of compare_navigation scale by them.
MODEL_SCALE = np.array([200.0, 250.0, 250.0, 50.0, 50.0, 50.0, 100.0, 100.0, 200.0, 100.0, 200.0, 20.0, 20.0, 20.0, 20.0,
                        30.0, 180.0])


def compare_navigation(n=50, seed=0):
    """The navigation filter's model (derivation/navigation.py, docs/navigation.md) against its SymPy twin
    (derivation/symbolic/navigation.py): f, df/dx and df/dw of the kinematic and the model-aided process and every
    dh_k/dx at ``n`` seeded random points (states of both signs, pitch within +-1.2 rad, heading in (-pi, pi),
    noise nonzero, the vehicle's parameters of their orders of magnitude), relative to max(1, |b|) per matrix.

    Returns
    -------
    dict
        ``errors`` (Jacobian -> worst relative difference), ``worst``, ``points``.
    """
    from . import navigation as nav  # noqa: PLC0415
    from .symbolic import navigation as nav_twin  # noqa: PLC0415

    x, u, w, k = (ca.SX.sym(name, size) for name, size in (
        ("x", len(nav.NAV_STATES)), ("u", len(nav.NAV_INPUTS) + len(nav.NAV_FORCE)), ("w", len(nav.NAV_NOISE)),
        ("k", len(nav.NAV_DECAY) + len(nav.NAV_MODEL))))
    f = nav.kinematic_rates(x, u, w, k)
    fm = nav.model_aided_rates(x, u, w, k)
    cas = {"f": f, "f_x": ca.jacobian(f, x), "f_w": ca.jacobian(f, w), "fm": fm, "fm_x": ca.jacobian(fm, x),
           "fm_w": ca.jacobian(fm, w)}
    cas.update({f"h_{k}": ca.jacobian(h(x), x) for k, (h, _) in nav.kinematic_model().measurements.items()})
    cas_fn = ca.Function("navigation_jacobians", [x, u, w, k], list(cas.values()))
    twin = nav_twin.jacobians()
    for what, ours, theirs in (("states", nav.NAV_STATES, nav_twin.STATE), ("noises", nav.NAV_NOISE, nav_twin.NOISE),
                               ("decay rates", nav.NAV_DECAY, nav_twin.DECAY)):
        if tuple(map(str, theirs)) != tuple(ours):
            raise NoTwin(f"the navigation twin's {what} {tuple(map(str, theirs))} are not the filter's {tuple(ours)}")
    if set(twin) != set(cas):
        raise NoTwin(f"navigation Jacobians without a twin: {sorted(set(cas) ^ set(twin))}")
    if tuple(f"model_{m}" for m in map(str, nav_twin.MODEL)) != tuple(nav.NAV_MODEL):
        raise NoTwin(f"the navigation twin's model {nav_twin.MODEL} is not the filter's {nav.NAV_MODEL}")
    symbols = (*nav_twin.STATE, *nav_twin.INPUT, nav_twin.FORCE, *nav_twin.NOISE, *nav_twin.DECAY, *nav_twin.MODEL)
    twin_fn = {k: sp.lambdify(symbols, m, "numpy") for k, m in twin.items()}
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    errors = dict.fromkeys(cas, 0.0)
    for _ in range(n):
        xv = rng.normal(0, 1, len(nav.NAV_STATES))
        xv[nav.NAV_STATES.index("theta")] = rng.uniform(-1.2, 1.2)  # away from psi' = r / cos(theta)'s pole
        xv[nav.NAV_STATES.index("psi")] = rng.uniform(-np.pi, np.pi)
        uv = np.append(rng.normal(0, 0.3, len(nav.NAV_INPUTS)), rng.normal(0, 100.0))  # the rates, the surge force
        wv = rng.normal(0, 0.1, len(nav.NAV_NOISE))
        kv = np.append(rng.uniform(1e-3, 1.0, len(nav.NAV_DECAY)), rng.uniform(0.5, 2.0, len(nav.NAV_MODEL)) * MODEL_SCALE)
        for name, got in zip(cas, cas_fn(xv, uv, wv, kv)):
            want = np.asarray(twin_fn[name](*xv, *uv, *wv, *kv), dtype=float)
            err = float(np.max(np.abs(np.asarray(got) - want)) / max(1.0, np.max(np.abs(want))))
            errors[name] = max(errors[name], err)
    return {"errors": errors, "worst": max(errors.values()), "points": n}
