"""Campaigns: thousands of runs over a design of scenario keys, locally or on Dask.

``load(path)`` validates a campaign file (:mod:`.spec`), ``plan(campaign)`` lists
its runs (:mod:`.design`), ``run(campaign, out, executor=...)`` runs or resumes
it into a folder (:mod:`.execute`, :mod:`.store`) and returns an
``xarray.Dataset`` with a ``run`` dimension; :mod:`.analysis` and
:mod:`.report` answer the robustness, sensitivity and paired-comparison
questions from that dataset.
"""

from . import analysis, execute
from .design import plan
from .execute import CampaignInterrupted, run
from .spec import Campaign, from_dict, load
from .store import load as load_result

__all__ = ["Campaign", "CampaignInterrupted", "analysis", "execute", "from_dict", "load", "load_result", "plan", "run"]
