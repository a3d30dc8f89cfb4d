"""``run_campaign``: a campaign file in, a folder of results, statistics and report out.

The order guarantees that a bad campaign writes nothing: the file and every key are
validated, the cluster is started or reached, and only then is the output folder
created. The folder (``DIR``)::

    manifest.json  rows/  results.parquet  results.csv  statistics.json  report.md
    figures/       records/ (with keep_records: one run directory per run)

Ctrl-C stops the runs, rebuilds the tables from the rows finished so far and raises
:class:`~uvms_dyn.errors.CampaignInterrupted`; ``resume=True`` then runs only what
is missing (and what failed), and the completed table is the one an uninterrupted
campaign gives, wall times aside.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

from uvms_dyn.campaign import adapter, plan, report
from uvms_dyn.campaign import figures as campaign_figures
from uvms_dyn.campaign.campaign import Campaign
from uvms_dyn.campaign.claims import evaluate_claims, evaluate_interactions
from uvms_dyn.campaign.engine import Tally, dask_client, run_tasks
from uvms_dyn.campaign.evaluation import evaluate_run
from uvms_dyn.campaign.schema import load_campaign
from uvms_dyn.campaign.statistics import RESAMPLES, campaign_statistics, rank_correlations
from uvms_dyn.campaign.store import ResultStore
from uvms_dyn.errors import CampaignInterrupted


class CampaignResult(NamedTuple):
    """Where a finished campaign's outputs are.

    Attributes:
        directory: The campaign folder.
        tally: Rows by status (and how many were stored before this call).
        table: ``results.parquet`` (``results.csv`` beside it).
        statistics: ``statistics.json``.
        report: ``report.md``.
    """

    directory: Path
    tally: Tally
    table: Path
    statistics: Path
    report: Path


def run_campaign(
    file: str | Path,
    out: str | Path,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    keep_records: bool = False,
    arm: str | Path | None = None,
    allow_large: bool = False,
    vehicle: str | Path | None = None,
    *,
    retries: int = 1,
    progress: bool | None = None,
    resamples: int = RESAMPLES,
) -> CampaignResult:
    """Run every (scenario, sample, controller[, sweep point]) of a campaign, then analyse it.

    Args:
        file: Campaign TOML file, or a shipped campaign's name.
        out: The campaign folder (must not exist unless ``resume``).
        jobs: Worker processes of the local cluster (default: one per CPU core).
        scheduler: Address of a running Dask scheduler instead of a local cluster.
        resume: Continue the campaign stored in ``out``.
        keep_records: Also write each run's record under ``out/records/<task key>``.
        arm: A shipped arm's name or a URDF replacing every scenario's arm.
        allow_large: Lift the resource limits every run is checked against first.
        vehicle: A shipped vehicle's name or a vehicle file every scenario's arm rides.
        retries: Extra attempts of a run that raised.
        progress: Progress bar on stderr (default: when stderr is a terminal).
        resamples: Bootstrap resamples of every interval.

    Raises:
        CampaignError: a bad campaign file, an unusable ``out``, or an unreachable scheduler
            (nothing is written then).
        CampaignInterrupted: Ctrl-C; the finished runs are stored and tabled.
    """
    campaign = load_campaign(file, arm, allow_large, vehicle)
    tasks = plan.tasks(campaign, keep_records)
    directory = Path(out)
    with dask_client(jobs, scheduler) as client:
        store = ResultStore.open(directory, plan.manifest(campaign), resume)
        keep = _keeper(directory) if keep_records else None
        try:
            tally = run_tasks(
                client, tasks, evaluate_run, store, retries=retries, progress=progress,
                keep=keep, description=campaign.name,
            )  # fmt: skip
        except KeyboardInterrupt:
            rows = _consolidate(campaign, [t.key for t in tasks], store)
            raise CampaignInterrupted(
                f"{campaign.name}: interrupted with {len(rows)} of {len(tasks)} runs stored "
                f"in {directory}; continue with --resume"
            ) from None
    rows = _consolidate(campaign, [t.key for t in tasks], store)
    table = directory / "results.parquet"
    return CampaignResult(directory, tally, table, *_analyse(campaign, rows, directory, resamples))


def _keeper(directory: Path) -> Any:
    def keep(key: str, record: Any) -> None:
        adapter.write_record(record, directory / "records" / key)

    return keep


def _consolidate(campaign: Campaign, keys: list[str], store: ResultStore) -> list[dict[str, Any]]:
    """Rebuild ``results.parquet`` and ``results.csv`` from the stored rows; return the rows."""
    rows = store.rows(keys)
    store.write_table(rows, plan.columns(campaign, rows))
    return rows


def _analyse(
    campaign: Campaign, rows: list[dict[str, Any]], directory: Path, resamples: int
) -> tuple[Path, Path]:
    """Write ``statistics.json``, the figures and ``report.md``; return the two files' paths.

    The statistics hold the LHS rank correlations and the claims' verdicts when there are any.
    """
    metrics = plan.metric_columns(campaign, plan.columns(campaign, rows))
    pairs = plan.pairs(campaign)
    statistics = campaign_statistics(
        rows, plan.arms(campaign), pairs, metrics, campaign.seed, resamples,
        plan.interactions(campaign),
    )  # fmt: skip
    points = plan.sweep_points(campaign)
    sweep = campaign.sweep
    if sweep is not None and sweep.lhs:
        designs = sweep.designs()
        lhs = {p: points[p] for p, design in enumerate(designs) if design == "lhs"}
        groups = [
            (scenario, controller.label, variant)
            for scenario in campaign.scenario_names
            for variant in campaign.variant_names
            for controller in campaign.controllers
            if sweep.affects(controller.name)
        ]
        statistics["correlations"] = rank_correlations(rows, groups, lhs, metrics)
    if campaign.claims:
        joints = dict(zip(campaign.scenario_names, campaign.scenario_joints, strict=True))
        nominal = sweep is not None and sweep.designs()[0] == "nominal"
        stand_ins = {
            c.label: 0 for c in campaign.controllers
            if nominal and sweep.affects(c.name)  # type: ignore[union-attr]
        }  # fmt: skip
        variants = [v.name for v in campaign.variants]
        labels = [c.label for c in campaign.controllers]
        statistics["claims"] = evaluate_claims(
            campaign.claims, statistics, joints, stand_ins, variants, labels
        )
        if variants:
            statistics["claim_interactions"] = evaluate_interactions(
                campaign.claims, statistics, joints, stand_ins, variants
            )
    statistics_path = report.write_statistics(directory, statistics)
    figures = campaign_figures.write_figures(
        directory, campaign, rows, pairs, metrics, statistics, points
    )
    report_path = report.write_report(directory, campaign, statistics, points, figures)
    return statistics_path, report_path
