"""Scenarios: TOML files (or dicts) validated into settings dataclasses.

A scenario names everything a run needs: vehicle, controller (law variant,
regulator, gains), reference, initial state, disturbances, limits,
integrator, events and output.  Every key has a default, the value of the
built-in ``paper`` scenario (SPEC sections 2-6), so a file need only say what
it changes.  Invalid input raises :class:`~auvsim.errors.ScenarioError`
naming the file, the key, what is wrong and what is allowed.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from . import manifest, references
from .errors import ScenarioError

LAWS = {"paper": ("paper", "corrected"), "printed": ("paper", "printed"), "xu": ("xu", "corrected")}
REGULATORS = ("bio", "linear")
#: Structural options of the law (derivation.controller.LawOptions) a scenario selects.
STRUCTURE = {
    "derivatives": ("exact", "filtered"),
    "rate_error": ("virtual", "filter_output"),
    "position_coupling": ("paper", "normalized"),
    "velocity_feedforward": ("paper", "none"),
}
REFERENCE_TYPES = ("paper", "helix", "waypoints", "expression")

PAPER_VEHICLE = dict(
    m11=215.0, m22=265.0, m33=265.0, m55=80.0, m66=80.0,
    X_u=70.0, X_uu=100.0, Y_v=100.0, Y_vv=200.0, Z_w=100.0, Z_ww=200.0,
    M_q=50.0, M_qq=100.0, N_r=50.0, N_rr=100.0, W_GM=36.3,
)


# --- field checkers -------------------------------------------------------
class _Where:
    """Where a value came from, to build error messages."""

    def __init__(self, source, key):
        self.source, self.key = source, key

    def fail(self, problem, allowed=None):
        raise ScenarioError(self.source, self.key, problem, allowed)


def _number(lo=None, hi=None, lo_open=False, hi_open=False, allow_inf=False, integer=False):
    def describe():
        parts = ["an integer" if integer else "a number"]
        if lo is not None:
            parts.append(f"{'>' if lo_open else '>='} {lo:g}")
        if hi is not None:
            parts.append(f"{'<' if hi_open else '<='} {hi:g}")
        if allow_inf:
            parts.append("or inf")
        return " ".join(parts)

    def check(value, where):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
            where.fail(f"expected {describe()}, got {type(value).__name__} {value!r}")
        value = int(value) if integer else float(value)
        if math.isnan(value):
            where.fail("is NaN", describe())
        if math.isinf(value) and not (allow_inf and value > 0):
            where.fail(f"is {value}", describe())
        if lo is not None and (value < lo or (lo_open and value == lo)):
            where.fail(f"is {value:g}", describe())
        if hi is not None and (value > hi or (hi_open and value == hi)):
            where.fail(f"is {value:g}", describe())
        return value

    check.describe = describe
    return check


def _vector(n, **kw):
    item = _number(**kw)

    def check(value, where):
        if not isinstance(value, list) or len(value) != n:
            where.fail(f"expected a list of {n} numbers, got {value!r}", f"{n} values, each {item.describe()}")
        return tuple(item(v, _Where(where.source, f"{where.key}[{i}]")) for i, v in enumerate(value))

    return check


def _choice(options):
    def check(value, where):
        if value not in options:
            where.fail(f"is {value!r}", ", ".join(options))
        return value

    return check


def _typed(kind, label):
    def check(value, where):
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            where.fail(f"expected {label}, got {type(value).__name__} {value!r}")
        return value

    return check


def _points(value, where):
    if not isinstance(value, list) or len(value) < 2:
        where.fail(f"expected a list of at least two [x, y, z] points, got {value!r}")
    point = _vector(3)
    return tuple(point(p, _Where(where.source, f"{where.key}[{i}]")) for i, p in enumerate(value))


def _optional(check):
    def wrapped(value, where):
        return None if value is None else check(value, where)

    return wrapped


_POS = dict(lo=0.0, lo_open=True)
_NONNEG = dict(lo=0.0)
_STRING = _typed(str, "a string")
_BOOL = _typed(bool, "true or false")
_STRINGS = _typed(list, "a list of strings")

_VEHICLE_FIELDS = {
    name: (_number(**(_POS if name.startswith("m") else {} if name == "W_GM" else _NONNEG)), value)
    for name, value in PAPER_VEHICLE.items()
}

#: section -> key -> (checker, default).  Defaults are the paper scenario.
SCHEMA = {
    "scenario": {"name": (_STRING, "unnamed"), "description": (_STRING, "")},
    "vehicle": _VEHICLE_FIELDS,
    "controller": {
        "law": (_choice(tuple(LAWS)), "paper"),
        "regulator": (_choice(REGULATORS), "bio"),
        "k": (_vector(5, **_POS), (2.0, 0.5, 1.0, 0.5, 0.5)),
        "c": (_vector(3, **_POS), (0.5, 0.1, 0.1)),
        "sigma": (_vector(3, **_NONNEG), (0.0, 0.0, 0.0)),
        "A": (_vector(3, **_POS), (12.0, 14.5, 14.0)),
        "B": (_vector(3, **_POS), (10.0, 9.0, 9.5)),
        "D": (_vector(3, **_POS), (10.0, 9.0, 9.5)),
        **{key: (_choice(allowed), allowed[0]) for key, allowed in STRUCTURE.items()},
        "filter_omega": (_number(**_POS), 10.0),
        "filter_zeta": (_number(**_POS), 1.0),
        "estimate_bounds": (_vector(3, allow_inf=True, **_POS), (math.inf,) * 3),
        "virtual_velocity_max": (_number(allow_inf=True, **_POS), math.inf),
        "model": (None, None),  # sub-table of vehicle overrides, checked below
    },
    "reference": {
        "type": (_choice(REFERENCE_TYPES), "paper"),
        "center": (_vector(2), (0.0, 0.0)),
        "radius": (_number(**_POS), 100.0),
        "omega": (_number(), 0.01),
        "climb": (_number(), 0.1),
        "z0": (_number(), 0.0),
        "phase": (_number(), 0.0),
        "points": (_points, None),
        "speed": (_number(**_POS), 1.0),
        "t_start": (_number(), 0.0),
        "labels": (_STRINGS, None),
        "x": (_STRING, None),
        "y": (_STRING, None),
        "z": (_STRING, None),
        "corner_times": (_typed(list, "a list of times"), None),
        "initial_blend_time": (_number(**_NONNEG), 0.0),
    },
    "initial": {
        "position": (_vector(3), (10.0, 90.0, 10.0)),
        "attitude_deg": (_vector(2), (0.0, 0.0)),
        "velocity": (_vector(5), (0.0,) * 5),
        "S": (_vector(3), (0.0,) * 3),
        "estimates": (_vector(3), (0.0,) * 3),
        "filter": (_vector(4), (0.0,) * 4),
    },
    "disturbance": {"constant": (_vector(5), (0.5, 0.0, 0.0, 0.1, 0.1))},
    "limits": {"tau_max": (_vector(3, allow_inf=True, **_POS), (math.inf,) * 3)},
    "integrator": {
        "h": (_number(**_POS), 0.01),
        "t_start": (_number(), 0.0),
        "t_final": (_number(), 1600.0),
        "sample_period": (_optional(_number(**_POS)), None),
    },
    "events": {
        "theta_limit_deg": (_number(lo=0.0, hi=90.0, lo_open=True), 85.0),
        "det_threshold": (_number(**_NONNEG), 1e-3),
        "det_sign_change": (_BOOL, True),
        "wall_time_limit": (_number(allow_inf=True, **_POS), math.inf),
    },
    "output": {
        "record_every": (_number(lo=1, integer=True), 1),
        "figures": (_BOOL, True),
        "csv": (_BOOL, False),
    },
}

#: Keys of [reference] each type accepts (besides "type").
REFERENCE_KEYS = {
    "paper": (),
    "helix": ("center", "radius", "omega", "climb", "z0", "phase"),
    "waypoints": ("points", "speed", "t_start", "labels"),
    "expression": ("x", "y", "z", "corner_times"),
}


@dataclass(frozen=True)
class Section:
    """A validated section: attribute access to its keys."""

    values: dict

    def __getattr__(self, name):
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name, description, source : str
    sections : dict of Section
        One per ``SCHEMA`` section (``scenario.controller.k`` etc.).
    raw : dict
        The input as given (for :meth:`updated` and for the result's record).
    reference : references.Reference
    """

    name: str
    description: str
    source: str
    sections: dict
    raw: dict
    reference: references.Reference

    def __getattr__(self, name):
        sections = object.__getattribute__(self, "sections")
        if name in sections:
            return sections[name]
        raise AttributeError(name)

    # -- derived run-time inputs ------------------------------------------
    @property
    def law_options(self):
        """The structural options of the law (``derivation.controller.LawOptions``)."""
        return law_options(self.controller.values)

    @property
    def variant(self):
        """Name of the generated variant this scenario runs."""
        return variant_for(self.law_options)

    @property
    def model_vehicle(self):
        return {**self.vehicle.values, **(self.controller.model or {})}

    def param_vector(self):
        """The parameter vector in ``manifest.PARAM_NAMES`` order."""
        c = self.controller
        values = {f"plant_{k}": v for k, v in self.vehicle.values.items()}
        values.update({f"model_{k}": v for k, v in self.model_vehicle.items()})
        values.update({f"k{i + 1}": k for i, k in enumerate(c.k)})
        for group, vec in (("c", c.c), ("A", c.A), ("B", c.B), ("D", c.D), ("sigma", c.sigma)):
            values.update({f"{group}_{ax}": v for ax, v in zip("uqr", vec)})
        values.update({f"tau_max_{ax}": v for ax, v in zip("uqr", self.limits.tau_max)})
        values.update({f"what_max_{ax}": v for ax, v in zip("uqr", c.estimate_bounds)})
        values.update(filter_omega=c.filter_omega, filter_zeta=c.filter_zeta,
                      virtual_velocity_max=c.virtual_velocity_max)
        return np.array([values[n] for n in manifest.PARAM_NAMES], dtype=float)

    def initial_state(self):
        """The initial state in ``manifest.STATE_NAMES`` order."""
        i = self.initial
        theta, psi = np.deg2rad(i.attitude_deg)
        x0 = np.concatenate([i.position, [theta, psi], i.velocity, i.S, i.estimates, i.filter])
        return np.asarray(x0, dtype=float)

    def exo(self, t):
        """The exogenous signal (jet and disturbances) at times ``t``: (len(t), 17)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((t.size, len(manifest.EXO_NAMES)))
        out[:, :12] = self.reference.jet(t)
        out[:, 12:] = self.disturbance.constant
        return out

    def updated(self, changes):
        """A new scenario with ``changes`` ({section: {key: value}}) merged in, re-validated."""
        raw = copy.deepcopy(self.raw)
        for section, values in changes.items():
            raw.setdefault(section, {}).update(values)
        return from_dict(raw, source=self.source)


def law_options(controller):
    """LawOptions fields from a validated [controller] section.

    A finite ``virtual_velocity_max`` needs the structural limit; with inf
    either variant computes the same law (the limit is then the identity).
    """
    virtual_rates, cross_terms = LAWS[controller["law"]]
    limit = "smooth" if math.isfinite(controller["virtual_velocity_max"]) else "none"
    return dict(virtual_rates=virtual_rates, cross_terms=cross_terms, regulator=controller["regulator"],
                **{key: controller[key] for key in STRUCTURE}, virtual_velocity_limit=limit)


def variant_for(options):
    """The generated variant with these options, or None (see :func:`law_options`)."""
    variants = manifest.load()["variants"]
    for name, variant in variants.items():
        if variant["options"] == options:
            return name
    if options["virtual_velocity_limit"] == "none":
        relaxed = dict(options, virtual_velocity_limit="smooth")
        for name, variant in variants.items():
            if variant["options"] == relaxed:
                return name
    return None


def _check_section(raw, section, source):
    schema = SCHEMA[section]
    given = raw.get(section, {})
    if not isinstance(given, dict):
        raise ScenarioError(source, section, f"expected a table [{section}], got {given!r}")
    unknown = sorted(set(given) - set(schema))
    if unknown:
        raise ScenarioError(source, f"{section}.{unknown[0]}", "unknown key", ", ".join(schema))
    out = {}
    for key, (check, default) in schema.items():
        if key in given and check is not None:
            out[key] = check(given[key], _Where(source, f"{section}.{key}"))
        else:
            out[key] = default
    return out


def _build_reference(ref, source, integrator, initial):
    where = lambda key: _Where(source, f"reference.{key}")  # noqa: E731
    kind = ref["type"]
    given = set(ref["_given"]) - {"type", "initial_blend_time"}
    extra = sorted(given - set(REFERENCE_KEYS[kind]))
    if extra:
        where(extra[0]).fail(f"not used by type {kind!r}", ", ".join(REFERENCE_KEYS[kind]) or "no other keys")
    try:
        if kind == "paper":
            reference = references.paper_reference()
        elif kind == "helix":
            reference = references.Helix(center=ref["center"], radius=ref["radius"], omega=ref["omega"],
                                         climb=ref["climb"], z0=ref["z0"], phase=ref["phase"])
        elif kind == "waypoints":
            if ref["points"] is None:
                where("points").fail("missing: waypoints need a list of [x, y, z] points")
            labels = tuple(ref["labels"] or ())
            if labels and len(labels) != len(ref["points"]):
                where("labels").fail(f"has {len(labels)} labels for {len(ref['points'])} points")
            reference = references.Waypoints(points=ref["points"], speed=ref["speed"],
                                             t_start=ref["t_start"], labels=labels)
        else:
            missing = [k for k in "xyz" if ref[k] is None]
            if missing:
                where(missing[0]).fail("missing: an expression of t is needed for each of x, y, z")
            times = [_number()(v, where(f"corner_times[{i}]")) for i, v in enumerate(ref["corner_times"] or [])]
            reference = references.Expression(ref["x"], ref["y"], ref["z"],
                                              corners=tuple((f"t={t:g}", t) for t in times))
    except (ValueError, TypeError, SyntaxError) as exc:
        where("type").fail(f"{kind} reference cannot be built: {exc}")
    if ref["initial_blend_time"] > 0:
        reference = references.ShapedStart(base=reference, start=tuple(initial["position"]),
                                           duration=ref["initial_blend_time"], t0=integrator["t_start"])
    v_min, t_min = reference.min_horizontal_speed(integrator["t_start"], integrator["t_final"])
    if not np.isfinite(v_min) or v_min < 1e-6:
        where("type").fail(
            f"horizontal reference speed v_t = sqrt(xd'^2 + yd'^2) is {v_min:.3g} m/s at t = {t_min:g} s; "
            "the law divides by v_t (Eq. 23)", "a reference with v_t > 0 at every time")
    return reference


def from_dict(raw, source="<dict>"):
    """Validate a scenario given as a dict (the parsed TOML)."""
    if not isinstance(raw, dict):
        raise ScenarioError(source, "", f"expected a table of sections, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(SCHEMA))
    if unknown:
        raise ScenarioError(source, unknown[0], "unknown section", ", ".join(SCHEMA))
    sections = {name: _check_section(raw, name, source) for name in SCHEMA}

    c = sections["controller"]
    model = raw.get("controller", {}).get("model")
    if model is not None:
        if not isinstance(model, dict):
            raise ScenarioError(source, "controller.model", "expected a table of vehicle parameters")
        sections["controller"]["model"] = _check_section({"vehicle": model}, "vehicle", source)
        sections["controller"]["model"] = {k: sections["controller"]["model"][k] for k in model}
    for j, (b, d) in enumerate(zip(c["B"], c["D"])):
        if b != d:
            raise ScenarioError(source, f"controller.D[{j}]",
                                f"is {d:g} but B[{j}] is {b:g}; the stability proof needs B_j = D_j (Eq. 36-38)",
                                "D equal to B")
    theta0 = sections["initial"]["attitude_deg"][0]
    if abs(theta0) >= 90.0:
        raise ScenarioError(source, "initial.attitude_deg[0]", f"pitch {theta0:g} deg",
                            "abs(theta) < 90 deg (Assumption 3; psi' = r / cos(theta))")
    integ = sections["integrator"]
    if integ["t_final"] <= integ["t_start"]:
        raise ScenarioError(source, "integrator.t_final", f"is {integ['t_final']:g}, not after t_start "
                            f"{integ['t_start']:g}")
    if integ["sample_period"] is not None:
        ratio = integ["sample_period"] / integ["h"]
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ScenarioError(source, "integrator.sample_period", f"{integ['sample_period']:g} s is not a "
                                f"whole multiple of h = {integ['h']:g} s")
    ref = dict(sections["reference"], _given=tuple(raw.get("reference", {})))
    reference = _build_reference(ref, source, integ, sections["initial"])
    if variant_for(law_options(c)) is None:
        generated = ", ".join(f"{n} ({_describe(v['options'])})" for n, v in manifest.load()["variants"].items())
        raise ScenarioError(source, "controller", f"no generated variant has {_describe(law_options(c))}",
                            generated)
    meta = sections["scenario"]
    return Scenario(name=meta["name"], description=meta["description"], source=source,
                    sections={k: Section(v) for k, v in sections.items()}, raw=copy.deepcopy(raw),
                    reference=reference)


def _describe(options):
    return ", ".join(f"{k}={v}" for k, v in options.items())


def builtin_names():
    """Names of the built-in scenarios."""
    folder = resources.files("auvsim").joinpath("scenarios")
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def load_scenario(name_or_path="paper"):
    """Load a built-in scenario by name (e.g. ``"paper"``) or a TOML file by path."""
    if isinstance(name_or_path, Scenario):
        return name_or_path
    text = None
    path = Path(str(name_or_path))
    if str(name_or_path) in builtin_names() and not path.exists():
        source = f"<built-in {name_or_path}>"
        text = resources.files("auvsim").joinpath("scenarios", f"{name_or_path}.toml").read_text()
    elif path.is_file():
        source = str(path)
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(source, "", f"cannot be read: {exc}") from None
    else:
        raise ScenarioError(str(name_or_path), "", "no such file or built-in scenario",
                            "a TOML file path or one of " + ", ".join(builtin_names()))
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"is not valid TOML: {exc}") from None
    return from_dict(raw, source=source)
