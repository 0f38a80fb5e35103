"""Campaign files: a base scenario and a design over its keys, validated like a scenario.

A campaign file (TOML) names a base scenario and what to vary, by dotted
scenario key (``vehicle.m11``, ``initial.position``, ``controller.regulator``,
``disturbance.constant``, ...)::

    [campaign]
    name = "robustness"
    base = "paper_remedied"     # built-in name or a path relative to this file
    design = "random"           # grid | random | lhs | sobol | saltelli
    samples = 1000              # sampled conditions (saltelli: the base sample N)
    seed = 1
    keep = "metrics"            # or "trajectories" (decimated to record_every)
    replicates = 1              # every condition this many times, each with its own seed

    [vary."vehicle.m11"]        # one random parameter
    distribution = "uniform"    # uniform | normal | lognormal | truncnormal
    scale = "relative"          # the draw multiplies the base value (absolute: is the value;
    low = 0.75                  #  offset: is added to it)
    high = 1.25

    [grid]                      # full factorial, crossed with the samples
    "limits.tau_max" = [[500.0, 100.0, 200.0], [1000.0, 300.0, 300.0]]

    [compare]                   # every condition is run under each setting: paired
    "controller.regulator" = ["bio", "linear"]

Errors are :class:`~auvsim.exceptions.ScenarioError` with the file, the key
(``vary."vehicle.m11".high``) and what is allowed, exactly as for scenarios.
Nothing in a campaign file is evaluated: values are TOML data, and any
expression text they carry goes through the scenario's parser
(:mod:`auvsim.signals.expressions`).
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import checks, libm, plants, scenario
from ..checks import Where, number
from ..exceptions import ScenarioError
from ..scenario import tables as scenario_tables

DESIGNS = ("grid", "random", "lhs", "sobol", "saltelli")
KEEP = ("metrics", "trajectories")
SCALES = ("absolute", "relative", "offset")
#: distribution -> its parameters (in this order) and the checks on them.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("mu", "sigma"),          # log of the draw is normal(mu, sigma)
    "truncnormal": ("mean", "std", "low", "high"),
}
SECTIONS = ("campaign", "vary", "grid", "compare")


def truncated_normal_quantile(u, a, b):
    """The quantile at ``u`` of the standard normal truncated to [a, b] (arrays, broadcast).

    Phi(x) = (1 - u) Phi(a) + u Phi(b), a sum of two positive terms, solved in logarithms so that
    the far tails keep their precision (``log_ndtr``, ``ndtri_exp``); where a > 0 by the symmetry
    x -> -x, on the upper tail.  Agrees with ``scipy.stats.truncnorm.ppf`` to a few units in the
    last place (tests/test_campaign.py), with the C library's log and exp (:mod:`auvsim.libm`).
    """
    from scipy import special  # noqa: PLC0415

    u, a, b = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (u, a, b)))
    upper = a > 0
    lo, hi = np.where(upper, -b, a), np.where(upper, -a, b)
    w_lo, w_hi = np.where(upper, u, 1.0 - u), np.where(upper, 1.0 - u, u)
    with np.errstate(divide="ignore"):
        log_phi = libm.logaddexp(libm.log(w_lo) + special.log_ndtr(lo), libm.log(w_hi) + special.log_ndtr(hi))
    x = special.ndtri_exp(log_phi)
    return np.where(upper, -x, x)


@dataclass(frozen=True)
class Distribution:
    """One varied scenario key: a distribution per varied element.

    Attributes
    ----------
    key : str
        Dotted scenario key.
    kind : str
        One of :data:`DISTRIBUTIONS`.
    params : dict
        Parameter name -> tuple, one value per varied element.
    scale : str
        How a draw becomes the value (:data:`SCALES`).
    elements : tuple or None
        Indices of the varied elements of a vector key (None: scalar key, or all elements).
    size : int
        Number of varied elements (1 for a scalar key).
    """

    key: str
    kind: str
    params: dict
    scale: str
    elements: tuple
    size: int

    def ppf(self, u):
        """Draws from uniform numbers ``u`` of shape (n, size) by the inverse CDF.

        The normal quantiles are SciPy's (``scipy.special.ndtri``, ``ndtri_exp``, ``log_ndtr``:
        compiled scalar code); every other elementary function is the C library's
        (:mod:`auvsim.libm`), so that the draws do not depend on the CPU's SIMD level.
        """
        from scipy import special  # noqa: PLC0415

        p = {k: np.asarray(v, dtype=float) for k, v in self.params.items()}
        if self.kind == "uniform":
            return p["low"] + (p["high"] - p["low"]) * u
        if self.kind == "normal":
            return special.ndtri(u) * p["std"] + p["mean"]
        if self.kind == "lognormal":
            return libm.exp(special.ndtri(u) * p["sigma"] + p["mu"])
        a, b = (p["low"] - p["mean"]) / p["std"], (p["high"] - p["mean"]) / p["std"]
        return truncated_normal_quantile(u, a, b) * p["std"] + p["mean"]

    def coordinate_names(self):
        """One name per varied element: the key, or ``key[i]``."""
        if self.elements is None:
            return (self.key,)
        return tuple(f"{self.key}[{i}]" for i in self.elements)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign.

    Made by :func:`from_dict` or :func:`load`; the keys of ``[campaign]`` are in docs/campaign_reference.rst
    (:data:`CAMPAIGN_KEYS`).

    Attributes
    ----------
    name, description, source : str
        The campaign's name and description (``[campaign]``), and the file (or "<dict>") it came from.
    base_raw : dict
        The base scenario's table (with its own base resolved, and ``t_final`` set where the campaign sets it).
    base_source : str
        Where the base scenario came from (``"<built-in NAME>"`` or its path).
    design : str
        How the ``[vary]`` distributions are sampled: one of :data:`DESIGNS`.
    samples : int
        Sampled conditions (saltelli: the base sample N; 1 for the grid design).
    seed : int
        Entropy of the :class:`numpy.random.SeedSequence` of the design and of every run's random processes.
    keep : str
        What is stored per run: ``"metrics"``, or ``"trajectories"`` too (:data:`KEEP`).
    record_every : int
        The kept trajectories' recording interval, in steps.
    runs_per_task : int
        Runs per stored task (the unit a worker runs and a resumed campaign skips).
    t_final : float or None
        The base scenario's end time as the campaign overrides it, s (None: the base's own).
    replicates : int
        How many times every condition runs, each time with its own seed.
    vary : tuple of Distribution
        The ``[vary]`` distributions, in the order given.
    grid : tuple of (key, tuple of values)
        The ``[grid]`` values (full factorial, crossed with the samples).
    compare : tuple of (key, tuple of values)
        The ``[compare]`` values: every condition runs under each of their combinations (:attr:`settings`).
    raw : dict
        The campaign's tables as given.
    """

    name: str
    description: str
    source: str
    base_raw: dict
    base_source: str
    design: str
    samples: int
    seed: int
    keep: str
    record_every: int
    runs_per_task: int
    t_final: float
    replicates: int = 1
    vary: tuple = ()
    grid: tuple = ()
    compare: tuple = ()
    raw: dict = field(default_factory=dict)

    @property
    def settings(self):
        """Every combination of the [compare] values: a tuple of {key: value} dicts (one empty dict if none)."""
        keys = [k for k, _ in self.compare]
        return tuple(dict(zip(keys, combo)) for combo in itertools.product(*(v for _, v in self.compare)))

    @property
    def grid_points(self):
        """Every combination of the [grid] values, each ``replicates`` times (conditions with their own seeds)."""
        keys = [k for k, _ in self.grid]
        points = tuple(dict(zip(keys, combo)) for combo in itertools.product(*(v for _, v in self.grid)))
        return tuple(p for p in points for _ in range(self.replicates))

    @property
    def run_count(self):
        """The number of runs of the plan, counted without building it: sampled rows (Saltelli: N (D + 2))
        x grid points x replicates x settings."""
        dims = sum(len(d.coordinate_names()) for d in self.vary)
        rows = 1 if self.design == "grid" or dims == 0 else (
            self.samples * (dims + 2) if self.design == "saltelli" else self.samples)
        return (rows * math.prod(len(v) for _, v in self.grid) * self.replicates
                * math.prod(len(v) for _, v in self.compare))

    def base_scenario(self):
        """The base scenario (``[campaign] base``, with ``t_final`` applied), validated."""
        return scenario.from_dict(self.base_raw, source=self.base_source)


#: The most runs of one campaign (16 s to plan, about 7 hours to run on two cores): planning takes about 80 us
#: and 1 kB a run (2-core Xeon at 2.0 GHz, 20 000
#: runs in 1.6 s); 10 million planned silently for 35 minutes and 12 GB.
MAX_RUNS = 200_000
PLAN_S_PER_RUN, PLAN_BYTES_PER_RUN = 80e-6, 1.2e3


# --- dotted keys --------------------------------------------------------------------------
def split_key(key, where, elements=False):
    """``"vehicle.m11"`` -> ("vehicle", "m11"), ``"controller.model.m11"`` -> ("controller", "model", "m11"),
    ``"plant.parameters.munk_factor"`` -> ("plant", "parameters", "munk_factor") (a REMUS 100 parameter).

    With ``elements``, ``"initial.position[1]"`` names one element of a vector
    key: ("initial", "position", 1).
    """
    if not isinstance(key, str) or not key:
        where.fail(f"a dotted scenario key is needed, got {key!r}")
    index = None
    if elements and key.endswith("]") and "[" in key:
        key, _, number_text = key[:-1].rpartition("[")
        if not number_text.isdigit():
            where.fail(f"{key}[{number_text}]: an element index is a non-negative integer")
        index = int(number_text)
    parts = key.split(".")
    if parts[0] not in scenario.SECTION_NAMES:
        where.fail(f"{key!r}: unknown section {parts[0]!r}", ", ".join(scenario.SECTION_NAMES))
    if len(parts) < 2 or not all(parts):
        where.fail(f"{key!r} is not section.key")
    section_cls = next(c for c in scenario.SECTIONS if c.SECTION == parts[0])
    tagged = {scenario.ReferenceSettings: scenario.REFERENCE_TYPES, scenario.CurrentSettings: scenario.CURRENT_TYPES}
    if section_cls in tagged:  # a section whose type selects its keys: any type's key
        names = {f.name for cls in tagged[section_cls].values() for f in dataclasses.fields(cls)}
    else:
        names = {f.name for f in dataclasses.fields(section_cls) if f.init}
    if parts[1] not in names:
        where.fail(f"{key!r}: unknown key {parts[1]!r} of [{parts[0]}]", ", ".join(sorted(names)))
    if parts[0] == "controller" and parts[1] == "model":
        vehicle = {f.name for f in dataclasses.fields(scenario.Vehicle)}
        if len(parts) != 3 or parts[2] not in vehicle:
            where.fail(f"{key!r}: controller.model takes a vehicle key", ", ".join(sorted(vehicle)))
    elif parts[0] == "plant" and parts[1] == "parameters":
        owners = [p for p in plants.all_types() if p.parameter_names()]
        names = [n for p in owners for n in p.parameter_names()]
        if len(parts) != 3 or parts[2] not in names:
            where.fail(f"{key!r}: plant.parameters takes a {' or '.join(p.label for p in owners)} parameter",
                       ", ".join(names))
    elif len(parts) != 2:
        where.fail(f"{key!r} is nested too deep")
    return tuple(parts) if index is None else (*parts, index)


def get_value(sc, parts):
    """The validated value of a dotted key (or of one element, when the last part is an index)."""
    if isinstance(parts[-1], int):
        vector = get_value(sc, parts[:-1])
        if not isinstance(vector, tuple) or parts[-1] >= len(vector):
            raise IndexError(f"{'.'.join(parts[:-1])} has no element {parts[-1]}")
        return vector[parts[-1]]
    if parts[:2] == ("controller", "model"):
        return sc.model_vehicle[parts[2]]
    if parts[:2] == ("plant", "parameters"):
        table = sc.plant_type.parameter_table(sc)
        if parts[2] not in table:
            raise AttributeError(f"the base scenario's plant ({sc.plant_type.label}) has no parameter {parts[2]!r}")
        return table[parts[2]]
    return getattr(getattr(sc, parts[0]), parts[1])


def merge_changes(base, changes):
    """Changes (parts, value) with element changes folded into whole-vector values of ``base``, in order."""
    merged = {}
    for parts, value in changes:
        if isinstance(parts[-1], int):
            key = parts[:-1]
            vector = list(merged.get(key, get_value(base, key)))
            vector[parts[-1]] = value
            merged[key] = vector
        else:
            merged[parts] = value
    return list(merged.items())


def set_value(raw, parts, value):
    """A copy of the scenario table ``raw`` with the dotted key set."""
    out = copy.deepcopy(raw)
    table = out
    for p in parts[:-1]:
        table = table.setdefault(p, {})
    table[parts[-1]] = value
    return out


# --- parsing ----------------------------------------------------------------------------------
#: [campaign] key -> (check, default, description): what :func:`from_dict` accepts (docs/campaign_reference.rst
#: is generated from it).
CAMPAIGN_KEYS = {
    "name": (checks.text(200), "unnamed", "name shown in the report and the stored dataset"),
    "description": (checks.text(10_000), "", "what the campaign asks"),
    "base": (checks.STRING, "paper_remedied", "the base scenario: a built-in name or a TOML path relative to "
             "this file"),
    "design": (checks.choice(DESIGNS), None, "how the [vary] distributions are sampled; absent: random with "
               "[vary], else grid"),
    "samples": (number(lo=1, hi=10**7, integer=True), None, "sampled conditions (saltelli: the base sample N; "
                "sobol: a power of 2); not used by the grid design"),
    "seed": (number(lo=0, hi=2**63 - 1, integer=True), 0, "the numpy.random.SeedSequence of the design and of "
             "every run's random processes"),
    "keep": (checks.choice(KEEP), "metrics", "what is stored per run: its metrics, or also its trajectory "
             "decimated to record_every"),
    "record_every": (number(lo=1, hi=scenario.MAX_STEPS, integer=True), 100, "the kept trajectories' recording "
                     "interval, in steps (keep = \"trajectories\")"),
    "runs_per_task": (number(lo=1, hi=100_000, integer=True), None, "runs per stored task (absent: 16); a task "
                      "is the unit a worker runs and a resumed campaign skips"),
    "replicates": (number(lo=1, hi=100_000, integer=True), 1, "every condition this many times, each with its "
                   "own seed"),
    "t_final": (checks.optional(number()), None, "overrides the base scenario's integrator.t_final [s]"),
}
#: [vary."key"] entry -> description; the distribution's own parameters are :data:`DISTRIBUTIONS`.
VARY_KEYS = {
    "distribution": "the distribution of the draw: " + " | ".join(DISTRIBUTIONS),
    "scale": "absolute (the draw is the value, the default) | relative (the draw multiplies the base value) | "
             "offset (the draw is added to it)",
    "elements": "indices of the elements of a vector key that are drawn (absent: every element, each its own "
                "draw)",
}


def _parse_distribution(key, table, base_value, where):
    if not isinstance(table, dict):
        where.fail(f"expected a table with distribution and its parameters, got {table!r}")
    if "distribution" not in table:
        where.at("distribution").fail("missing: every varied key needs its distribution", ", ".join(DISTRIBUTIONS))
    kind = checks.choice(tuple(DISTRIBUTIONS))(table["distribution"], where.at("distribution"))
    names = DISTRIBUTIONS[kind]
    allowed = {*VARY_KEYS, *names}
    unknown = sorted(set(table) - allowed)
    if unknown:
        where.at(unknown[0]).fail(f"not a parameter of {kind}", ", ".join(sorted(allowed)))
    scale = checks.choice(SCALES)(table.get("scale", "absolute"), where.at("scale"))
    is_vector = isinstance(base_value, tuple)
    if not is_vector and not isinstance(base_value, (int, float)) or isinstance(base_value, bool):
        where.fail(f"{key!r} is not numeric (base value {base_value!r}); vary it with [grid] or [compare]")
    elements = table.get("elements")
    if elements is not None:
        if not is_vector:
            where.at("elements").fail(f"{key!r} is a scalar key")
        if (not isinstance(elements, list) or not elements
                or not all(isinstance(i, int) and not isinstance(i, bool) for i in elements)
                or len(set(elements)) != len(elements) or not all(0 <= i < len(base_value) for i in elements)):
            where.at("elements").fail(f"expected distinct element indices in 0..{len(base_value) - 1}, got {elements!r}")
        elements = tuple(elements)
    elif is_vector:
        elements = tuple(range(len(base_value)))
    size = len(elements) if elements is not None else 1
    params = {}
    for name in names:
        if name not in table:
            where.at(name).fail(f"missing: {kind} needs {', '.join(names)}")
        value = table[name]
        w = where.at(name)
        if isinstance(value, list):
            if len(value) != size:
                w.fail(f"has {len(value)} values for {size} varied element(s) of {key!r}",
                       f"one number, or a list of {size}")
            values = tuple(number()(v, w.at(f"[{i}]")) for i, v in enumerate(value))
        else:
            values = (number()(value, w),) * size
        params[name] = values
    p = {k: np.asarray(v) for k, v in params.items()}
    if kind in ("uniform", "truncnormal") and np.any(p["low"] >= p["high"]):
        where.at("high").fail("must be above low")
    if kind in ("normal", "truncnormal") and np.any(p["std"] <= 0):
        where.at("std").fail("must be > 0")
    if kind == "lognormal" and np.any(p["sigma"] <= 0):
        where.at("sigma").fail("must be > 0")
    return Distribution(key=key, kind=kind, params=params, scale=scale, elements=elements if is_vector else None,
                        size=size)


def _parse_values_table(table, where, base):
    """(key, values, location) of a [grid] or [compare] table; the values are checked by :func:`_check_values`."""
    if not isinstance(table, dict):
        where.fail(f"expected a table of dotted keys and lists of values, got {table!r}")
    out = []
    for key, values in table.items():
        w = where.at(f'"{key}"')
        parts = split_key(key, w, elements=True)
        if isinstance(parts[-1], int):
            try:
                get_value(base, parts)
            except (IndexError, AttributeError, TypeError):
                w.fail(f"{key!r}: the base value of {'.'.join(parts[:-1])} has no element {parts[-1]}")
        if not isinstance(values, list) or not values:
            w.fail(f"expected a non-empty list of values, got {values!r}")
        out.append((key, tuple(values), w))
    return out


def _check_values(entries, base):
    """Every value of every [grid] and [compare] key, with the first value of each other key, must give a
    valid scenario (keys that belong together, such as current.type and current.speed, are checked together)."""
    for n, (key, values, w) in enumerate(entries):
        others = [(split_key(k, w, elements=True), v[0]) for j, (k, v, _) in enumerate(entries) if j != n]
        for i, value in enumerate(values):
            try:
                raw = base.raw
                for whole, merged in merge_changes(base, others + [(split_key(key, w, elements=True), value)]):
                    raw = set_value(raw, whole, merged)
                scenario.from_dict(raw, source=base.source)
            except ScenarioError as exc:
                w.at(f"[{i}]").fail(f"{value!r} gives an invalid scenario: {exc.problem}"
                                    + (f" (at {exc.key})" if exc.key else ""), exc.allowed)


def from_dict(raw, source="<dict>", folder=None):
    """Validate a campaign given as a dict (the parsed TOML).

    Parameters
    ----------
    raw : dict
        The tables of a campaign file: ``[campaign]`` (:data:`CAMPAIGN_KEYS`), ``[vary."key"]``, ``[grid]``,
        ``[compare]`` (the module's docstring shows one).
    source : str
        Where the table came from, as the error messages and :attr:`Campaign.source` name it.
    folder : str or Path, optional
        The folder a relative ``base`` path is taken from (default: the working directory).

    Returns
    -------
    Campaign

    Raises
    ------
    ScenarioError
        Naming ``source``, the key (``vary."vehicle.m11".high``), what is wrong and what is allowed: an unknown
        section, key or distribution parameter, an invalid value, an invalid base scenario, a key given in more
        than one of [vary], [grid], [compare], a design that does not fit the tables, or more than
        :data:`MAX_RUNS` runs.

    Notes
    -----
    This function is long because it validates the file in one pass, in the order its reader meets it:
    ``[campaign]`` and the base scenario, then ``[vary]``, ``[grid]`` and ``[compare]`` against that base, then
    the checks across them (keys given twice, the design against the tables, the number of runs); each block
    reads what the blocks before it built.
    """
    top = Where(source, "")
    if not isinstance(raw, dict):
        top.fail(f"expected a table of sections, got {type(raw).__name__}")
    unknown = sorted(set(raw) - set(SECTIONS))
    if unknown:
        top.at(unknown[0]).fail("unknown section", ", ".join(SECTIONS))
    head = raw.get("campaign", {})
    where = top.at("campaign")
    if not isinstance(head, dict):
        where.fail(f"expected a table [campaign], got {head!r}")
    extra = sorted(set(head) - set(CAMPAIGN_KEYS))
    if extra:
        where.at(extra[0]).fail("unknown key", ", ".join(CAMPAIGN_KEYS))
    values = {k: (check(head[k], where.at(k)) if k in head else default) for k, (check, default, _) in
              CAMPAIGN_KEYS.items()}
    base_raw, base_source, base_folder = scenario.read_table(values["base"], folder, where.at("base"))
    base_raw = scenario.resolve_base(base_raw, base_source, base_folder or Path.cwd())
    if values["t_final"] is not None:
        base_raw = scenario.merged(base_raw, {"integrator": {"t_final": values["t_final"]}}, where)
    try:
        base = scenario.from_dict(base_raw, source=base_source)
    except ScenarioError as exc:
        where.at("base").fail(f"the base scenario is invalid: {exc}")

    vary_table = raw.get("vary", {})
    if not isinstance(vary_table, dict):
        top.at("vary").fail(f"expected tables [vary.\"key\"], got {vary_table!r}")
    vary = []
    for key, table in vary_table.items():
        w = top.at("vary").at(f'"{key}"')
        parts = split_key(key, w)
        try:
            base_value = get_value(base, parts)
        except AttributeError:
            if parts[:2] == ("plant", "parameters"):
                w.fail(f"the base scenario's plant ({base.plant_type.label}) takes no [plant.parameters] "
                       f"{parts[2]!r}", "a base scenario with [plant] model = \"remus100\"")
            w.fail(f"the base scenario has no {key!r} (a key of another [{parts[0]}] type): set the type in the "
                   "base scenario to vary it")
        vary.append(_parse_distribution(key, table, base_value, w))
    grid_entries = _parse_values_table(raw.get("grid", {}), top.at("grid"), base)
    compare_entries = _parse_values_table(raw.get("compare", {}), top.at("compare"), base)
    _check_values(grid_entries + compare_entries, base)
    grid = tuple((k, v) for k, v, _ in grid_entries)
    compare = tuple((k, v) for k, v, _ in compare_entries)
    keys = [d.key for d in vary] + [k for k, _ in grid] + [k for k, _ in compare]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        top.fail(f"the key {twice[0]!r} is given in more than one of [vary], [grid], [compare]")

    design = values["design"] or ("random" if vary else "grid")
    if design == "grid" and vary:
        where.at("design").fail("is 'grid' but [vary] gives distributions", "random, lhs, sobol, saltelli")
    if design != "grid" and not vary:
        where.at("design").fail(f"is {design!r} but [vary] is empty", "grid, or add [vary.\"key\"] tables")
    if design == "grid" and not grid and not compare:
        top.fail("nothing to run: give [grid] or [compare] values, or [vary] distributions")
    samples = values["samples"]
    if design == "grid":
        if samples is not None:
            where.at("samples").fail("is not used by the grid design")
        samples = 1
    elif samples is None:
        where.at("samples").fail(f"missing: the {design} design needs the number of samples")
    if design == "sobol" and samples & (samples - 1):
        where.at("samples").fail(f"is {samples}; Sobol sequences need a power of 2", "1, 2, 4, ..., 1024, ...")
    runs_per_task = values["runs_per_task"] or 16
    campaign = Campaign(
        name=values["name"], description=values["description"], source=source, base_raw=base.raw,
        base_source=base_source, design=design, samples=samples, seed=values["seed"], keep=values["keep"],
        record_every=values["record_every"], runs_per_task=runs_per_task, t_final=values["t_final"],
        replicates=values["replicates"],
        vary=tuple(vary), grid=grid, compare=compare, raw=copy.deepcopy(raw))
    if campaign.run_count > MAX_RUNS:  # before a plan that would take minutes and gigabytes, silently
        n = campaign.run_count
        top.at("campaign").fail(
            f"has {n:,} runs: planning them alone would take about {n * PLAN_S_PER_RUN / 60:,.0f} min and "
            f"{n * PLAN_BYTES_PER_RUN / 1e9:,.1f} GB, and running them at least {n * 0.24 / 2 / 86400:,.1f} days "
            "on two cores", f"at most {MAX_RUNS:,} runs (fewer samples, grid values or settings)")
    return campaign


def load(path):
    """Load a campaign file (TOML); relative ``base`` paths are taken from its folder.

    Parameters
    ----------
    path : str or Path
        The campaign file (relative: to the working directory).

    Returns
    -------
    Campaign

    Raises
    ------
    ScenarioError
        When the file is missing, cannot be read or is not valid TOML, or the campaign is invalid (as for
        :func:`from_dict`).
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(str(path), "", "is a folder, not a campaign file" if path.is_dir() else "no such file")
    raw = scenario_tables.read_toml(path)  # as a scenario file is read (deep nesting, huge integers: one line)
    return from_dict(raw, source=str(path), folder=path.parent)

