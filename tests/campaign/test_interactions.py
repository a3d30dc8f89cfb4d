"""The interaction of a pair of controllers between two variants, and the claims in variants,
against values computed by hand on small synthetic samples."""

from __future__ import annotations

import numpy as np
import pytest

from uvms_dyn.campaign.campaign import Claim
from uvms_dyn.campaign.claims import change, evaluate_claims, evaluate_interactions
from uvms_dyn.campaign.plan import Arm, Interaction, Pair
from uvms_dyn.campaign.statistics import (
    campaign_statistics,
    compare_interaction,
    holm,
    interaction_values,
)


def test_the_interaction_by_hand():
    # A − B later: [1, 1, 1, 1, 1] − ... ; earlier A − B: [2, 3, 4, 5, 6];
    # d = (a − b) − (c − e) = [-1, -2, -3, -4, -5]: median −3; all five negative, so W+ = 0 and
    # one of the 2^5 sign patterns has W+ <= 0: p = 2 · 1/32.
    a = np.array([3.0, 4.0, 5.0, 6.0, 7.0])
    b = a - 1.0
    c = np.array([10.0, 10.0, 10.0, 10.0, 10.0])
    d = c - np.array([2.0, 3.0, 4.0, 5.0, 6.0])
    result = compare_interaction(a, b, c, d, resamples=999)
    assert (result.n, result.median_difference) == (5, -3.0)
    assert (result.median_variant, result.median_reference) == (1.0, 4.0)
    assert result.p_value == pytest.approx(2 / 32, abs=1e-12)
    low, high = result.ci
    assert low <= -3.0 <= high and high < 0.0


def test_a_constant_interaction_has_a_point_interval_and_none_has_p_one():
    a = np.array([1.0, 4.0, 2.0, 8.0])
    shifted = compare_interaction(a, a - 0.5, a, a, resamples=999)  # +0.5 on every sample
    assert shifted.median_difference == 0.5 and shifted.ci == (0.5, 0.5)
    same = compare_interaction(a, 0.5 * a, a, 0.5 * a, resamples=999)
    assert (same.median_difference, same.p_value, same.ci) == (0.0, 1.0, (0.0, 0.0))
    with pytest.raises(ValueError, match="four arrays of the same shape"):
        compare_interaction(a, a, a, a[:3])


def _row(variant, controller, sample, status="ok", **values):
    return {"scenario": "s", "variant": variant, "sweep_point": None, "sample": sample,
            "controller": controller, "status": status, **values}  # fmt: skip


# Per sample: A − B on the fixed base, and on the vehicle (dp).
FIXED_DIFFERENCE = [1.0, 1.0, 2.0, 2.0, 1.0]
DP_DIFFERENCE = [3.0, 4.0, 4.0, 5.0, 5.0]
ROWS = [
    row
    for i in range(5)
    for row in (
        _row("fixed", "A", i, mate_neck=10.0 + FIXED_DIFFERENCE[i]),
        _row("fixed", "B", i, mate_neck=10.0),
        _row("dp", "A", i, mate_neck=20.0 + DP_DIFFERENCE[i]) if i != 3
        else _row("dp", "A", i, "diverged"),
        _row("dp", "B", i, mate_neck=20.0),
    )
]  # fmt: skip


def test_interaction_values_keep_the_samples_all_four_ran_ok():
    arms = [[r for r in ROWS if (r["variant"], r["controller"]) == key]
            for key in (("dp", "A"), ("dp", "B"), ("fixed", "A"), ("fixed", "B"))]  # fmt: skip
    a, b, c, d = interaction_values(arms, "mate_neck")
    np.testing.assert_array_equal(a - b, [3.0, 4.0, 4.0, 5.0])  # sample 3 diverged on dp
    np.testing.assert_array_equal(c - d, [1.0, 1.0, 2.0, 1.0])


def test_the_interactions_join_the_campaigns_holm_family():
    fixed = (Arm("s", "A", None, "fixed"), Arm("s", "B", None, "fixed"))
    dp = (Arm("s", "A", None, "dp"), Arm("s", "B", None, "dp"))
    pairs = [Pair(*fixed, "controllers"), Pair(*dp, "controllers")]
    interaction = Interaction(Pair(*dp, "controllers"), Pair(*fixed, "controllers"))
    metrics = [("mate_neck", "mate", "neck")]
    out = campaign_statistics(ROWS, [*fixed, *dp], pairs, metrics, 1, 999, [interaction])
    assert out["tests"] == 3
    (entry,) = out["interactions"]
    named = (entry["a"], entry["b"], entry["variant"], entry["reference"])
    assert named == ("A", "B", "dp", "fixed")
    # d = [3-1, 4-1, 4-2, 5-1] = [2, 3, 2, 4]: median 2.5; all positive, n = 4: p = 2/16
    assert (entry["n"], entry["median_difference"]) == (4, 2.5)
    assert (entry["median_variant"], entry["median_reference"]) == (4.0, 1.0)
    assert entry["p_value"] == pytest.approx(2 / 16, abs=1e-12)
    family = [c["p_value"] for c in out["comparisons"]] + [entry["p_value"]]
    np.testing.assert_allclose([*(c["p_holm"] for c in out["comparisons"]), entry["p_holm"]],
                               holm(family), rtol=1e-15)  # fmt: skip
    assert [c["a"] for c in out["comparisons"]] == ["A [fixed]", "A [dp]"]
    assert [a["variant"] for a in out["arms"]] == ["fixed", "fixed", "dp", "dp"]


def _comparison(a, b, low, high, p_holm, kind="controllers", joint="neck", metric="mate"):
    return {"scenario": "s", "kind": kind, "a": a, "b": b, "metric": metric, "joint": joint,
            "n": 8, "median_difference": 0.5 * (low + high), "ci": [low, high],
            "reduced_by": 1.0, "reduced_by_ci": [0.0, 2.0], "p_holm": p_holm}  # fmt: skip


def _interaction(low, high, p_holm, later="dp", earlier="fixed", joint="neck"):
    return {"scenario": "s", "a": "A", "b": "B", "variant": later, "reference": earlier,
            "metric": "mate", "joint": joint, "n": 8, "median_difference": 0.5 * (low + high),
            "ci": [low, high], "median_variant": 0.0, "median_reference": 1.0,
            "p_holm": p_holm}  # fmt: skip


@pytest.mark.parametrize(
    ("entry", "expected"),
    [
        (_interaction(-2.0, -0.5, 0.01), "stronger"),
        (_interaction(0.5, 2.0, 0.01), "weaker"),
        (_interaction(-0.5, 2.0, 0.01), "not shown"),
        (_interaction(0.5, 2.0, 0.3), "not shown"),
        (None, "no data"),
    ],
)
def test_change_verdicts(entry, expected):
    assert change(entry, 0.05) == expected


def test_a_claim_is_answered_in_every_variant_and_its_change_between_them():
    claim = Claim("Table 4", "s", ("mate",), "A", "B", "table4")
    statistics = {"alpha": 0.05, "comparisons": [
        _comparison("A [fixed]", "B [fixed]", -2.0, -1.0, 0.01),
        _comparison("A [dp]", "B [dp]", 0.5, 1.0, 0.01),
    ], "interactions": [_interaction(1.0, 3.0, 0.01)]}  # fmt: skip
    joints = {"s": ("neck",)}
    fixed, dp = evaluate_claims([claim], statistics, joints, variants=["fixed", "dp"])
    assert (fixed["variant"], fixed["results"][0]["verdict"]) == ("fixed", "holds")
    assert (dp["variant"], dp["results"][0]["verdict"]) == ("dp", "reversed")
    assert fixed["results"][0]["paper_reduced_by"] == 36.13  # Table 4, neck
    (moved,) = evaluate_interactions([claim], statistics, joints, variants=["fixed", "dp"])
    assert (moved["variant"], moved["reference"]) == ("dp", "fixed")
    assert moved["results"][0]["verdict"] == "weaker"
    assert moved["summary"]["mate"]["weaker"] == 1


def test_a_claim_of_two_variants_is_answered_per_controller_on_the_vehicle():
    claim = Claim("feedforward", "s", ("vehicle_position_error_rms",), "dp_ff", "dp",
                  kind="variants")  # fmt: skip
    statistics = {"alpha": 0.05, "comparisons": [
        _comparison("A [dp_ff]", "A [dp]", -0.3, -0.1, 0.001, "variants", "vehicle",
                    "vehicle_position_error_rms"),
    ]}  # fmt: skip
    first, second = evaluate_claims(
        [claim], statistics, {"s": ("neck", "wrist")}, variants=["dp", "dp_ff"],
        controllers=["A", "B"],
    )  # fmt: skip
    assert (first["controller"], second["controller"]) == ("A", "B")
    assert [(r["joint"], r["verdict"]) for r in first["results"]] == [("vehicle", "holds")]
    assert second["results"][0]["verdict"] == "no data"
    assert evaluate_interactions([claim], statistics, {"s": ("neck",)}, variants=["dp"]) == []
