"""Campaigns: thousands of runs over a design of scenario keys, locally or on Dask.

``load(path)`` validates a campaign file (:mod:`.spec`), ``plan(campaign)`` lists
its runs (:mod:`.design`), ``run(campaign, out, executor=...)`` runs or resumes
it into a folder (:mod:`.execute`, :mod:`.store`) and returns an
``xarray.Dataset`` with a ``run`` dimension; :mod:`.analysis` and
:mod:`.report` answer the robustness, sensitivity and paired-comparison
questions from that dataset.  The names are imported when first used
(:mod:`auvsim.lazy`).
"""

from ..lazy import exports

_LAZY = {
    "analysis": ".analysis",
    "execute": ".execute",
    "plan": ".design",
    "CampaignInterrupted": ".execute",
    "run": ".execute",
    "run_files": ".execute",
    "Campaign": ".spec",
    "from_dict": ".spec",
    "load": ".spec",
    "load_result": ".store:load",
}

__all__ = ["Campaign", "CampaignInterrupted", "analysis", "execute", "from_dict", "load", "load_result", "plan", "run",
           "run_files"]

__getattr__, __dir__ = exports(__name__, _LAZY)
