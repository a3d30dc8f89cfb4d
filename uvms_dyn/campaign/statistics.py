"""Paired statistics of a campaign: per pair of arms, per metric and joint, A against B.

For the paired values a_i, b_i of one metric (one per sample i, lower is better for
every paper metric), with d_i = a_i − b_i:

* the median paired difference median(d) and its 95 % BCa bootstrap interval,
  resampling samples (pairs stay together: ``scipy.stats.bootstrap(paired=True)``);
* the two-sided Wilcoxon signed-rank p-value of d (``scipy.stats.wilcoxon``; 1 when
  every d_i is 0), Holm-corrected across the campaign's family: every pair × metric ×
  joint test with at least :data:`MIN_PAIRS` pairs;
* the win rate of A, the fraction of samples with a_i < b_i (ties count one half);
* the paper's "reduced by", 100·(median(b) − median(a))/median(b), with its paired
  BCa interval (undefined when median(b) is 0).

When every resample gives the same value (every d_i equal, say) the interval is that
value; where BCa is otherwise undefined it is NaN. Every resampling is seeded, so the statistics of
a table are reproducible.

With scenario variants, the *interaction* of a pair of controllers between an earlier
variant r and a later one v (:class:`~uvms_dyn.campaign.plan.Interaction`) is, per sample,
d_i = (a_i^v − b_i^v) − (a_i^r − b_i^r): how much the variant changes A − B. Its median has
the same BCa interval (resampling samples) and its Wilcoxon signed-rank p-value (one
sample, two-sided; 1 when every d_i is 0) joins the campaign's Holm family. A sample enters
only if all four runs ran ``ok`` with a finite metric.

For the Latin-hypercube points of a sweep, :func:`rank_correlations` gives Spearman's rank
correlation of every metric with every swept value (its own Holm family).

The rule for runs that did not finish (:data:`RULE`): a sample enters a comparison only
if both arms ran ``ok`` on it and the metric is finite in both; the diverged and
failed runs of every arm are counted, and every comparison states how many samples it
used. A method that diverges more often is therefore not flattered silently: its
divergence count stands beside its metrics.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
from scipy import stats

from uvms_dyn.campaign.engine import STATUSES
from uvms_dyn.campaign.plan import Arm, Interaction, Pair

CONFIDENCE = 0.95
ALPHA = 0.05
MIN_PAIRS = 2
RESAMPLES = 9999
RULE = (
    "A sample enters the comparison of arms A and B only if both ran ok on it and the "
    "metric is finite in both (an interaction: all four arms); diverged and failed runs are "
    "counted per arm, and each comparison reports the number of samples n it used."
)


class PairedComparison(NamedTuple):
    """A against B on one metric, paired by sample (differences are A − B).

    Attributes:
        n: Number of pairs.
        median_difference: median(a − b), in the metric's unit.
        ci: 95 % BCa interval (low, high) of the median difference.
        p_value: Two-sided Wilcoxon signed-rank p-value (uncorrected).
        win_rate: Fraction of pairs with a < b, ties counted one half.
        reduced_by: 100·(median(b) − median(a))/median(b) [%].
        reduced_by_ci: 95 % BCa interval (low, high) of ``reduced_by`` [%].
    """

    n: int
    median_difference: float
    ci: tuple[float, float]
    p_value: float
    win_rate: float
    reduced_by: float
    reduced_by_ci: tuple[float, float]


def _usable(rows: Sequence[Mapping[str, Any]], column: str) -> dict[int, float]:
    """Sample → value of ``column`` in the rows that ran ok with a finite value."""
    out = {}
    for row in rows:
        value = row.get(column)
        if row.get("status") == "ok" and value is not None and np.isfinite(value):
            out[int(row["sample"])] = float(value)
    return out


def paired_values(
    rows_a: Sequence[Mapping[str, Any]], rows_b: Sequence[Mapping[str, Any]], column: str
) -> tuple[np.ndarray, np.ndarray]:
    """The values of ``column`` of the samples both arms ran ok with a finite value.

    Args:
        rows_a: Table rows of arm A (each with ``sample``, ``status`` and ``column``).
        rows_b: Table rows of arm B.
        column: The metric column.

    Returns:
        (a, b), each shape (n,), in increasing sample order.
    """
    a, b = _usable(rows_a, column), _usable(rows_b, column)
    samples = sorted(set(a) & set(b))
    return np.array([a[i] for i in samples]), np.array([b[i] for i in samples])


def _interval(
    data: tuple[np.ndarray, ...], statistic: Any, seed: Sequence[int], resamples: int
) -> tuple[float, float]:
    """BCa interval of ``statistic`` over resampled samples (paired).

    A bootstrap distribution of one value gives that value; NaN where BCa is undefined.
    """
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        result = stats.bootstrap(
            data, statistic, n_resamples=resamples, paired=True, vectorized=True,
            confidence_level=CONFIDENCE, method="BCa", rng=np.random.default_rng(list(seed)),
        )  # fmt: skip
    distribution = result.bootstrap_distribution
    if np.all(distribution == distribution[0]):
        return float(distribution[0]), float(distribution[0])
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def _median_difference(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.median(a - b, axis=axis)


def _reduced_by(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
    comparison = np.median(b, axis=axis)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 100.0 * (comparison - np.median(a, axis=axis)) / comparison


def compare_paired(
    a: np.ndarray, b: np.ndarray, seed: Sequence[int] = (0,), resamples: int = RESAMPLES
) -> PairedComparison:
    """Compare paired samples ``a`` and ``b`` (shape (n,) each, n >= :data:`MIN_PAIRS`).

    Args:
        a: Arm A's values, shape (n,).
        b: Arm B's values of the same samples, shape (n,).
        seed: Entropy of the bootstrap's Generator.
        resamples: Bootstrap resamples.

    Raises:
        ValueError: fewer than MIN_PAIRS pairs, or shapes that differ.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1 or a.size < MIN_PAIRS:
        raise ValueError(
            f"expected two arrays of the same shape (n >= {MIN_PAIRS},), got {a.shape}, {b.shape}"
        )
    difference = a - b
    median = float(np.median(difference))
    ci = _interval((a, b), _median_difference, (*seed, 0), resamples)
    p_value = 1.0 if not np.any(difference) else float(stats.wilcoxon(a, b).pvalue)
    win_rate = float(np.mean(a < b) + 0.5 * np.mean(a == b))
    reduced, reduced_ci = float(_reduced_by(a, b)), (np.nan, np.nan)
    if np.isfinite(reduced):
        reduced_ci = _interval((a, b), _reduced_by, (*seed, 1), resamples)
    else:
        reduced = np.nan
    return PairedComparison(a.size, median, ci, p_value, win_rate, reduced, reduced_ci)


class InteractionComparison(NamedTuple):
    """What a later variant changes in A − B, paired by sample.

    Attributes:
        n: Number of samples (all four runs usable).
        median_difference: median((a − b) − (c − d)), in the metric's unit.
        ci: 95 % BCa interval (low, high) of the median.
        p_value: Two-sided Wilcoxon signed-rank p-value of the differences (uncorrected).
        median_variant: median(a − b), A − B in the later variant.
        median_reference: median(c − d), A − B in the earlier variant.
    """

    n: int
    median_difference: float
    ci: tuple[float, float]
    p_value: float
    median_variant: float
    median_reference: float


def interaction_values(
    rows: Sequence[Sequence[Mapping[str, Any]]], column: str
) -> tuple[np.ndarray, ...]:
    """The values of ``column`` of the samples all four arms ran ok with a finite value.

    Args:
        rows: The table rows of A and B in the later variant, then of A and B in the earlier.
        column: The metric column.

    Returns:
        (a, b, c, d), each shape (n,), in increasing sample order.
    """
    usable = [_usable(arm, column) for arm in rows]
    samples = sorted(set.intersection(*(set(u) for u in usable)))
    return tuple(np.array([u[i] for i in samples]) for u in usable)


def compare_interaction(
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    d: np.ndarray,
    seed: Sequence[int] = (0,),
    resamples: int = RESAMPLES,
) -> InteractionComparison:
    """The interaction (a − b) − (c − d) of paired samples (each shape (n,), n >= MIN_PAIRS).

    Args:
        a: A in the later variant, shape (n,).
        b: B in the later variant, shape (n,).
        c: A in the earlier variant, shape (n,).
        d: B in the earlier variant, shape (n,).
        seed: Entropy of the bootstrap's Generator.
        resamples: Bootstrap resamples.

    Raises:
        ValueError: fewer than MIN_PAIRS samples, or shapes that differ.
    """
    arrays = [np.asarray(x, dtype=float) for x in (a, b, c, d)]
    if len({x.shape for x in arrays}) != 1 or arrays[0].ndim != 1 or arrays[0].size < MIN_PAIRS:
        shapes = [x.shape for x in arrays]
        raise ValueError(
            f"expected four arrays of the same shape (n >= {MIN_PAIRS},), got {shapes}"
        )
    later, earlier = arrays[0] - arrays[1], arrays[2] - arrays[3]
    difference = later - earlier
    ci = _interval((difference,), np.median, seed, resamples)
    p_value = 1.0 if not np.any(difference) else float(stats.wilcoxon(difference).pvalue)
    return InteractionComparison(
        difference.size, float(np.median(difference)), ci, p_value,
        float(np.median(later)), float(np.median(earlier)),
    )  # fmt: skip


def median_interval(
    values: np.ndarray, seed: Sequence[int] = (0,), resamples: int = RESAMPLES
) -> tuple[float, float, float]:
    """(median, low, high) of ``values`` (shape (n,)): the BCa interval of the median.

    NaN for no values; the interval is NaN for one value or a degenerate bootstrap.
    """
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return np.nan, np.nan, np.nan
    median = float(np.median(values))
    if values.size == 1:
        return median, np.nan, np.nan
    low, high = _interval((values,), np.median, seed, resamples)
    return median, low, high


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjustment of a family of p-values (shape (m,)), each capped at 1.

    The i-th smallest p becomes max over j <= i of (m − j + 1)·p_(j) (j counted from 1).
    """
    p = np.asarray(p_values, dtype=float)
    order = np.argsort(p, kind="stable")
    scaled = (p.size - np.arange(p.size)) * p[order]
    adjusted = np.empty_like(p)
    adjusted[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return adjusted


def _interval_json(interval: tuple[float, float]) -> list[float | None]:
    return [_finite(interval[0]), _finite(interval[1])]


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _arm_summary(
    arm: Arm,
    rows: Sequence[Mapping[str, Any]],
    metrics: Sequence[tuple[str, str, str]],
    seed: tuple[int, ...],
    resamples: int,
) -> dict[str, Any]:
    """An arm's run counts by status, and each metric's median and interval over its ok runs."""
    counts = {status: sum(row.get("status") == status for row in rows) for status in STATUSES}
    summaries = {}
    for index, (column, _, _) in enumerate(metrics):
        values = np.array(list(_usable(rows, column).values()))
        if values.size:
            median, low, high = median_interval(values, (*seed, index), resamples)
            summaries[column] = {
                "n": values.size,
                "median": median,
                "ci": _interval_json((low, high)),
            }
    return {
        "scenario": arm.scenario, "variant": arm.variant, "controller": arm.controller,
        "point": arm.point, "label": arm.label, "runs": len(rows), **counts,
        "metrics": summaries,
    }  # fmt: skip


def campaign_statistics(
    rows: Sequence[Mapping[str, Any]],
    arms: Sequence[Arm],
    pairs: Sequence[Pair],
    metrics: Sequence[tuple[str, str, str]],
    seed: int,
    resamples: int = RESAMPLES,
    interactions: Sequence[Interaction] = (),
) -> dict[str, Any]:
    """Every arm's counts and medians, every pair's comparison and every interaction, as JSON.

    The comparisons and the interactions are one Holm family.

    Args:
        rows: The campaign's table rows.
        arms: The arms (each row belongs to at most one).
        pairs: The compared pairs of arms.
        metrics: (column, metric, joint) of every metric column, table order.
        seed: The campaign seed (every bootstrap is seeded from it and the test's index).
        resamples: Bootstrap resamples per interval.
        interactions: The interactions of a campaign with variants.

    Returns:
        ``{"rule", "confidence", "alpha", "resamples", "tests", "arms": [...],
        "comparisons": [...], "interactions": [...]}``; each comparison has scenario, kind,
        a, b, metric, joint, column, n, median_difference, ci, p_value, p_holm, significant,
        win_rate, reduced_by, reduced_by_ci; each interaction scenario, a, b (labels without
        the variant), variant, reference, metric, joint, column, n, median_difference, ci,
        median_variant, median_reference, p_value, p_holm, significant. NaN is written as None.
    """
    by_arm = {arm: [row for row in rows if arm.holds(row)] for arm in arms}
    arm_out = [
        _arm_summary(arm, by_arm[arm], metrics, (seed, 1, index), resamples)
        for index, arm in enumerate(arms)
    ]
    comparisons: list[dict[str, Any]] = []
    for pair in pairs:
        for column, metric, joint in metrics:
            a, b = paired_values(by_arm[pair.a], by_arm[pair.b], column)
            if a.size < MIN_PAIRS:
                continue
            result = compare_paired(a, b, (seed, 2, len(comparisons)), resamples)
            comparisons.append({
                "scenario": pair.a.scenario, "kind": pair.kind, "a": pair.a.label,
                "b": pair.b.label, "metric": metric, "joint": joint, "column": column,
                "n": result.n, "median_difference": result.median_difference,
                "ci": _interval_json(result.ci), "p_value": result.p_value,
                "win_rate": result.win_rate, "reduced_by": _finite(result.reduced_by),
                "reduced_by_ci": _interval_json(result.reduced_by_ci),
            })  # fmt: skip
    changes: list[dict[str, Any]] = []
    for interaction in interactions:
        pair, reference = interaction
        four = [by_arm[arm] for arm in (pair.a, pair.b, reference.a, reference.b)]
        for column, metric, joint in metrics:
            values = interaction_values(four, column)
            if values[0].size < MIN_PAIRS:
                continue
            a, b, c, d = values
            moved = compare_interaction(a, b, c, d, (seed, 3, len(changes)), resamples)
            changes.append({
                "scenario": pair.a.scenario, "a": pair.a.plain, "b": pair.b.plain,
                "variant": pair.a.variant, "reference": reference.a.variant, "metric": metric,
                "joint": joint, "column": column, "n": moved.n,
                "median_difference": moved.median_difference, "ci": _interval_json(moved.ci),
                "median_variant": moved.median_variant,
                "median_reference": moved.median_reference, "p_value": moved.p_value,
            })  # fmt: skip
    family = [*comparisons, *changes]
    adjusted = holm([c["p_value"] for c in family]) if family else np.array([])
    for entry, p_holm in zip(family, adjusted, strict=True):
        entry["p_holm"] = float(p_holm)
        entry["significant"] = bool(p_holm < ALPHA)
    return {
        "rule": RULE,
        "confidence": CONFIDENCE,
        "alpha": ALPHA,
        "resamples": resamples,
        "tests": len(family),
        "arms": arm_out,
        "comparisons": comparisons,
        "interactions": changes,
    }


def rank_correlations(
    rows: Sequence[Mapping[str, Any]],
    groups: Sequence[tuple[str, str, str | None]],
    points: Mapping[int, Mapping[str, float]],
    metrics: Sequence[tuple[str, str, str]],
) -> list[dict[str, Any]]:
    """Spearman's rank correlation of every metric with every swept value over the LHS runs.

    The runs of one (scenario, controller, variant) group at the Latin-hypercube points, every
    sample that ran ok with a finite metric, give pairs (swept value, metric); ρ_s and its
    two-sided p-value are ``scipy.stats.spearmanr``'s, Holm-corrected across this family
    (every group × key × metric × joint with at least three runs and neither side constant).

    Args:
        rows: The campaign's table rows.
        groups: (scenario, controller label, variant or None) of every swept controller.
        points: Latin-hypercube point index → its values (key → value).
        metrics: (column, metric, joint) of every metric column.

    Returns:
        One entry per test: scenario, controller, variant, key, metric, joint, column, n, rho,
        p_value, p_holm, significant.
    """
    keys = list(dict.fromkeys(key for values in points.values() for key in values))
    out: list[dict[str, Any]] = []
    for scenario, controller, variant in groups:
        runs = [
            row
            for row in rows
            if row.get("scenario") == scenario
            and row.get("controller") == controller
            and row.get("variant") == variant
            and row.get("sweep_point") in points
            and row.get("status") == "ok"
        ]
        for key in keys:
            for column, metric, joint in metrics:
                pairs = [
                    (float(points[row["sweep_point"]][key]), float(row[column]))
                    for row in runs
                    if row.get(column) is not None and np.isfinite(row[column])
                ]
                if len(pairs) < 3:
                    continue
                x, y = np.array(pairs).T
                if np.all(x == x[0]) or np.all(y == y[0]):
                    continue
                result = stats.spearmanr(x, y)
                out.append({
                    "scenario": scenario, "controller": controller, "variant": variant, "key": key,
                    "metric": metric, "joint": joint, "column": column, "n": len(pairs),
                    "rho": float(result.statistic), "p_value": float(result.pvalue),
                })  # fmt: skip
    adjusted = holm([c["p_value"] for c in out]) if out else np.array([])
    for entry, p_holm in zip(out, adjusted, strict=True):
        entry["p_holm"] = float(p_holm)
        entry["significant"] = bool(p_holm < ALPHA)
    return out
