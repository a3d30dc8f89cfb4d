"""Whether the paper's claims hold on the testbed: a verdict per claim, metric and joint.

A claim (:class:`~uvms_dyn.campaign.schema.Claim`) says controller A (``lower``) has a lower
metric than controller B (``than``) on every controlled joint of a scenario. Its test is the
paired comparison of A and B the campaign makes anyway
(:func:`~uvms_dyn.campaign.statistics.campaign_statistics`: differences A − B, Wilcoxon
signed-rank p-value Holm-corrected across the campaign's family, BCa interval of the median
difference). The verdict of one metric on one joint (:data:`VERDICTS`):

* ``holds``: p_Holm < α and the whole interval of the median difference lies below 0;
* ``reversed``: p_Holm < α and the whole interval lies above 0 (A is higher, with confidence);
* ``not shown``: anything else (no difference shown at this confidence);
* ``no data``: fewer than two samples on which both ran ok.

Beside each verdict stand the numbers: n, the median difference with its interval, our
"reduced by" with its interval, and the paper's "reduced by" where the claim names its table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from uvms_dyn.campaign.schema import PAPER_METRICS, Claim
from uvms_dyn.paper import paper_data

VERDICTS = ("holds", "reversed", "not shown", "no data")
NUMBERS = ("n", "median_difference", "ci", "reduced_by", "reduced_by_ci", "p_holm")
"""The numbers of a comparison that stand beside its verdict."""


def verdict(comparison: Mapping[str, Any] | None, alpha: float) -> str:
    """The verdict of one comparison (a ``statistics["comparisons"]`` entry), or ``no data``."""
    if comparison is None:
        return "no data"
    low, high = comparison["ci"]
    if comparison["p_holm"] < alpha and low is not None and high is not None:
        if high < 0.0:
            return "holds"
        if low > 0.0:
            return "reversed"
    return "not shown"


def paper_reduction(claim: Claim, metric: str, joint: str) -> float | None:
    """The paper's "reduced by" [%] of ``metric`` on ``joint`` in the claim's table, else None."""
    if not claim.paper:
        return None
    data = paper_data()
    if joint not in data["joints"]:
        return None
    column = data["tables"][claim.paper][PAPER_METRICS.get(metric, metric)]
    return float(column["reduced_percent"][data["joints"].index(joint)])


def evaluate_claims(
    claims: Sequence[Claim],
    statistics: Mapping[str, Any],
    joints: Mapping[str, Sequence[str]],
    arms: Mapping[str, str] | None = None,
) -> list[dict[str, Any]]:
    """A verdict and its numbers for every claim, metric and joint, as JSON data.

    Args:
        claims: The campaign's claims.
        statistics: :func:`~uvms_dyn.campaign.statistics.campaign_statistics` output.
        joints: Scenario name → its controlled joints.
        arms: Controller label → the label of the arm that stands for it (a swept
            controller's nominal point, ``NAME@PRESET #0``); default: itself.

    Returns:
        One entry per claim: source, scenario, lower, than, paper and ``results``, one per
        metric and joint with verdict, n, median_difference, ci, reduced_by, reduced_by_ci,
        p_holm and paper_reduced_by; and ``summary``: metric → verdict → count of joints.
    """
    alpha = statistics["alpha"]
    found = {
        (c["scenario"], c["a"], c["b"], c["metric"], c["joint"]): c
        for c in statistics["comparisons"]
        if c["kind"] == "controllers"
    }
    arms = arms or {}
    out = []
    for claim in claims:
        lower, than = arms.get(claim.lower, claim.lower), arms.get(claim.than, claim.than)
        results, summary = [], {}
        for metric in claim.metrics:
            counts = dict.fromkeys(VERDICTS, 0)
            for joint in joints[claim.scenario]:
                comparison = found.get((claim.scenario, lower, than, metric, joint))
                chosen = verdict(comparison, alpha)
                counts[chosen] += 1
                numbers = (
                    {name: comparison[name] for name in NUMBERS}
                    if comparison is not None
                    else {"n": 0}
                )
                results.append({
                    "metric": metric, "joint": joint, "verdict": chosen, **numbers,
                    "paper_reduced_by": paper_reduction(claim, metric, joint),
                })  # fmt: skip
            summary[metric] = counts
        out.append({
            "source": claim.source, "scenario": claim.scenario, "lower": claim.lower,
            "than": claim.than, "paper": claim.paper, "results": results, "summary": summary,
        })  # fmt: skip
    return out
