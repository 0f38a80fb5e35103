"""The runs of a campaign: conditions drawn from its design, crossed with its settings.

A *condition* is one draw of the varied keys (and one grid point); a *setting*
is one combination of the ``[compare]`` values.  Every condition runs under
every setting with the same draws and the same seed for its random processes,
so that differences between settings are paired.  Run ``r`` is condition
``r // n_settings`` under setting ``r % n_settings``.

Seeds: one :class:`numpy.random.SeedSequence` from the campaign's ``seed``,
spawned in two: the first gives the design (the random design draws each
sample from a child of its own; the other designs are seeded from one child),
the second a child per condition (a sample at a grid point), the seed of its
run's random processes.  The conditions at the grid points of one sample share
its draws.  The same
campaign file therefore gives the same runs bitwise, on any executor and in
any order of execution; another seed gives other runs.  Latin hypercube and
Sobol designs come from :mod:`scipy.stats.qmc`, Saltelli designs (for Sobol
indices) from SALib, all seeded from the same sequence, and all turned into
values by the inverse CDF of each distribution.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import spec as campaign_spec


@dataclass(frozen=True)
class Run:
    """One run of a campaign.

    Attributes
    ----------
    run, condition, setting : int
    changes : tuple of (parts, value)
        Dotted-key parts and the value to set, applied to the base scenario in order.
    seed : int
        Seed of the run's random processes (the same for every setting of a condition).
    coords : dict
        Coordinate name -> value (the varied elements, the grid and compare values).
    """

    run: int
    condition: int
    setting: int
    changes: tuple
    seed: int
    coords: dict


@dataclass(frozen=True)
class Plan:
    """Every run of a campaign, and what the analysis needs to know about the design."""

    runs: tuple
    n_conditions: int
    n_settings: int
    unit_samples: np.ndarray      # (n_samples, n_dims) in [0, 1): the design before the distributions
    dimension_names: tuple        # one per column of unit_samples
    salib_problem: dict = None    # for Saltelli designs: the problem SALib analyses


def _dimensions(campaign):
    names = []
    for d in campaign.vary:
        names += d.coordinate_names()
    return tuple(names)


def unit_samples(campaign, sequence):
    """The design in the unit hypercube: (samples, dimensions), one row per sampled condition."""
    n, dims = campaign.samples, len(_dimensions(campaign))
    design = campaign.design
    if design == "grid" or dims == 0:
        return np.zeros((1, 0)), None
    if design == "random":
        rows = [np.random.default_rng(child).random(dims) for child in sequence.spawn(n)]
        return np.array(rows), None
    rng = np.random.default_rng(sequence.spawn(1)[0])
    from scipy.stats import qmc  # noqa: PLC0415

    if design == "lhs":
        return qmc.LatinHypercube(d=dims, seed=rng).random(n), None
    if design == "sobol":
        return qmc.Sobol(d=dims, scramble=True, seed=rng).random(n), None
    from SALib.sample import sobol as saltelli  # noqa: PLC0415

    problem = {"num_vars": dims, "names": list(_dimensions(campaign)), "bounds": [[0.0, 1.0]] * dims}
    samples = saltelli.sample(problem, n, calc_second_order=False, scramble=True,
                              seed=int(rng.integers(2**31 - 1)))
    # the unit cube's closed edges would map to infinite draws of unbounded distributions
    return np.clip(samples, 1e-12, 1 - 1e-12), problem


def _values(campaign, base, u):
    """Dotted-key changes for one row ``u`` of the unit design."""
    changes, coords, column = [], {}, 0
    for d in campaign.vary:
        parts = tuple(d.key.split("."))
        draw = d.ppf(u[column:column + d.size][None, :])[0]
        column += d.size
        base_value = campaign_spec.get_value(base, parts)
        if d.elements is None:
            value = _scaled(d.scale, float(base_value), float(draw[0]))
            coords[d.key] = value
        else:
            value = list(map(float, base_value))
            for i, element in enumerate(d.elements):
                value[element] = _scaled(d.scale, value[element], float(draw[i]))
                coords[f"{d.key}[{element}]"] = value[element]
        changes.append((parts, value))
    return changes, coords


def _scaled(scale, base, draw):
    if scale == "relative":
        return base * draw
    if scale == "offset":
        return base + draw
    return draw


def coordinate(value):
    """A value as a dataset coordinate: numbers stay numbers, a list of numbers becomes ``"300/100/inf"``,
    anything else its text."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, (list, tuple)) and value and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        return "/".join(f"{float(v):g}" for v in value)
    return str(value)


def plan(campaign):
    """Every run of ``campaign``, in order (:class:`Plan`).

    Run ``r`` is condition ``r // n_settings`` under setting ``r % n_settings``; the same campaign gives the
    same plan, bitwise (the module's docstring says how the seeds are drawn).

    Parameters
    ----------
    campaign : Campaign
        A validated campaign (:func:`auvsim.campaign.load`, :func:`auvsim.campaign.from_dict`).

    Returns
    -------
    Plan
        The runs (each with its scenario changes, seed and coordinates), the counts of conditions and
        settings, the design in the unit hypercube and, for a Saltelli design, SALib's problem.
    """
    base = campaign.base_scenario()
    sequence = np.random.SeedSequence(campaign.seed)
    design_sequence, condition_sequence = sequence.spawn(2)
    u, problem = unit_samples(campaign, design_sequence)
    grid_points = campaign.grid_points
    settings = campaign.settings
    n_conditions = len(u) * len(grid_points)
    children = condition_sequence.spawn(n_conditions)
    runs = []
    condition = 0
    for row in u:
        drawn, coords = _values(campaign, base, row)
        for point in grid_points:
            grid_changes = [(campaign_spec.split_key(k, None, elements=True), v) for k, v in point.items()]
            seed = int(children[condition].generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
            condition_coords = dict(coords, **{k: coordinate(v) for k, v in point.items()})
            for s, setting in enumerate(settings):
                setting_changes = [(campaign_spec.split_key(k, None, elements=True), v) for k, v in setting.items()]
                changes = campaign_spec.merge_changes(base, drawn + grid_changes + setting_changes)
                runs.append(Run(run=len(runs), condition=condition, setting=s, changes=tuple(changes), seed=seed,
                                coords=dict(condition_coords, **{k: coordinate(v) for k, v in setting.items()})))
            condition += 1
    return Plan(runs=tuple(runs), n_conditions=n_conditions, n_settings=len(settings), unit_samples=u,
                dimension_names=_dimensions(campaign), salib_problem=problem)


def scenario_table(campaign, run):
    """The scenario table (dict) of one run: the base with the run's changes, and its seed."""
    raw = campaign.base_raw
    for parts, value in run.changes:
        raw = campaign_spec.set_value(raw, parts, value)
    raw = campaign_spec.set_value(raw, ("scenario", "name"), f"{campaign.name} run {run.run}")
    return campaign_spec.set_value(raw, ("scenario", "seed"), run.seed)
