"""The campaign's difference figure: each pair's paired differences with its interval, per joint,
on synthetic rows whose statistics are computed as a campaign computes them."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

from tests.support.figures import overlapping_texts
from uvms_dyn.campaign.figures import difference_figure
from uvms_dyn.campaign.plan import Arm, Pair
from uvms_dyn.campaign.statistics import campaign_statistics

matplotlib.use("Agg")
import matplotlib.pyplot as plt

CONTROLLERS = ("asmc_pid_fat@sim", "fat_zirkohi@sim", "pid")
VARIANTS = ("quick_valve", "slow_valve")
JOINTS = ("neck", "shoulder", "elbow", "wrist")
COLUMNS = [(f"mate_{joint}", joint) for joint in JOINTS]


def _rows(samples=8):
    """Seeded MATE per joint of every controller, variant and sample; one run diverged."""
    rng = np.random.default_rng(7)
    rows = []
    for variant in VARIANTS:
        for sample in range(samples):
            for k, controller in enumerate(CONTROLLERS):
                values = {c: 0.1 * (k + 1) + 0.02 * rng.standard_normal() for c, _ in COLUMNS}
                status = "diverged" if (variant, sample, k) == ("slow_valve", 3, 2) else "ok"
                rows.append({"scenario": "s", "variant": variant, "sweep_point": None,
                             "sample": sample, "controller": controller, "status": status,
                             **values})  # fmt: skip
    return rows


def _pairs():
    arms = {(c, v): Arm("s", c, None, v) for c in CONTROLLERS for v in VARIANTS}
    pairs = [
        Pair(arms[a, v], arms[b, v], "controllers")
        for v in VARIANTS
        for i, a in enumerate(CONTROLLERS)
        for b in CONTROLLERS[i + 1 :]
    ]
    pairs += [Pair(arms[c, "slow_valve"], arms[c, "quick_valve"], "variants") for c in CONTROLLERS]
    return list(arms.values()), pairs


@pytest.mark.parametrize("joints", [4, 1])
def test_each_pair_gets_a_row_with_its_samples_median_and_interval_on_every_joint(joints):
    rows = _rows()
    arms, pairs = _pairs()
    columns = COLUMNS[:joints]
    metrics = [(column, "mate", joint) for column, joint in columns]
    statistics = campaign_statistics(rows, arms, pairs, metrics, 1, resamples=999)
    figure = difference_figure(plt, rows, pairs, columns, "mate", statistics)
    assert [axis.get_title() for axis in figure.axes] == list(JOINTS[:joints])
    labels = [text.get_text() for text in figure.axes[0].get_yticklabels()]
    assert labels[0] == "asmc_pid_fat@sim − fat_zirkohi@sim [quick_valve]"
    assert labels[-1] == "pid: slow_valve − quick_valve"
    assert len(labels) == len(pairs) == 9
    assert overlapping_texts(figure) == []  # nine long labels, the panels, the title
    comparisons = {(c["a"], c["b"], c["column"]): c for c in statistics["comparisons"]}
    diverged = Arm("s", "pid", None, "slow_valve")
    for axis, (column, _) in zip(figure.axes, columns, strict=True):
        lines = {gid: [line for line in axis.get_lines() if line.get_gid() == gid]
                 for gid in ("samples", "median", "interval")}  # fmt: skip
        assert [len(found) for found in lines.values()] == [len(pairs)] * 3
        for index, pair in enumerate(pairs):
            found = comparisons[pair.a.label, pair.b.label, column]
            samples, median, interval = (lines[gid][index] for gid in lines)
            assert samples.get_xdata().size == found["n"] == (7 if diverged in pair[:2] else 8)
            np.testing.assert_allclose(interval.get_xdata(), found["ci"], rtol=1e-15)
            assert list(interval.get_ydata()) == [index, index]
            assert median.get_xdata()[0] == found["median_difference"]
            assert (median.get_markerfacecolor() != "white") == found["significant"]
            assert np.all(np.abs(samples.get_ydata() - index) <= 0.2)
    plt.close(figure)


def test_no_paired_sample_draws_no_figure():
    rows = [r | {"status": "failed"} for r in _rows(2)]
    arms, pairs = _pairs()
    metrics = [(column, "mate", joint) for column, joint in COLUMNS]
    statistics = campaign_statistics(rows, arms, pairs, metrics, 1, resamples=999)
    assert difference_figure(plt, rows, pairs, COLUMNS, "mate", statistics) is None
