"""Whether the paper's claims hold on the testbed: a verdict per claim, metric and joint.

A claim (:class:`~uvms_dyn.campaign.campaign.Claim`) says controller A (``lower``) has a lower
metric than controller B (``than``) on every controlled joint of a scenario (a vehicle
metric: on the vehicle). Its test is the paired comparison of A and B the campaign makes
anyway (:func:`~uvms_dyn.campaign.statistics.campaign_statistics`: differences A − B,
Wilcoxon signed-rank p-value Holm-corrected across the campaign's family, BCa interval of
the median difference). The verdict of one metric on one joint (:data:`VERDICTS`):

* ``holds``: p_Holm < α and the whole interval of the median difference lies below 0;
* ``reversed``: p_Holm < α and the whole interval lies above 0 (A is higher, with confidence);
* ``not shown``: anything else (no difference shown at this confidence);
* ``no data``: fewer than two samples on which both ran ok.

In a campaign with variants a claim of two controllers is answered in every variant, and
its change between two variants (:func:`evaluate_interactions`, :data:`CHANGES`) from the
interaction (A − B in the later variant minus A − B in the earlier):

* ``stronger``: p_Holm < α and the interval lies below 0 (A's lead grows, or its deficit
  shrinks, in the later variant);
* ``weaker``: p_Holm < α and the interval lies above 0;
* ``not shown``, ``no data``: as above.

A claim of two variants (``lower`` the later variant, ``than`` the earlier) compares each
controller with itself across them.

Beside each verdict stand the numbers: n, the median difference with its interval, our
"reduced by" with its interval, and the paper's "reduced by" where the claim names its table.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from uvms_dyn.campaign.campaign import PAPER_METRICS, Claim
from uvms_dyn.campaign.evaluation import VEHICLE, VEHICLE_UNITS
from uvms_dyn.campaign.plan import Arm
from uvms_dyn.paper import paper_data

VERDICTS = ("holds", "reversed", "not shown", "no data")
CHANGES = ("stronger", "weaker", "not shown", "no data")
"""The verdicts of a claim's change between two variants."""
NUMBERS = ("n", "median_difference", "ci", "reduced_by", "reduced_by_ci", "p_holm")
"""The numbers of a comparison that stand beside its verdict."""
CHANGE_NUMBERS = ("n", "median_difference", "ci", "median_variant", "median_reference", "p_holm")
"""The numbers of an interaction that stand beside its verdict."""


def verdict(comparison: Mapping[str, Any] | None, alpha: float) -> str:
    """The verdict of one comparison (a ``statistics["comparisons"]`` entry), or ``no data``."""
    return _sign(comparison, alpha, ("holds", "reversed"))


def change(interaction: Mapping[str, Any] | None, alpha: float) -> str:
    """The verdict (of :data:`CHANGES`) of one ``statistics["interactions"]`` entry."""
    return _sign(interaction, alpha, ("stronger", "weaker"))


def _sign(entry: Mapping[str, Any] | None, alpha: float, names: tuple[str, str]) -> str:
    """names[0] for a significant interval below 0, names[1] above, else not shown / no data."""
    if entry is None:
        return "no data"
    low, high = entry["ci"]
    if entry["p_holm"] < alpha and low is not None and high is not None:
        if high < 0.0:
            return names[0]
        if low > 0.0:
            return names[1]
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


def _parts(metric: str, joints: Sequence[str]) -> Sequence[str]:
    """What a metric is taken on: the scenario's joints, or the vehicle."""
    return (VEHICLE,) if metric in VEHICLE_UNITS else joints


def _answer(
    claim: Claim,
    found: Mapping[tuple[Any, ...], Mapping[str, Any]],
    prefix: tuple[Any, ...],
    joints: Sequence[str],
    judge: Any,
    names: Sequence[str],
    numbers: Sequence[str],
    paper: bool,
) -> tuple[list[dict[str, Any]], dict[str, dict[str, int]]]:
    """(results, summary) of one claim: ``found[(*prefix, metric, joint)]`` of each judged."""
    results, summary = [], {}
    for metric in claim.metrics:
        counts = dict.fromkeys(names, 0)
        for joint in _parts(metric, joints):
            entry = found.get((*prefix, metric, joint))
            chosen = judge(entry)
            counts[chosen] += 1
            shown = {name: entry[name] for name in numbers} if entry is not None else {"n": 0}
            extra = {"paper_reduced_by": paper_reduction(claim, metric, joint)} if paper else {}
            results.append({"metric": metric, "joint": joint, "verdict": chosen, **shown, **extra})
        summary[metric] = counts
    return results, summary


def evaluate_claims(
    claims: Sequence[Claim],
    statistics: Mapping[str, Any],
    joints: Mapping[str, Sequence[str]],
    points: Mapping[str, int] | None = None,
    variants: Sequence[str] = (),
    controllers: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """A verdict and its numbers for every claim (in every variant), metric and joint, as JSON.

    Args:
        claims: The campaign's claims.
        statistics: :func:`~uvms_dyn.campaign.statistics.campaign_statistics` output.
        joints: Scenario name → its controlled joints.
        points: Controller label → the sweep point that stands for it (a swept controller's
            nominal point, 0); default: unswept.
        variants: The campaign's variants (empty: none).
        controllers: The campaign's controller labels (the arms of a claim of two variants).

    Returns:
        One entry per claim of two controllers and variant (``variant`` None without
        variants), and per claim of two variants and controller (``controller``): source,
        scenario, lower, than, paper, kind, variant, controller, ``results`` (one per
        metric and joint, with verdict, n, median_difference, ci, reduced_by,
        reduced_by_ci, p_holm and paper_reduced_by) and ``summary``: metric → verdict →
        count of joints.
    """
    alpha = statistics["alpha"]
    found = {
        (c["scenario"], c["a"], c["b"], c["metric"], c["joint"]): c
        for c in statistics["comparisons"]
        if c["kind"] in ("controllers", "variants")
    }
    points = points or {}
    out = []
    for claim in claims:
        cases: list[tuple[str | None, str, str, str | None, str | None, str | None]]
        if claim.kind == "variants":
            cases = [(c, c, c, claim.lower, claim.than, None) for c in controllers]
        else:
            cases = [
                (None, claim.lower, claim.than, v, v, v) for v in (tuple(variants) or (None,))
            ]
        for controller, first, second, first_variant, second_variant, variant in cases:
            a = Arm(claim.scenario, first, points.get(first), first_variant).label
            b = Arm(claim.scenario, second, points.get(second), second_variant).label
            results, summary = _answer(
                claim, found, (claim.scenario, a, b), joints[claim.scenario],
                lambda c: verdict(c, alpha), VERDICTS, NUMBERS, True,
            )  # fmt: skip
            out.append({
                "source": claim.source, "scenario": claim.scenario, "lower": claim.lower,
                "than": claim.than, "paper": claim.paper, "kind": claim.kind,
                "variant": variant, "controller": controller, "results": results,
                "summary": summary,
            })  # fmt: skip
    return out


def evaluate_interactions(
    claims: Sequence[Claim],
    statistics: Mapping[str, Any],
    joints: Mapping[str, Sequence[str]],
    points: Mapping[str, int] | None = None,
    variants: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """How every claim of two controllers changes between every two variants, as JSON data.

    Args:
        claims: The campaign's claims (those of two variants are skipped).
        statistics: :func:`~uvms_dyn.campaign.statistics.campaign_statistics` output.
        joints: Scenario name → its controlled joints.
        points: As :func:`evaluate_claims`'s.
        variants: The campaign's variants, in file order.

    Returns:
        One entry per claim and pair of variants (``reference`` the earlier, ``variant`` the
        later): source, scenario, lower, than, variant, reference, ``results`` (one per
        metric and joint with verdict of :data:`CHANGES`, n, median_difference, ci,
        median_variant, median_reference, p_holm) and ``summary``.
    """
    alpha = statistics["alpha"]
    found = {
        (c["scenario"], c["a"], c["b"], c["variant"], c["reference"], c["metric"], c["joint"]): c
        for c in statistics.get("interactions", [])
    }
    points = points or {}
    out = []
    for claim in claims:
        if claim.kind != "controllers":
            continue
        a = Arm(claim.scenario, claim.lower, points.get(claim.lower)).label
        b = Arm(claim.scenario, claim.than, points.get(claim.than)).label
        for index, later in enumerate(variants):
            for earlier in variants[:index]:
                results, summary = _answer(
                    claim, found, (claim.scenario, a, b, later, earlier),
                    joints[claim.scenario], lambda c: change(c, alpha), CHANGES, CHANGE_NUMBERS,
                    False,
                )  # fmt: skip
                out.append({
                    "source": claim.source, "scenario": claim.scenario, "lower": claim.lower,
                    "than": claim.than, "variant": later, "reference": earlier,
                    "results": results, "summary": summary,
                })  # fmt: skip
    return out
