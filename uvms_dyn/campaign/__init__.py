"""Campaigns: Monte Carlo studies and parameter sweeps on Dask, with paired statistics.

One module per concept: :mod:`~uvms_dyn.campaign.campaign` (the campaign as data),
:mod:`~uvms_dyn.campaign.schema` (the campaign file, read and checked),
:mod:`~uvms_dyn.campaign.draws` (everything random), :mod:`~uvms_dyn.campaign.plan`
(the runs as keyed tasks, arms and pairs), :mod:`~uvms_dyn.campaign.adapter` (the one
door to the experiment wing), :mod:`~uvms_dyn.campaign.evaluation` (one run → one
row), :mod:`~uvms_dyn.campaign.engine` (any picklable evaluation on Dask),
:mod:`~uvms_dyn.campaign.store` (resumable rows and tables),
:mod:`~uvms_dyn.campaign.statistics` (paired tests),
:mod:`~uvms_dyn.campaign.report` (``statistics.json``, ``report.md``) and
:mod:`~uvms_dyn.campaign.figures`; :func:`run_campaign` joins them.
"""

from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.run import CampaignResult, run_campaign
from uvms_dyn.campaign.schema import load_campaign

__all__ = ["Campaign", "CampaignResult", "load_campaign", "run_campaign"]
