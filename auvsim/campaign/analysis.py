"""What a campaign's runs say: robustness, paired differences, Sobol indices, success maps.

Every function takes the consolidated dataset of :func:`auvsim.campaign.run`
(dimension ``run``) and returns plain dicts and arrays that the report
(:mod:`.report`) turns into tables and figures.  Intervals are percentile
bootstrap intervals (seeded, 95 %) or SALib's, and every function says how
many runs it could use and how it treated the runs that did not complete.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["bootstrap_interval", "failure_drivers", "metric", "paired", "paired_metrics", "robustness",
           "sobol_indices", "success_map", "worst_corner_error"]

#: The right-angle corners of the Section 5 reference, where the paper claims E within 2 m.
RIGHT_ANGLE_CORNERS = ("b", "c", "d", "e", "f")
#: Metrics compared between two settings (lower is better for every one of them).
PAIRED_METRICS = ("e_u_peak", "e_q_peak", "e_r_peak", "e_u_peak_at_corners", "e_q_peak_at_corners",
                  "e_r_peak_at_corners", "tau_u_peak_commanded", "tau_q_peak_commanded", "tau_r_peak_commanded",
                  "corner_E_max_worst",
                  # the path-frame errors and the inputs' cost, for comparing controller families (docs/baselines.md)
                  "cross_track_rms", "cross_track_peak_at_corners", "vertical_track_rms", "E_rms",
                  "tau_u_rms_applied", "tau_q_rms_applied", "tau_r_rms_applied",
                  "tau_u_time_beyond_limit_s", "tau_q_time_beyond_limit_s", "tau_r_time_beyond_limit_s")


def worst_corner_error(ds, corners=RIGHT_ANGLE_CORNERS):
    """Per run, the largest E over the given corners (NaN where a corner was not reached).

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``), with ``corner_E_max``.
    corners : sequence of str
        Corner labels of the reference; those the result has no column for are left out (none: every run NaN).
        Default: the right-angle corners of the Section 5 reference, :data:`RIGHT_ANGLE_CORNERS`.

    Returns
    -------
    ndarray (runs,)
        The largest ``corner_E_max`` over ``corners``, m; NaN for a run that did not reach one of them.
    """
    present = [c for c in corners if c in ds["corner"].values]
    if not present:
        return np.full(ds.sizes["run"], np.nan)
    values = ds["corner_E_max"].sel(corner=present).values
    out = np.max(values, axis=1)
    return np.where(np.all(np.isfinite(values), axis=1), out, np.nan)


def metric(ds, name):
    """A metric per run, including the derived ``corner_E_max_worst``.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``).
    name : str
        A variable of ``ds`` with dimension ``run`` (a metric: docs/results_reference.rst), or
        ``"corner_E_max_worst"``: :func:`worst_corner_error` over :data:`RIGHT_ANGLE_CORNERS`.

    Returns
    -------
    ndarray of float (runs,)
        NaN where a run did not give the metric.
    """
    if name == "corner_E_max_worst":
        return worst_corner_error(ds)
    return ds[name].values.astype(float)


def bootstrap_interval(values, statistic=np.mean, n=10_000, seed=0, level=0.95):
    """Percentile bootstrap interval of ``statistic`` of the finite ``values``.

    Parameters
    ----------
    values : array_like
        The sample; NaN and infinite values are left out.
    statistic : callable
        The statistic, called as ``statistic(resamples, axis=1)`` on an (n, size) array of resamples (a NumPy
        reduction: ``np.mean``, ``np.median``, ...).  Default: the mean.
    n : int
        Number of resamples.
    seed : int
        Seed of the resampling (:func:`numpy.random.default_rng`): the same seed gives the same interval.
    level : float
        Confidence level, in (0, 1): the interval spans the quantiles ``(1 - level) / 2`` and
        ``(1 + level) / 2`` of the resampled statistic.

    Returns
    -------
    (float, float)
        The interval's lower and upper end; ``(nan, nan)`` with fewer than two finite values.
    """
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size < 2:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    # resamples in blocks of at most ~2e7 indices (160 MB): the same stream as one draw of (n, size)
    block = max(1, min(n, 20_000_000 // values.size))
    stats = np.concatenate([statistic(values[rng.integers(0, values.size, size=(min(block, n - start),
                                                                               values.size))], axis=1)
                            for start in range(0, n, block)])
    lo, hi = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return (float(lo), float(hi))


def robustness(ds, threshold=2.0, corners=RIGHT_ANGLE_CORNERS, worst=5):
    """Fraction that completes, corner errors, and the worst runs.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``).
    threshold : float
        The corner error that counts as a success, m (the paper claims E within 2 m at the corners).
    corners : sequence of str
        The corners whose largest error is judged (default: :data:`RIGHT_ANGLE_CORNERS`).
    worst : int
        How many of the worst runs ``worst_runs`` lists.

    Returns
    -------
    dict
        ``runs``, ``completed`` (fraction), ``errors`` (runs that raised),
        ``events`` (name -> count), ``worst_corner`` quantiles of the largest
        corner error over ``corners`` among completed runs, ``within``
        (fraction of all runs that complete with every corner within
        ``threshold``, with its bootstrap interval ``within_interval``; ``completed_interval`` likewise;
        ``threshold_m``, the threshold), ``corners``: per-corner median, q95, max and runs that reached it, and
        ``worst_runs`` (run, outcome, error, coordinates) sorted worst first
        (runs ended by an event come first); ``corners_reached``, the corners of ``corners`` that a run
        reached (none: the horizon ends before the first, and ``within`` says nothing).
    """
    n = ds.sizes["run"]
    completed = ds["completed"].values.astype(bool)
    status_ok = np.array([s == "ok" for s in ds["status"].values])
    worst_err = worst_corner_error(ds, corners)
    within = completed & np.nan_to_num(worst_err <= threshold, nan=False)
    events = {}
    for e in ds["event"].values:
        if e:
            events[str(e)] = events.get(str(e), 0) + 1
    finite = worst_err[completed & np.isfinite(worst_err)]
    quantiles = {f"q{int(q * 100):02d}": float(np.quantile(finite, q)) for q in (0.05, 0.25, 0.5, 0.75, 0.95)} \
        if finite.size else {}
    per_corner = {}
    for c in ds["corner"].values:
        v = ds["corner_E_max"].sel(corner=c).values
        v = v[np.isfinite(v)]
        per_corner[str(c)] = {"median": float(np.median(v)) if v.size else math.nan,
                              "q95": float(np.quantile(v, 0.95)) if v.size else math.nan,
                              "max": float(np.max(v)) if v.size else math.nan, "reached": int(v.size)}
    order = np.lexsort((-np.nan_to_num(worst_err, nan=np.inf), completed))
    coordinate_names = [c for c in ds.coords if ds.coords[c].dims == ("run",) and c not in ("run",)]
    worst_runs = []
    for i in order[:worst]:
        worst_runs.append({
            "run": int(ds["run"].values[i]),
            "outcome": "completes" if completed[i] else (str(ds["event"].values[i]) or str(ds["status"].values[i])),
            "event_time": float(ds["event_time"].values[i]),
            "worst_corner_E": float(worst_err[i]),
            "coords": {c: _plain(ds.coords[c].values[i]) for c in coordinate_names},
        })
    return {
        "runs": n,
        "completed": float(completed.mean()),
        "completed_interval": bootstrap_interval(completed.astype(float)),
        "errors": int((~status_ok).sum()),
        "events": events,
        "threshold_m": threshold,
        "within": float(within.mean()),
        "within_interval": bootstrap_interval(within.astype(float)),
        "worst_corner": quantiles,
        "corners": per_corner,
        "corners_reached": [c for c in corners if per_corner.get(c, {}).get("reached", 0) > 0],
        "worst_runs": worst_runs,
    }


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    return value


#: The velocity errors of the paired metrics: e_u, e_q, e_r mean other things for another controller family
#: (docs/baselines.md §4), so a comparison of families leaves them out.
VELOCITY_ERROR_METRICS = tuple(n for n in PAIRED_METRICS if n.startswith(("e_u", "e_q", "e_r")))


def paired_metrics(campaign):
    """The metrics a campaign's settings are paired on: :data:`PAIRED_METRICS`, without the velocity errors
    when its settings compare controller families.

    Parameters
    ----------
    campaign : Campaign
        The campaign (:func:`auvsim.campaign.load`); its ``[compare]`` keys decide.

    Returns
    -------
    tuple of str
        :data:`PAIRED_METRICS`, without :data:`VELOCITY_ERROR_METRICS` where ``[compare]`` varies
        ``controller.family`` (e_u, e_q, e_r mean other things for another family).
    """
    if any(key == "controller.family" for key, _ in campaign.compare):
        return tuple(n for n in PAIRED_METRICS if n not in VELOCITY_ERROR_METRICS)
    return PAIRED_METRICS


def paired(ds, setting_a, setting_b, names=PAIRED_METRICS, seed=0):
    """Paired differences a - b over the conditions run under both settings.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``),
        with ``condition`` and ``setting``.
    setting_a, setting_b : int
        The settings compared (indices of :attr:`Campaign.settings`, the ``setting`` of ``ds``).
    names : sequence of str
        The metrics compared (:func:`metric`; default: :data:`PAIRED_METRICS`, see :func:`paired_metrics`).
    seed : int
        Seed of the bootstrap intervals (:func:`bootstrap_interval`).

    Returns
    -------
    dict
        metric -> ``pairs`` (conditions with both values finite),
        ``dropped`` (conditions where a run did not give the metric),
        ``mean``, ``mean_interval``, ``median``, ``median_interval``,
        ``relative_median`` (median of (a - b) / b) and ``relative_median_interval``, ``a_better`` and
        ``b_better`` (the fractions of pairs with a < b and a > b; lower is
        better for every metric here; the rest are ties), and ``differences`` (the array of a - b).
    """
    setting = ds["setting"].values
    condition = ds["condition"].values
    out = {}
    ia = {c: i for i, (c, s) in enumerate(zip(condition, setting)) if s == setting_a}
    ib = {c: i for i, (c, s) in enumerate(zip(condition, setting)) if s == setting_b}
    common = sorted(set(ia) & set(ib))
    for name in names:
        values = metric(ds, name)
        a = np.array([values[ia[c]] for c in common])
        b = np.array([values[ib[c]] for c in common])
        ok = np.isfinite(a) & np.isfinite(b)
        d = a[ok] - b[ok]
        rel = d / np.where(b[ok] != 0, b[ok], np.nan)
        out[name] = {
            "pairs": int(ok.sum()), "dropped": int((~ok).sum()),
            "mean": float(np.mean(d)) if d.size else math.nan,
            "mean_interval": bootstrap_interval(d, np.mean, seed=seed),
            "median": float(np.median(d)) if d.size else math.nan,
            "median_interval": bootstrap_interval(d, np.median, seed=seed),
            "relative_median": float(np.nanmedian(rel)) if np.isfinite(rel).any() else math.nan,
            "relative_median_interval": bootstrap_interval(rel, np.nanmedian, seed=seed),
            "a_better": float(np.mean(d < 0)) if d.size else math.nan,
            "b_better": float(np.mean(d > 0)) if d.size else math.nan,
            "differences": d,
        }
    return out


def sobol_indices(ds, plan, names, seed=0):
    """First-order and total Sobol indices (SALib) of metrics over the varied parameters.

    Only for Saltelli designs.  A metric a run could not give (an event ended
    it before a corner) is replaced by the largest value of that metric over
    the runs that gave it, and the count of replaced runs is returned, so that
    a failure counts as a bad outcome rather than being dropped (SALib needs
    every sample).

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``),
        with ``condition`` and ``setting``.
    plan : Plan
        The campaign's plan (:func:`auvsim.campaign.plan`): its SALib problem.
    names : sequence of str
        The metrics analysed (:func:`metric`); a metric no run gave is left out.
    seed : int
        Seed of SALib's bootstrap of the confidence intervals (SALib is given ``seed + 1``: it draws unseeded
        for 0).

    Returns
    -------
    dict
        metric -> {``S1``, ``S1_conf``, ``ST``, ``ST_conf``: parameter -> value;
        ``replaced``: runs whose value was replaced}; per setting if there are
        several (keyed ``metric@setting``).

    Raises
    ------
    ValueError
        When the plan is not of a Saltelli design (``design = "saltelli"``).
    """
    from SALib.analyze import sobol  # noqa: PLC0415

    problem = plan.salib_problem
    if problem is None:
        raise ValueError("Sobol indices need a Saltelli design (design = \"saltelli\")")
    out = {}
    n_settings = plan.n_settings
    for s in range(n_settings):
        select = ds["setting"].values == s
        order = np.argsort(ds["condition"].values[select])
        for name in names:
            y = metric(ds, name)[select][order]
            bad = ~np.isfinite(y)
            if bad.all():
                continue
            y = np.where(bad, np.nanmax(y), y)
            # SALib draws its bootstrap unseeded when the seed is falsy (`if seed:`): 0 would not reproduce
            # with one or two base samples a bootstrap resample has no variance: its indices are NaN, said
            # by the NaN and not by NumPy's warning from inside SALib
            with np.errstate(divide="ignore", invalid="ignore"):
                result = sobol.analyze(problem, y, calc_second_order=False, conf_level=0.95, num_resamples=1000,
                                       seed=seed + 1, print_to_console=False)
            key = name if n_settings == 1 else f"{name}@{s}"
            out[key] = {k: dict(zip(problem["names"], map(float, result[k]))) for k in ("S1", "S1_conf", "ST",
                                                                                        "ST_conf")}
            out[key]["replaced"] = int(bad.sum())
    return out


def success_map(ds, x, y, value="completed", xs=None, ys=None):
    """A metric over two grid keys: (x values, y values, table[y, x]) of the mean over repeated runs.

    ``xs``, ``ys``: the values in the order to show them (default: sorted).

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``).
    x, y : str
        The coordinates of ``ds`` (dotted ``[grid]`` or ``[compare]`` keys) along the table's columns and rows.
    value : str
        The metric averaged (:func:`metric`; default: ``"completed"``, the fraction of runs that complete).
    xs, ys : array_like, optional
        The values of ``x`` and ``y`` in the order to show them, as the coordinates hold them (a vector value:
        its text, ``"300/100/inf"``); default: every value, sorted.

    Returns
    -------
    xs, ys : ndarray
        The values along the columns and the rows.
    table : ndarray (len(ys), len(xs))
        The mean of ``value`` over the runs at each pair of values (NaN where there is no run, or none gave
        the metric).
    """
    xs = np.unique(ds.coords[x].values) if xs is None else np.asarray(xs, dtype=object)
    ys = np.unique(ds.coords[y].values) if ys is None else np.asarray(ys, dtype=object)
    table = np.full((len(ys), len(xs)), np.nan)
    values = metric(ds, value)
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            select = (ds.coords[x].values == xv) & (ds.coords[y].values == yv)
            if select.any():
                table[j, i] = np.nanmean(values[select]) if np.isfinite(values[select]).any() else np.nan
    return xs, ys, table


def failure_drivers(ds, plan, top=8):
    """Which varied parameters separate the runs that end early from those that complete.

    For every varied element: the median quantile of its draw among the runs
    that did not complete, against 50 % for all runs, and the Mann-Whitney
    two-sided p-value of the draws of failed against completed runs.  Sorted
    by p-value; only for random-type designs.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign's consolidated result (:func:`auvsim.campaign.run`, dimension ``run``),
        with ``condition`` and ``completed``.
    plan : Plan
        The campaign's plan (:func:`auvsim.campaign.plan`): the design in the unit hypercube, whose values are
        the draws' quantiles.
    top : int
        How many of the parameters (those of the smallest p-values) are returned.

    Returns
    -------
    list of dict
        ``parameter`` (a varied element, ``key`` or ``key[i]``), ``median_quantile_failed``, ``p_value`` and
        ``failed`` (the number of runs that did not complete), smallest p-value first; empty when nothing is
        varied or fewer than 3 runs fail or fewer than 3 complete.
    """
    from scipy import stats  # noqa: PLC0415

    if not plan.dimension_names:
        return []
    per_grid = max(1, plan.n_conditions // len(plan.unit_samples))
    u = plan.unit_samples[ds["condition"].values // per_grid]
    failed = ds["completed"].values == 0
    if failed.sum() < 3 or (~failed).sum() < 3:
        return []
    rows = []
    for i, name in enumerate(plan.dimension_names):
        p = stats.mannwhitneyu(u[failed, i], u[~failed, i], alternative="two-sided").pvalue
        rows.append({"parameter": name, "median_quantile_failed": float(np.median(u[failed, i])),
                     "p_value": float(p), "failed": int(failed.sum())})
    return sorted(rows, key=lambda r: r["p_value"])[:top]
