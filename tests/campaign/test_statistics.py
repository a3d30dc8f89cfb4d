"""The paired statistics against values computed by hand on small synthetic samples."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.campaign.campaign import Claim
from uvms_dyn.campaign.claims import evaluate_claims, paper_reduction, verdict
from uvms_dyn.campaign.plan import Arm, Pair
from uvms_dyn.campaign.statistics import (
    campaign_statistics,
    compare_paired,
    holm,
    median_interval,
    paired_values,
    rank_correlations,
)


def test_median_difference_win_rate_and_reduced_by_by_hand():
    # d = a − b = [-1, 0, -2, -1, -4]: median -1; A wins 4, ties 1 → (4 + 0.5)/5;
    # medians a 3, b 5 → reduced by 100 (5 − 3)/5 = 40 %.
    result = compare_paired([1.0, 2.0, 3.0, 4.0, 5.0], [2.0, 2.0, 5.0, 5.0, 9.0])
    assert result.n == 5
    assert result.median_difference == -1.0
    assert result.win_rate == pytest.approx(0.9, abs=1e-15)
    assert result.reduced_by == pytest.approx(40.0, abs=1e-12)
    # The zero difference is dropped; the other four are negative: W+ = 0, and of the 2^4
    # equally likely sign patterns one has W+ <= 0, so p = 2 · 1/16.
    assert result.p_value == pytest.approx(0.125, abs=1e-12)
    low, high = result.ci
    assert low <= result.median_difference <= high


@pytest.mark.parametrize(
    ("difference", "p_value"),
    [
        # |d| ranks 1..5; W+ = 5 (only rank 5 positive); subsets of {1..5} summing to <= 5:
        # {}, {1}, {2}, {3}, {4}, {5}, {1,2}, {1,3}, {1,4}, {2,3}: 10 of 32 → p = 2 · 10/32.
        ([-1.0, -2.0, -3.0, -4.0, 5.0], 20 / 32),
        ([-1.0, -2.0, -3.0, -4.0, -5.0], 2 / 32),
        ([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0], 2 / 64),
        ([0.0, 0.0, 0.0], 1.0),  # no difference at all
    ],
)
def test_wilcoxon_p_values_by_enumeration(difference, p_value):
    b = np.full(len(difference), 10.0)
    assert compare_paired(b + np.array(difference), b).p_value == pytest.approx(p_value, abs=1e-12)


def test_holm_by_hand():
    # sorted 0.01·4 = 0.04, 0.03·3 = 0.09, 0.04·2 = 0.08 → 0.09 (monotone), 0.20·1 = 0.20
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.20]), [0.04, 0.09, 0.09, 0.20], atol=1e-15)
    np.testing.assert_array_equal(holm([0.5, 0.6]), [1.0, 1.0])  # 0.5·2 = 1, capped
    np.testing.assert_array_equal(holm([0.02]), [0.02])


def test_a_constant_shift_has_a_point_interval():
    a = np.array([1.0, 4.0, 2.0, 8.0, 5.0])
    result = compare_paired(a, a + 1.5)
    assert result.median_difference == -1.5 and result.ci == (-1.5, -1.5)
    assert result.win_rate == 1.0
    # b = 2a pair by pair: every resample gives reduced by = 50 %
    doubled = compare_paired(a, 2.0 * a)
    assert doubled.reduced_by == pytest.approx(50.0, abs=1e-12)
    np.testing.assert_allclose(doubled.reduced_by_ci, (50.0, 50.0), atol=1e-12)


def test_the_bootstrap_is_paired_and_seeded():
    rng = np.random.default_rng(7)
    a = rng.normal(10.0, 3.0, 40)  # large spread between samples ...
    b = a + 0.5 + rng.normal(0.0, 0.05, 40)  # ... but a tight paired difference
    result = compare_paired(a, b, seed=(1,), resamples=1999)
    low, high = result.ci
    assert low < -0.5 < high and high - low < 0.1  # unpaired, the width would be ~ 3
    assert compare_paired(a, b, seed=(1,), resamples=1999) == result
    assert compare_paired(a, b, seed=(2,), resamples=1999).ci != result.ci


def test_median_interval():
    median, low, high = median_interval(np.arange(1.0, 8.0), resamples=999)
    assert median == 4.0 and low < 4.0 < high
    assert median_interval(np.array([2.0, 2.0, 2.0])) == (2.0, 2.0, 2.0)
    assert np.isnan(median_interval(np.array([3.0]))[1])
    assert all(np.isnan(median_interval(np.array([]))))


def test_zero_median_of_b_leaves_reduced_by_undefined():
    result = compare_paired([1.0, 2.0, 3.0], [0.0, 0.0, 1.0])
    assert np.isnan(result.reduced_by) and all(np.isnan(result.reduced_by_ci))


def test_fewer_than_two_pairs_are_refused():
    with pytest.raises(ValueError, match="n >= 2"):
        compare_paired([1.0], [2.0])


def _row(sample, controller, status="ok", **values):
    return {"scenario": "s", "sweep_point": None, "sample": sample, "controller": controller,
            "status": status, **values}  # fmt: skip


ROWS = [
    _row(0, "A", mate_neck=1.0, sd_neck=5.0),
    _row(0, "B", mate_neck=2.0, sd_neck=5.0),
    _row(1, "A", "diverged"),
    _row(1, "B", mate_neck=2.5, sd_neck=4.0),
    _row(2, "A", mate_neck=1.5, sd_neck=None),
    _row(2, "B", mate_neck=3.0, sd_neck=6.0),
    _row(3, "A", mate_neck=1.2, sd_neck=5.5),
    _row(3, "B", "failed"),
    _row(4, "A", mate_neck=0.5, sd_neck=float("nan")),
    _row(4, "B", mate_neck=1.5, sd_neck=3.0),
]


def test_only_samples_both_arms_ran_ok_are_paired():
    a_rows = [r for r in ROWS if r["controller"] == "A"]
    b_rows = [r for r in ROWS if r["controller"] == "B"]
    a, b = paired_values(a_rows, b_rows, "mate_neck")  # samples 0, 2, 4
    np.testing.assert_array_equal(a, [1.0, 1.5, 0.5])
    np.testing.assert_array_equal(b, [2.0, 3.0, 1.5])
    a, b = paired_values(a_rows, b_rows, "sd_neck")  # sample 0 only: None and NaN drop out
    np.testing.assert_array_equal(a, [5.0])


def test_campaign_statistics_counts_pairs_and_corrects_the_family():
    arms = [Arm("s", "A", None), Arm("s", "B", None)]
    metrics = [("mate_neck", "mate", "neck"), ("sd_neck", "sd", "neck")]
    out = campaign_statistics(ROWS, arms, [Pair(*arms, "controllers")], metrics, 1, resamples=999)
    assert [(a["ok"], a["diverged"], a["failed"]) for a in out["arms"]] == [(4, 1, 0), (4, 0, 1)]
    assert out["arms"][0]["metrics"]["mate_neck"]["n"] == 4
    # sd_neck has one usable pair: not tested; mate_neck: d = [-1, -1.5, -1]
    assert out["tests"] == 1
    (comparison,) = out["comparisons"]
    assert (comparison["a"], comparison["b"], comparison["n"]) == ("A", "B", 3)
    assert comparison["median_difference"] == -1.0
    assert comparison["p_value"] == pytest.approx(2 / 8, abs=1e-12)  # all 3 negative: 2·1/8
    assert comparison["p_holm"] == comparison["p_value"]  # a family of one
    assert comparison["reduced_by"] == pytest.approx(100 * (2.0 - 1.0) / 2.0, abs=1e-12)
    assert out["rule"].startswith("A sample enters the comparison")


def test_rank_correlations_by_hand():
    """x = 1..5, y ranks 2 1 4 3 5: Σd² = 4, ρ = 1 − 6·4/(5·24) = 0.8; a constant metric and an
    arm's diverged run drop out; a reversed metric gives −1."""
    points = {p: {"k": float(p + 1)} for p in range(5)}
    y = [2.0, 1.0, 4.0, 3.0, 5.0]
    rows = [
        {"scenario": "s", "controller": "A", "sweep_point": p, "sample": 0, "status": "ok",
         "mate_neck": y[p], "sd_neck": 7.0, "rmse_neck": -float(p)}
        for p in range(5)
    ] + [
        {"scenario": "s", "controller": "A", "sweep_point": 2, "sample": 1, "status": "diverged"},
        {"scenario": "s", "controller": "B", "sweep_point": None, "sample": 0, "status": "ok",
         "mate_neck": 9.0},
    ]  # fmt: skip
    metrics = [("mate_neck", "mate", "neck"), ("sd_neck", "sd", "neck"),
               ("rmse_neck", "rmse", "neck")]  # fmt: skip
    out = rank_correlations(rows, [("s", "A", None)], points, metrics)
    assert [(c["column"], c["n"]) for c in out] == [("mate_neck", 5), ("rmse_neck", 5)]
    assert out[0]["rho"] == pytest.approx(0.8, abs=1e-12)
    assert out[1]["rho"] == pytest.approx(-1.0, abs=1e-12)
    p_values = [c["p_value"] for c in out]
    np.testing.assert_allclose([c["p_holm"] for c in out], holm(p_values), rtol=1e-15)
    assert out[0]["key"] == "k" and not out[0]["significant"]


def _comparison(low, high, p_holm, **extra):
    middle = None if low is None else 0.5 * (low + high)
    entry = {"scenario": "s", "kind": "controllers", "a": "A", "b": "B", "metric": "mate",
             "joint": "neck", "n": 20, "median_difference": middle, "ci": [low, high],
             "reduced_by": 10.0, "reduced_by_ci": [1.0, 20.0], "p_holm": p_holm}  # fmt: skip
    return {**entry, **extra}


@pytest.mark.parametrize(
    ("comparison", "expected"),
    [
        (_comparison(-2.0, -0.5, 0.001), "holds"),
        (_comparison(0.5, 2.0, 0.001), "reversed"),
        (_comparison(-2.0, 0.5, 0.001), "not shown"),  # the interval reaches 0
        (_comparison(-2.0, -0.5, 0.2), "not shown"),  # not significant after Holm
        (_comparison(None, -0.5, 0.001), "not shown"),  # undefined interval
        (None, "no data"),
    ],
)
def test_claim_verdicts(comparison, expected):
    assert verdict(comparison, 0.05) == expected


def test_claims_are_answered_per_metric_and_joint_with_the_papers_reduction():
    claim = Claim("Table 2", "s", ("overshoot", "steady_state_error"), "A", "B", "table2")
    statistics = {"alpha": 0.05, "comparisons": [
        _comparison(-2.0, -1.0, 0.01, metric="overshoot", joint="neck"),
        _comparison(1.0, 2.0, 0.01, metric="overshoot", joint="wrist"),
        _comparison(-2.0, -1.0, 0.01, metric="overshoot", joint="neck", kind="sweep"),
    ]}  # fmt: skip
    (answer,) = evaluate_claims([claim], statistics, {"s": ("neck", "wrist")})
    assert [(r["metric"], r["joint"], r["verdict"]) for r in answer["results"]] == [
        ("overshoot", "neck", "holds"), ("overshoot", "wrist", "reversed"),
        ("steady_state_error", "neck", "no data"), ("steady_state_error", "wrist", "no data"),
    ]  # fmt: skip
    assert answer["summary"]["overshoot"] == {
        "holds": 1, "reversed": 1, "not shown": 0, "no data": 0,
    }  # fmt: skip
    assert answer["results"][0]["paper_reduced_by"] == 47.06  # Table 2, neck
    assert answer["results"][1]["paper_reduced_by"] == 60.14  # Table 2, wrist
    assert paper_reduction(Claim("T5", "s", ("voltage_sd",), "A", "B", "table5"),
                           "voltage_sd", "elbow") == 7.52  # fmt: skip
    assert paper_reduction(Claim("x", "s", ("mate",), "A", "B"), "mate", "neck") is None
