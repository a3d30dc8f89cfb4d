"""Every figure of the project (matplotlib, Agg backend, PNG), drawn from run records and analyses.

* :func:`run_figure` — ``run.png`` of ``uvms run``: angles and voltages of one run;
* :func:`bounds_figures` — the figures of ``uvms bounds`` (:data:`BOUNDS_FIGURES`): H against
  Ĥ, the error against ρ̂, the best-fit sweeps and the eq. 5 terms;
* :func:`step_responses`, :func:`sine_tracking`, :func:`control_voltages`,
  :func:`uncertainty_estimate` — the figures of ``uvms reproduce``, in the manner of the
  paper's Figs. 3, 4 and 5, plus H against the controller's Ĥ.

matplotlib is imported only inside the functions that draw, so the analysis imports without it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.ndimage import uniform_filter1d

from uvms_dyn.analysis.bounds import BoundsAnalysis
from uvms_dyn.analysis.uncertainty import GROUPS, TERM_NAMES, TERMS
from uvms_dyn.experiment.record import RunRecord

BOUNDS_FIGURES = (
    "bounds_estimate.png",
    "bounds_error.png",
    "bounds_bestfit.png",
    "bounds_terms.png",
    "bounds_terms_rms.png",
)
"""File names of :func:`bounds_figures`, in order."""

DPI = 90
"""Resolution of ``run.png`` and the bound figures [dots per inch]. The figures are made at the
resolution they are saved with, so that the layout pass and the drawing share one renderer
and its text measurements."""

SMOOTHING = 1.0
"""Moving-average width of the time-series figures [s] (runs shorter than 10 widths: none)."""

PLOT_BINS = 1000
"""Bins of a time-series curve of the bound figures: a longer curve is drawn as its minimum and
maximum in each of this many equal bins (:func:`_envelope`), more than the ~420 pixels of an
axis is wide, so the figure shows what the whole line would fill."""

Runs = Sequence[tuple[str, RunRecord]]
"""(label, record) of each run drawn in one figure."""


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def run_figure(record: RunRecord, folder: Path) -> None:
    """``run.png``: angles and voltages of one run (a ``write_run`` figures callback)."""
    plt = _pyplot()
    joints = [str(j) for j in record.controlled_joints]
    figure, axes = plt.subplots(
        len(joints), 2, figsize=(10, 2.2 * len(joints)), squeeze=False, dpi=DPI
    )
    for i, joint in enumerate(joints):
        axes[i, 0].plot(record.t, record.eta_des[:, i], "k--", lw=1, label="desired")
        axes[i, 0].plot(record.t, record.eta[:, i], lw=1.2, label="actual")
        axes[i, 0].set_ylabel(f"{joint} [deg]")
        axes[i, 1].plot(record.t, record.U[:, i], lw=0.8)
        axes[i, 1].set_ylabel("U [V]")
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    figure.suptitle(f"{record.scenario_name} / {record.controller}: {record.status}")
    figure.tight_layout()
    figure.savefig(folder / "run.png", dpi=DPI)
    plt.close(figure)


def _smoothed(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average over ``width`` samples along axis 0 (edges: nearest value)."""
    return values if width <= 1 else uniform_filter1d(values, width, axis=0, mode="nearest")


def _fixed_layout(figure: Any, rows: int, left: float = 1.0, gap: float = 1.0) -> None:
    """Margins of a figure of ``rows`` × 2 axes, set in inches [in] (no ``tight_layout``).

    Room for the suptitle and the axes' titles above, their tick labels and axis labels
    below and to the left (``left``, and ``gap`` between the columns). A layout pass
    (``tight_layout``) would measure every text once more before the drawing measures it
    again: some 40 % of a bound figure's time.
    """
    width, height = figure.get_size_inches()
    right, top, bottom, row_gap = 0.2, 0.75, 0.55, 0.85
    axis_width = (width - left - right - gap) / 2
    axis_height = (height - top - bottom - (rows - 1) * row_gap) / rows
    figure.subplots_adjust(
        left=left / width,
        right=1.0 - right / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        wspace=gap / axis_width,
        hspace=row_gap / axis_height,
    )


def _envelope(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A curve thinned to 2·:data:`PLOT_BINS` points: each bin's minimum and maximum.

    Args:
        t: Sample times [s], shape (N,).
        values: The curve(s), shape (N,) or (N, n).

    Returns:
        (times, values): each bin's start time twice, shape (2·bins,), and its minimum then
        its maximum (NaN where the bin has one), shape (2·bins,) or (2·bins, n); the inputs
        themselves when N <= 2·:data:`PLOT_BINS`.
    """
    if t.shape[0] <= 2 * PLOT_BINS:
        return t, values
    starts = np.linspace(0, t.shape[0], PLOT_BINS, endpoint=False).astype(int)
    low = np.minimum.reduceat(values, starts, axis=0)
    high = np.maximum.reduceat(values, starts, axis=0)
    return np.repeat(t[starts], 2), np.stack([low, high], axis=1).reshape(-1, *values.shape[1:])


def bounds_figures(analysis: BoundsAnalysis, folder: Path) -> list[str]:
    """The figures of :data:`BOUNDS_FIGURES` (those that apply); returns the file names.

    H_true (raw and a :data:`SMOOTHING` s moving average) with Ĥ; |ε| with the ρ̂
    envelope and the moving RMS of ε and of the best-fit ε_m; best-fit RMS against
    m for each ω and for the state bases; the eq. 5 groups as stacked areas of
    their moving averages (positive parts up, negative down; a moving average is
    linear, so the areas still add up to the averaged H drawn on top); the RMS of
    every term over the window.
    """
    plt = _pyplot()
    names: list[str] = []
    joints = analysis.joints
    t = analysis.t
    H_true = analysis.decomposition.H_true
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    width = round(SMOOTHING / dt) if t[-1] - t[0] >= 10.0 * SMOOTHING else 1
    smooth_label = f"{SMOOTHING:g} s moving average" if width > 1 else "unsmoothed"
    title = f"{analysis.scenario} / {analysis.controller} ({analysis.preset})"

    def grid(left: float = 1.0, gap: float = 1.0) -> tuple[Any, list[Any]]:
        rows = math.ceil(len(joints) / 2)
        # titles at the axes' top (nothing is drawn above them): matplotlib's search for
        # decorations to lift them over measures every tick label again (a quarter of the time)
        with plt.rc_context({"axes.titley": 1.0}):
            figure, axes = plt.subplots(rows, 2, figsize=(11, 3.2 * rows), squeeze=False, dpi=DPI)
        _fixed_layout(figure, rows, left, gap)
        for axis in axes.flat[len(joints) :]:
            axis.set_visible(False)
        return figure, list(axes.flat[: len(joints)])

    def save(figure: Any, name: str) -> None:
        figure.suptitle(title)
        figure.savefig(folder / name, dpi=DPI)
        plt.close(figure)
        names.append(name)

    if np.isfinite(analysis.H_hat).any():
        figure, axes = grid()
        t_shown, H_shown = _envelope(t, H_true)
        _, H_smooth = _envelope(t, _smoothed(H_true, width))
        _, H_hat = _envelope(t, analysis.H_hat)
        for i, axis in enumerate(axes):
            axis.plot(t_shown, H_shown[:, i], lw=0.3, color="0.75", label="H true = U − η̈")
            axis.plot(t_shown, H_smooth[:, i], lw=1.0, color="C0",
                      label=f"H true, {smooth_label}")  # fmt: skip
            axis.plot(t_shown, H_hat[:, i], lw=1.0, color="C1", label="Ĥ")
            axis.axvline(analysis.transient, color="k", ls=":", lw=0.8)
            axis.set_title(joints[i])
            axis.set_xlabel("t [s]")
            axis.set_ylabel("[V = deg/s²]")
        axes[0].legend(fontsize=7, loc="upper right")
        save(figure, BOUNDS_FIGURES[0])
    if analysis.online is not None:
        figure, axes = grid()
        error = H_true - analysis.H_hat
        t_shown, error_shown = _envelope(t, np.maximum(np.abs(error), 1e-6))
        _, error_rms = _envelope(t, np.maximum(np.sqrt(_smoothed(error**2, width)), 1e-6))
        _, rho_hat = _envelope(t, np.maximum(analysis.rho_hat, 1e-6))
        if analysis.floor is not None:
            floor_rms = np.maximum(np.sqrt(_smoothed(analysis.floor.residual**2, width)), 1e-6)
            t_floor, floor_rms = _envelope(analysis.floor.t, floor_rms)
        for i, axis in enumerate(axes):
            axis.semilogy(t_shown, error_shown[:, i], lw=0.3, color="0.75", label="|H − Ĥ|")
            axis.semilogy(t_shown, error_rms[:, i], lw=1.0, color="C0",
                          label=f"RMS of H − Ĥ, {smooth_label}")  # fmt: skip
            if analysis.floor is not None:
                axis.semilogy(t_floor, floor_rms[:, i], lw=1.0, color="C2",
                              label="RMS of best-fit ε_m")  # fmt: skip
            axis.semilogy(t_shown, rho_hat[:, i], lw=1.5, color="C1", label="ρ̂")
            axis.axvline(analysis.transient, color="k", ls=":", lw=0.8)
            fraction = analysis.online.fraction_bounded[i]
            axis.set_title(f"{joints[i]}: |ε| <= ρ̂ on {100 * fraction:.1f} % after transient")
            axis.set_xlabel("t [s]")
        axes[0].legend(fontsize=7, loc="lower right")
        save(figure, BOUNDS_FIGURES[1])
    figure, axes = grid(left=1.1, gap=1.25)  # log ticks such as 6×10⁰ beside a long label
    sweep = analysis.time_sweep
    for i, axis in enumerate(axes):
        for k, omega in enumerate(sweep.omegas):
            axis.semilogy(sweep.orders, sweep.rms[k, :, i], "o-", ms=3, lw=1,
                          label=f"φ(sin ωt), ω = {omega:.4g}")  # fmt: skip
        for inputs, state in analysis.state_sweeps.items():
            axis.semilogy(state.orders, state.rms[0, :, i], "s--", ms=3, lw=1,
                          label=f"state basis '{inputs}'")  # fmt: skip
        if analysis.online is not None:
            axis.axhline(analysis.online.rms_error[i], color="k", ls=":", lw=1,
                         label="online RMS |H − Ĥ|")  # fmt: skip
        axis.axhline(analysis.rms_H_true()[i], color="k", lw=0.8,
                     label="RMS H (no fit)")  # fmt: skip
        axis.set_title(joints[i])
        axis.set_xlabel("Legendre order m")
        axis.set_ylabel("RMS best-fit error ε_m [V]")
    axes[0].legend(fontsize=6, ncol=2, loc="lower left")
    save(figure, BOUNDS_FIGURES[2])
    figure, axes = grid()
    groups = analysis.decomposition.groups()
    # every stride-th sample of the moving averages (smooth over `width` samples): the areas
    # stay stacked exactly, as an envelope's minima and maxima would not
    stride = max(1, t.shape[0] // (2 * PLOT_BINS))
    averaged = np.array([_smoothed(groups[name], width)[::stride] for name in GROUPS])  # (g, N, n)
    colours = [plt.get_cmap("tab10")(k) for k in range(len(GROUPS))]
    H_smooth = _smoothed(H_true, width)[::stride]
    for i, axis in enumerate(axes):
        values = averaged[:, :, i]
        axis.stackplot(t[::stride], np.clip(values, 0.0, None), colors=colours, labels=GROUPS)
        axis.stackplot(t[::stride], np.clip(values, None, 0.0), colors=colours)
        axis.plot(t[::stride], H_smooth[:, i], "k", lw=0.8, label="H true")
        axis.set_title(f"{joints[i]} ({smooth_label})")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("[V = deg/s²]")
    axes[0].legend(fontsize=6, ncol=2, loc="upper right")
    save(figure, BOUNDS_FIGURES[3])
    figure, axes = grid(left=1.25, gap=1.45)  # the terms' names label the bars
    rms = analysis.term_rms()
    for i, axis in enumerate(axes):
        values = [rms[name][i] for name in TERM_NAMES]
        axis.barh(TERM_NAMES, values, color=[colours[GROUPS.index(t.group)] for t in TERMS])
        axis.invert_yaxis()
        axis.set_xscale("symlog", linthresh=0.01)
        axis.set_title(f"{joints[i]}: RMS over {analysis.window[0]:g}-{analysis.window[1]:g} s")
        axis.set_xlabel("[V = deg/s²]")
        axis.tick_params(axis="y", labelsize=7)
    save(figure, BOUNDS_FIGURES[4])
    return names


def _save(plt: Any, figure: Any, path: Path) -> None:
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def step_responses(runs: Runs, path: Path, title: str) -> None:
    """The angles of every joint of each run in one axis (solid, then dashed), cf. Fig. 3."""
    plt = _pyplot()
    figure, axis = plt.subplots(figsize=(8, 5))
    for (label, run), style in zip(runs, ("-", "--"), strict=False):
        for i, joint in enumerate(run.controlled_joints):
            axis.plot(run.t, run.eta[:, i], style, lw=1.2, label=f"{joint}, {label}")
    axis.set_xlabel("t [s]")
    axis.set_ylabel("joint angle [deg]")
    axis.set_title(title)
    axis.legend(fontsize=7, ncol=2)
    _save(plt, figure, path)


def sine_tracking(runs: Runs, path: Path, title: str) -> None:
    """One axis per joint: the first run's target and every run's angle, cf. Fig. 4."""
    plt = _pyplot()
    figure, axes = plt.subplots(2, 2, figsize=(10, 7))
    reference = runs[0][1]
    for i, (axis, joint) in enumerate(zip(axes.flat, reference.controlled_joints, strict=False)):
        axis.plot(reference.t, reference.eta_des[:, i], "k:", lw=1.5, label="target")
        for label, run in runs:
            axis.plot(run.t, run.eta[:, i], lw=1, label=label)
        axis.set_title(f"{joint} joint")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("angle [deg]")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(title)
    _save(plt, figure, path)


def control_voltages(runs: Runs, path: Path, title: str) -> None:
    """One axis per run with the voltages of every joint, cf. Fig. 5."""
    plt = _pyplot()
    figure, axes = plt.subplots(len(runs), 1, figsize=(9, 3.5 * len(runs)), squeeze=False)
    for axis, (label, run) in zip(axes[:, 0], runs, strict=True):
        for i, joint in enumerate(run.controlled_joints):
            axis.plot(run.t, run.U[:, i], lw=0.6, label=str(joint))
        axis.set_title(f"Control voltages, {label}")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("U [V]")
        axis.legend(fontsize=8, ncol=4)
    figure.suptitle(title)
    _save(plt, figure, path)


def uncertainty_estimate(record: RunRecord, path: Path, title: str) -> None:
    """H_true beside the controller's Ĥ, one axis per joint (a run whose controller has Ĥ)."""
    plt = _pyplot()
    figure, axes = plt.subplots(2, 2, figsize=(10, 7))
    for i, axis in enumerate(axes.flat[: record.H_true.shape[1]]):
        axis.plot(record.t, record.H_true[:, i], lw=0.5, label="H true = U − η̈")
        axis.plot(record.t, record.H_hat[:, i], lw=1.2, label="Ĥ (FAT)")
        axis.set_title(str(record.controlled_joints[i]))
        axis.set_xlabel("t [s]")
        axis.set_ylabel("[deg/s² = V]")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle(title)
    _save(plt, figure, path)
