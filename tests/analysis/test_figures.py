"""The figures of ``uvms reproduce`` show what the tables measure: their structure, not pixels.

Each tracking figure has one row per joint, the angle and its error on separate axes, and
shades exactly the window the record's metrics were computed over; the voltage figure draws
±u_max and circles every saturated sample; the H figure sets H − Ĥ beside H. The bound figures'
thinning of long curves keeps each bin's extremes (what a line fills).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.support.figures import overlapping_texts
from uvms_dyn.analysis import figures
from uvms_dyn.analysis.figures import PLOT_BINS, _envelope
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario

SINE = ("simulation.duration=4.0", "metrics.window=[1.0, 3.0]", "metrics.steady_window=1.0")
STEP = ("simulation.duration=8.0", "metrics.steady_window=2.0")


@pytest.fixture(scope="module")
def sine_runs():
    """(label, record) of 4 s of the sinusoid, metric window 1-3 s: asmc_pid_fat@sim, pid."""
    scenario = load_scenario("paper_sine", SINE)
    return [
        ("asmc_pid_fat-sim", simulate(scenario, "asmc_pid_fat", preset="sim", progress=False)),
        ("pid", simulate(scenario, "pid", progress=False)),
    ]


@pytest.fixture(scope="module")
def step_runs():
    """(label, record) of 8 s of step set 1, steady-state window 2 s: asmc_pid_fat@sim, pid."""
    scenario = load_scenario("paper_step1", STEP)
    return [
        ("asmc_pid_fat-sim", simulate(scenario, "asmc_pid_fat", preset="sim", progress=False)),
        ("pid", simulate(scenario, "pid", progress=False)),
    ]


def _window(axis):
    """(start, end) [s] of the one shaded metric window of ``axis``."""
    shades = [p for p in axis.patches if p.get_gid() == figures.WINDOW_SHADE]
    assert len(shades) == 1
    x = shades[0].get_path().transformed(shades[0].get_patch_transform()).vertices[:, 0]
    return float(x.min()), float(x.max())


def _lines(axis, gid=None):
    return [line for line in axis.get_lines() if line.get_gid() == gid]


def _check_rows(figure, joints, window):
    """One row per joint (value, error), the window shaded on every axis, no text on another.

    Returns:
        The axes, shape (joints, 2).
    """
    assert overlapping_texts(figure) == []
    axes = np.array(figure.axes).reshape(len(joints), 2)
    for i, joint in enumerate(joints):
        assert axes[i, 0].get_ylabel().startswith(f"{joint}:")
        for axis in axes[i]:
            np.testing.assert_allclose(_window(axis), window, rtol=0.0, atol=1e-12)
    return axes


def test_sine_figure_sets_each_joints_error_beside_its_angle_over_the_metric_window(
    sine_runs, tmp_path
):
    path = tmp_path / "sine.png"
    figure = figures.sine_tracking(sine_runs, path, "sine")
    assert path.read_bytes()[:4] == b"\x89PNG"
    first = sine_runs[0][1]
    assert first.metrics["window_s"] == [1.0, 3.0]
    axes = _check_rows(figure, list(first.controlled_joints), first.metrics["window_s"])
    inside = (first.t >= 1.0) & (first.t <= 3.0)
    for i, (angle, error) in enumerate(axes):
        drawn = _lines(error)
        assert len(drawn) == len(sine_runs)
        for line, (label, run) in zip(drawn, sine_runs, strict=True):
            np.testing.assert_array_equal(
                line.get_ydata(), run.eta_des[:, i] - run.eta_measured[:, i]
            )
            assert f"MATE {run.metrics['mate_deg'][i]:.3g}°" in line.get_label()
            assert line.get_label().startswith(label)
        # the circle of each run sits at its MATE, inside the window
        for mark, (_, run) in zip(_lines(error, "marked"), sine_runs, strict=True):
            assert 1.0 <= mark.get_xdata()[0] <= 3.0
            assert abs(mark.get_ydata()[0]) == pytest.approx(run.metrics["mate_deg"][i], rel=1e-12)
        # zoomed to the window: the largest error inside it is on the axis, and fills it
        peak = max(
            np.abs(r.eta_des[inside, i] - r.eta_measured[inside, i]).max() for _, r in sine_runs
        )
        low, high = error.get_ylim()
        assert low == pytest.approx(-1.15 * peak) and high > 1.15 * peak
        assert len(_lines(angle)) == 1 + len(sine_runs)  # the target and each run's angle


def test_step_figure_shows_the_error_to_the_target_on_a_log_axis_over_the_final_window(
    step_runs, tmp_path
):
    figure = figures.step_responses(step_runs, tmp_path / "step.png", "step")
    first = step_runs[0][1]
    window = (first.t[-1] - first.metrics["steady_window_s"], first.t[-1])
    np.testing.assert_allclose(window, (6.0, 8.0), rtol=0.0, atol=1e-12)
    axes = _check_rows(figure, list(first.controlled_joints), window)
    target = np.array(first.scenario["reference"]["target"])
    for i, (_, error) in enumerate(axes):
        assert error.get_yscale() == "log" and error.get_ylim()[0] == figures.ERROR_FLOOR
        for line, (_, run) in zip(_lines(error), step_runs, strict=True):
            expected = np.maximum(np.abs(target[i] - run.eta_measured[:, i]), 1e-4)
            np.testing.assert_allclose(line.get_ydata(), expected, rtol=1e-15)
            assert (
                f"steady-state error {run.metrics['steady_state_error_deg'][i]:.3g}°"
                in line.get_label()
            )
        overshoots = [run.metrics["overshoot_deg"][i] for _, run in step_runs]
        marks = _lines(error, "marked")
        assert len(marks) == sum(o > 0.0 for o in overshoots)
        drawn = sorted(mark.get_ydata()[0] for mark in marks)
        np.testing.assert_allclose(drawn, sorted(o for o in overshoots if o > 0.0), rtol=1e-12)
    assert any(run.metrics["overshoot_deg"][0] > 0.0 for _, run in step_runs)


def test_voltage_figure_draws_the_limits_and_circles_every_saturated_sample(sine_runs, tmp_path):
    label, run = sine_runs[1]
    assert np.abs(run.U).max() < 40.0  # pid's u_max
    volts = run.U.copy()
    volts[100:110, 0] = 40.0
    volts[250, 2] = -40.0
    saturating = dataclasses.replace(run, U=volts)
    figure = figures.control_voltages([(label, saturating), sine_runs[0]], tmp_path / "v.png", "U")
    axes = _check_rows(figure, list(run.controlled_joints), run.metrics["window_s"])
    expected = {0: run.t[100:110], 2: run.t[250:251]}
    for i, (voltage, steps) in enumerate(axes):
        marks = _lines(voltage, "marked")
        if i in expected:
            assert len(marks) == 1
            np.testing.assert_array_equal(marks[0].get_xdata(), expected[i])
            assert abs(marks[0].get_ydata()).tolist() == [40.0] * expected[i].size
        else:
            assert marks == []
        limits = [line for line in voltage.get_lines() if line.get_label() == figures.LIMIT_LABEL]
        assert sorted(line.get_ydata()[0] for line in limits) == [-40.0, -40.0, 40.0, 40.0]
        share = 100 * expected.get(i, np.empty(0)).size / run.samples
        assert f"{label}: saturated {share:.3g} % of the samples" in [
            text.get_text() for text in voltage.get_legend().get_texts()
        ]
        differences = {line.get_label().split(":")[0]: line for line in _lines(steps)}
        np.testing.assert_array_equal(differences[label].get_ydata(), np.diff(volts[:, i]))


def test_uncertainty_figure_sets_the_estimation_error_beside_h(sine_runs, tmp_path):
    _, run = sine_runs[0]
    figure = figures.uncertainty_estimate(run, tmp_path / "h.png", "H")
    axes = _check_rows(figure, list(run.controlled_joints), run.metrics["window_s"])
    for i, (values, error) in enumerate(axes):
        assert len(_lines(values)) == 2
        (line,) = _lines(error)
        np.testing.assert_array_equal(line.get_ydata(), run.H_true[:, i] - run.H_hat[:, i])
        assert line.get_label() == f"RMS(H − Ĥ) {run.metrics['H_error_rms'][i]:.3g} V"


def test_a_diverged_run_is_drawn_up_to_its_end_and_says_it_has_no_metrics(sine_runs, tmp_path):
    label, run = sine_runs[1]
    cut = dataclasses.replace(
        run, **{name: getattr(run, name)[:90] for name in ("t", "eta_des", "eta_measured")},
        status="diverged: stopped", metrics={},
    )  # fmt: skip
    figure = figures.sine_tracking([sine_runs[0], (label, cut)], tmp_path / "cut.png", "cut")
    error = figure.axes[1]
    labels = [line.get_label() for line in _lines(error)]
    assert labels[1] == f"{label}: no metrics, diverged at {run.t[89]:.1f} s"
    assert len(_lines(error, "marked")) == 1  # the cut run ends before the window: no MATE


def test_a_long_curve_is_drawn_as_the_minimum_and_maximum_of_each_bin():
    rng = np.random.default_rng(3)
    t = np.arange(30001) * 0.01
    values = rng.standard_normal((30001, 4))
    values[12345, 2] = np.nan
    times, shown = _envelope(t, values)
    assert times.shape == (2 * PLOT_BINS,) and shown.shape == (2 * PLOT_BINS, 4)
    assert np.all(np.diff(times) >= 0.0) and times[0] == t[0]
    starts = np.searchsorted(t, times[::2])
    stops = np.append(starts[1:], t.size)
    for b in (0, 411, PLOT_BINS - 1):
        block = values[starts[b] : stops[b]]
        np.testing.assert_array_equal(shown[2 * b], block.min(axis=0))
        np.testing.assert_array_equal(shown[2 * b + 1], block.max(axis=0))
    assert np.array_equal(np.nanmax(shown, axis=0), np.nanmax(values, axis=0))
    assert np.array_equal(np.nanmin(shown, axis=0), np.nanmin(values, axis=0))
    assert np.isnan(shown[:, 2]).sum() == 2  # the bin with the NaN shows a gap, as the line did


def test_a_short_curve_is_drawn_whole():
    t = np.linspace(0.0, 10.0, 2 * PLOT_BINS)
    values = np.sin(t)
    times, shown = _envelope(t, values)
    assert times is t and shown is values
