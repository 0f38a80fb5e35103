"""The exogenous signal of a run on its half-step grid: reference jet and disturbances, chunk by chunk.

The RK4 step needs the exogenous row (jet p_d .. p_d''' and disturbances) at
t_k, t_k + h/2 and t_k + h; a run of n steps needs 2n + 1 rows.  Computing
the jet of a reference costs about a tenth of the rollout itself, and in a
campaign every run of the same reference (whatever its vehicle, gains or
start) needs the same rows.  :class:`ExoRows` therefore takes the jet of the
reference *without* its shaped start from a small process-wide cache (one
entry per reference, horizon and step, bounded in size and shared by
threads), adds the shaped start where it acts (its first seconds), and
fills in the water (:mod:`auvsim.signals.environment`: disturbances, current, sensor
errors).  The jet is the one a direct evaluation at the same times gives,
bit for bit, and the random processes advance in time order only.

:meth:`ExoRows.chunk` hands the compiled loop the rows of a chunk without
copying the jet: the loop reads the jet columns straight from the cached jet
and the other columns from rows of the water alone (a single row when the
water is the same at all times), and assembles each stage row itself
(``_loop_common.h``, ``exo_stage``).  Where the shaped start acts, the loop
adds it to the rows it reads (from the cached blend weights and the run's
offset) when the water does not change in time; otherwise the chunk holds a
blended copy of the jet, from which the water is computed.  The values are
those of :meth:`ExoRows.rows`, bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections import OrderedDict

import numpy as np

from ..signals import references
from ..signals.environment import Environment

#: Largest jet kept in the cache, bytes (1600 s at h = 0.01 s is 31 MB).
CACHE_ENTRY_BYTES = 64e6
#: What the cache may hold in all, bytes: the jets of several references and horizons (a campaign
#: over a few references, a benchmark over several horizons) and their small blend weights.
CACHE_BYTES = 256e6

_cache = OrderedDict()
_lock = threading.Lock()


def _cached(key, compute):
    """The cached array of ``key``, or ``compute()`` kept under it (read-only)."""
    with _lock:
        if key in _cache:
            _cache.move_to_end(key)
            return _cache[key]
    value = compute()
    value.setflags(write=False)
    with _lock:
        _cache[key] = value
        while len(_cache) > 1 and sum(v.nbytes for v in _cache.values()) > CACHE_BYTES:
            _cache.popitem(last=False)
    return value


def clear_cache():
    with _lock:
        _cache.clear()


class ExoRows:
    """The exogenous rows of one run of ``sc`` over ``n_steps`` steps.

    Parameters
    ----------
    sc : Scenario
    n_steps : int
        Steps of the run (rows at the half steps 0 .. 2 n_steps).
    """

    def __init__(self, sc, n_steps):
        self.sc = sc
        self.t0, self.h = sc.integrator.t_start, sc.integrator.h
        self.n_rows = 2 * n_steps + 1
        traj = sc.trajectory
        self.shaped = traj if isinstance(traj, references.ShapedStart) else None
        self.base = self.shaped.base if self.shaped else traj
        self.exo = sc.layouts.exo  # the family's exogenous row (the REMUS 100's noise has roll and its rate)
        self.jet_columns = self.exo.slice("jet")
        self.environment = Environment(sc, self.h / 2)
        self.cached = None
        if self.n_rows * references.JET_SIZE * 8 <= CACHE_ENTRY_BYTES:
            settings = dataclasses.replace(sc.reference, initial_blend_time=0.0)
            key = (settings, self.t0, self.h, self.n_rows)
            self.cached = _cached(key, lambda: self.base.jet(self.times(0, self.n_rows)))
        #: chunks that start before this step hold the shaped start; where the water changes in time
        #: they are a blended copy of the jet, and :meth:`chunk_length` ends a chunk here
        self.blend_until_step = 0
        #: the leading rows that the shaped start changes
        self.blended_rows = 0
        self.blend_weights = None
        if self.shaped is not None:
            self.blended_rows = self._blended_rows()
            self.blend_until_step = min(n_steps, -(-self.blended_rows // 2))
            count = 2 * self.blend_until_step + 1
            key = ("blend", self.shaped.t0, self.shaped.duration, self.t0, self.h, count)
            self.blend_weights = _cached(key, lambda: self.shaped.blend_weights(self.times(0, count)))

    def _blended_rows(self):
        """The number of leading rows that the shaped start changes."""
        end = self.shaped.t0 + self.shaped.duration
        k = min(self.n_rows, max(0, int(math.ceil((end - self.t0) / (self.h / 2)))))
        while k > 0 and not self._blends_row(k - 1):
            k -= 1
        while k < self.n_rows and self._blends_row(k):
            k += 1
        return k

    def _blends_row(self, row):
        return bool(self.shaped.blends_at(self.times(row, 1))[0])

    def chunk_length(self, step, n):
        """The steps of a chunk from ``step``: ``n``, but, where the shaped start is a blended copy
        (:meth:`chunk`), ending where it ends, so that the chunks after it read the cached jet in place
        (the rows do not depend on the chunking)."""
        if step < self.blend_until_step and not self.reads_in_place:
            return min(n, self.blend_until_step - step)
        return n

    def times(self, first_row, n_rows):
        """Times of the rows ``first_row`` ..: t0 + row h / 2."""
        return self.t0 + (first_row + np.arange(n_rows)) * (self.h / 2)

    def rows(self, step, n):
        """The 2 n + 1 rows of steps ``step`` .. ``step + n`` (stage times t_k, t_k + h/2, t_k + h).

        Rows come in time order; rows within the last chunk returned (the
        final state of a run that stopped inside a chunk) are served from it,
        so that the random processes are never drawn twice.
        """
        first, count = 2 * step, 2 * n + 1
        last = self._served(first, count)
        if last is not None:
            return last.full_rows(first - last.first, count)
        chunk = ExoChunk(first, full=self._compute(first, count))
        self._last = chunk
        return chunk.full

    def chunk(self, step, n):
        """The rows of steps ``step`` .. ``step + n`` as an :class:`ExoChunk` for the compiled loop.

        The jet is read in place from the cache.  Where the shaped start acts,
        the chunk carries its blend for the compiled loop to add when the water
        does not change in time (:attr:`reads_in_place`), and is a blended copy
        of the jet otherwise; for a jet too long to cache the rows are whole, as
        :meth:`rows` gives them.
        """
        first, count = 2 * step, 2 * n + 1
        last = self._served(first, count)
        if last is not None:
            return ExoChunk(first, full=last.full_rows(first - last.first, count))
        if self.cached is None or self.jet_columns.start != 0:
            chunk = ExoChunk(first, full=self._compute(first, count))
        else:
            jet = self.cached[first:first + count]
            blend = None
            offset, width = self.jet_columns.stop, len(self.exo) - self.jet_columns.stop
            if first < self.blended_rows:
                if self.reads_in_place:  # the compiled loop adds the blend to the rows it reads
                    inside = min(count, self.blended_rows - first)
                    blend = (self.blend_weights[first:first + inside], self.shaped.blend_offset())
                else:  # the water depends on the blended reference: a blended copy
                    jet = self._blend(first, count, jet.copy())
            if self.environment.time_invariant:
                head = jet[:1] if blend is None else references.add_blend_rows(jet[:1].copy(), blend[0][:1], blend[1])
                env = self.environment.fill_deterministic(np.empty((1, width)), self.times(first, 1), head,
                                                          offset)[0]
            else:
                env = self.environment.fill(np.empty((count, width)), first, self.times(first, count), jet,
                                            offset)
            chunk = ExoChunk(first, jet=jet, env=env, blend=blend)
        self._last = chunk
        return chunk

    @property
    def reads_in_place(self):
        """True when every chunk reads the cached jet in place and the water as one row (still or steady
        water): the compiled loop adds the shaped start itself, and a chunk costs no memory whatever
        its length."""
        return self.cached is not None and self.environment.time_invariant

    def _blend(self, first, count, jet):
        """The shaped start added to ``jet``, the base reference's rows ``first`` .. (C-contiguous)."""
        weights = None
        if first + count <= len(self.blend_weights):
            weights = self.blend_weights[first:first + count]
        return self.shaped.add_blend(self.times(first, count), jet, weights)

    def _served(self, first, count):
        last = getattr(self, "_last", None)
        if last is not None and last.first <= first and first + count <= last.first + last.n_rows:
            return last
        return None

    def _compute(self, first, count):
        t = self.times(first, count)
        out = np.empty((count, len(self.exo)))
        if self.cached is not None:
            out[:, self.jet_columns] = self.cached[first:first + count]
        else:
            out[:, self.jet_columns] = self.base.jet(t)
        if self.shaped is not None and self.shaped.blends_at(t[0]):
            out[:, self.jet_columns] = self._blend(first, count, np.ascontiguousarray(out[:, self.jet_columns]))
        return self.environment.fill(out, first, t, out[:, self.jet_columns])


class ExoChunk:
    """The exogenous rows ``first`` .. of a chunk, whole or split (jet and water apart).

    A split chunk's shaped start (``blend``: the weights of its first rows and the run's offset) is
    added to its jet in one place, :meth:`jet_rows` (with :func:`auvsim.signals.references.add_blend_rows`,
    whose products and sums the C loop's ``exo_fill`` repeats): the whole rows, the recorded reference
    positions and the in-process backends' rows all come from it.

    Attributes
    ----------
    first : int
        The row index of the chunk's first row.
    arguments : dict
        What the C loops take as the exogenous rows (keyword arguments): ``rows`` (whole rows), or
        ``jet``, ``env``, ``env_constant`` (the water as one row for all times) and, where the shaped
        start acts, ``blend_weights`` and ``blend_offset``.
    """

    def __init__(self, first, full=None, jet=None, env=None, blend=None):
        self.first, self.full, self.jet, self.env, self.blend = first, full, jet, env, blend
        if full is not None:
            self.n_rows, self.arguments = len(full), {"rows": full}
        else:
            self.n_rows = len(jet)
            self.arguments = {"jet": jet, "env": env, "env_constant": env.ndim == 1}
            if blend is not None:
                self.arguments.update(blend_weights=blend[0], blend_offset=blend[1])

    @classmethod
    def from_arguments(cls, arguments):
        """The chunk of a loop call's keyword arguments (the in-process backends' view of them)."""
        if arguments.get("rows") is not None:
            rows = np.asarray(arguments["rows"])
            if rows.ndim != 2:
                raise ValueError(f"rows: expected (rows, columns), got shape {rows.shape}")
            return cls(0, full=rows)
        blend = None
        if arguments.get("blend_weights") is not None:
            blend = (np.asarray(arguments["blend_weights"]), np.asarray(arguments["blend_offset"]))
        env = np.asarray(arguments["env"])
        env = env.reshape(-1) if arguments.get("env_constant") else env.reshape(len(arguments["jet"]), -1)
        return cls(0, jet=np.asarray(arguments["jet"]), env=env, blend=blend)

    def jet_rows(self, rows):
        """The jet (and, for whole rows, every column) of the chunk's ``rows`` (indices), the shaped start
        added: a new array."""
        rows = np.asarray(rows, dtype=np.int64)
        if self.full is not None:
            return self.full[rows]
        out = self.jet[rows]
        if self.blend is not None:
            weights, offset = self.blend
            inside = rows < len(weights)
            if inside.any():
                out[inside] = references.add_blend_rows(out[inside], weights[rows[inside]], offset)
        return out

    def full_rows(self, start, count):
        """Whole rows ``start`` .. ``start + count`` of the chunk (a new array)."""
        rows = np.arange(start, start + count)
        if self.full is not None:
            return self.full[start:start + count].copy()
        n_jet = self.jet.shape[1]
        out = np.empty((count, n_jet + self.env.shape[-1]))
        out[:, :n_jet] = self.jet_rows(rows)
        out[:, n_jet:] = self.env if self.env.ndim == 1 else self.env[start:start + count]
        return out

    def jet_columns(self, rows, columns):
        """``rows`` x ``columns`` of the chunk (columns within the jet, e.g. the reference position)."""
        width = (self.full if self.full is not None else self.jet).shape[1]
        if len(columns) and max(columns) >= width:
            raise ValueError(f"columns {list(columns)} are not all within the jet's {width}")
        if not len(rows):
            return np.empty((0, len(columns)))
        return self.jet_rows(rows)[:, columns]


#: The keyword arguments of the exogenous rows that every C loop takes (:attr:`ExoChunk.arguments`).
ROW_ARGUMENTS = ("rows", "jet", "env", "env_constant", "blend_weights", "blend_offset")


def check_row_arguments(arguments, function):
    """Refuse, as the C loops do, a keyword argument that is not one of :data:`ROW_ARGUMENTS`."""
    unknown = sorted(set(arguments) - set(ROW_ARGUMENTS))
    if unknown:
        raise TypeError(f"{function}() got an unexpected keyword argument {unknown[0]!r}")


def arguments_for_steps(arguments, n_steps):
    """A chunk's keyword arguments (:attr:`ExoChunk.arguments`) cut to its first ``n_steps`` steps (2 n + 1
    rows): for a pass over fewer steps than the chunk was made for (the adjoint's backward sweep of a run
    that ended inside it)."""
    n_rows = 2 * n_steps + 1
    out = dict(arguments)
    for name in ("rows", "jet", "blend_weights"):
        if out.get(name) is not None:
            out[name] = out[name][:n_rows]
    if out.get("env") is not None and not out.get("env_constant"):
        out["env"] = out["env"][:n_rows]
    return out


def whole_rows(arguments, n_rows):
    """The exogenous rows of a loop call's keyword arguments (:attr:`ExoChunk.arguments`) as ``n_rows``
    whole rows (for the in-process backends)."""
    return ExoChunk.from_arguments(arguments).full_rows(0, n_rows)
