"""Suite C: batches of scenarios on threads (ThreadPoolExecutor), and the machine's own ceiling:
two bare C rollouts, which hold no GIL, on one and on two threads."""

from __future__ import annotations

import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor

import common
import settings
from contenders import bare_rollout

import auvsim

perf = time.perf_counter


def simulate_all(scs, threads, k=None):
    def one(s):
        ds = auvsim.simulate(s, progress=False, record_every=k)
        return int(ds.attrs["completed"])

    t0 = perf()
    with ThreadPoolExecutor(threads) as ex:
        done = list(ex.map(one, scs))
    dt = perf() - t0
    assert all(done)
    return dt


def run(ctx, rounds):
    S = settings.BATCH
    one, two = S["threads"]

    def bare_pair(threads):
        t0 = perf()
        with ThreadPoolExecutor(threads) as ex:
            list(ex.map(lambda _: bare_rollout(ctx, settings.N_FULL, k=settings.NEVER), range(2)))
        return perf() - t0

    target = common.batch_scenarios(S["target_scenarios"])
    sweep = common.batch_scenarios(max(S["sizes"]), t_final=S["sweep_t_final"])
    C = defaultdict(list)
    tasks = [(f"target threads={t}", lambda t=t: simulate_all(target, t)) for t in (one, two)]
    K = settings.SPARSE_EVERY
    tasks += [(f"target k={K} threads={t}", lambda t=t: simulate_all(target, t, k=K)) for t in (one, two)]
    tasks += [(f"bare pair threads={t}", lambda t=t: bare_pair(t)) for t in (one, two)]
    tasks += [(f"sweep n={n} threads={t}", lambda n=n, t=t: simulate_all(sweep[:n], t))
              for n in S["sizes"] for t in (one, two)]
    common.run_rounds("C batch", tasks, rounds, C)
    return {"raw": dict(C), "target_scenarios": S["target_scenarios"], "sweep_t_final": S["sweep_t_final"]}
