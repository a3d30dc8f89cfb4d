"""Every figure of the project (matplotlib, Agg backend, PNG), drawn from run records and analyses.

* :func:`run_figure` — ``run.png`` of ``uvms run``: angles and voltages of one run;
* :func:`bounds_figures` — the figures of ``uvms bounds`` (:data:`BOUNDS_FIGURES`): H against
  Ĥ, the error against ρ̂, the best-fit sweeps and the eq. 5 terms;
* :func:`step_responses`, :func:`sine_tracking`, :func:`control_voltages`,
  :func:`uncertainty_estimate` — the figures of ``uvms reproduce``, in the manner of the
  paper's Figs. 3, 4 and 5, plus H against the controller's Ĥ: one row per joint, the
  signal on the left and on the right what the tables measure of it (the error, ΔU,
  H − Ĥ; :func:`_joint_rows`), the metric window of the run's scenario shaded on both.

matplotlib is imported only inside the functions that draw, so the analysis imports without it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from scipy.ndimage import uniform_filter1d

from uvms_dyn.analysis.bounds import BoundsAnalysis
from uvms_dyn.analysis.controller import controller_params
from uvms_dyn.analysis.uncertainty import GROUPS, TERM_NAMES, TERMS, record_scenario
from uvms_dyn.experiment.record import RunRecord
from uvms_dyn.metrics import RunDefinition, final_window, saturated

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


class Trace(NamedTuple):
    """One run's line per joint in one column of a :func:`_joint_rows` figure.

    Attributes:
        t: Sample times [s], shape (N,).
        values: One column per joint, in the unit of the column, shape (N, n).
        labels: Legend label per joint (the run, and the table numbers it gives), length n.
        style: matplotlib format of the line (``"k:"``, ``"C0-"`` …).
        marked: The samples drawn as markers on the line (the sample of a metric's extreme,
            or every saturated sample), boolean, shape (N, n); None for none.
    """

    t: np.ndarray
    values: np.ndarray
    labels: Sequence[str]
    style: str
    marked: np.ndarray | None = None


ERROR_FLOOR = 1e-3
"""Bottom of the step figures' logarithmic error axis [deg]: the tables print 3 decimals."""

LIMIT_LABEL = "_u_max"
"""Label of the ±u_max lines of :func:`control_voltages` (a leading ``_``: not in the legend)."""

LEGEND_LINE = 60
"""Most characters of legend labels on one line of a :func:`_joint_rows` axis."""

WINDOW_SHADE = "metric window"
"""``gid`` of the shaded metric window on every axis of a :func:`_joint_rows` figure."""


def _joint_rows(
    plt: Any,
    joints: Sequence[str],
    columns: tuple[Sequence[Trace], Sequence[Trace]],
    ylabels: tuple[str, str],
    window: tuple[float, float],
    log_error: bool = False,
    zoom_values: bool = False,
) -> tuple[Any, np.ndarray]:
    """One row per joint: a value column (left) and its error (right), the window shaded.

    The error column is zoomed to what the metrics see: on a linear axis to ±1.15 times the
    largest |value| inside ``window`` (larger values outside it leave the axis); on a
    logarithmic one (``log_error``, |values| drawn) it reaches down to :data:`ERROR_FLOOR`.
    A legend above the curves (:func:`_legend_on_top`) sits on the first row and on every row
    whose labels differ from the first's.

    Args:
        plt: matplotlib.pyplot.
        joints: The joints' names, length n.
        columns: The traces of the left and of the right column.
        ylabels: The left and right y labels (a joint's name goes before the left one).
        window: (start, end) [s] of the metric window, shaded on every axis.
        log_error: The right column shows |values| on a logarithmic axis.
        zoom_values: The left column, too, is zoomed to its range inside ``window``.

    Returns:
        The figure and its axes, shape (n, 2).
    """
    figure, axes = plt.subplots(
        len(joints), 2, figsize=(12, 2.5 * len(joints) + 0.6), squeeze=False, sharex=True
    )
    for i, joint in enumerate(joints):
        for side, (axis, traces) in enumerate(zip(axes[i], columns, strict=True)):
            axis.axvspan(*window, color="0.9", zorder=0, gid=WINDOW_SHADE)
            for trace in traces:
                values = trace.values[:, i]
                if side == 1 and log_error:
                    values = np.maximum(np.abs(values), 0.1 * ERROR_FLOOR)
                (line,) = axis.plot(trace.t, values, trace.style, lw=0.9, label=trace.labels[i])
                if trace.marked is not None and trace.marked[:, i].any():
                    where = trace.marked[:, i]
                    axis.plot(trace.t[where], values[where], "o", ms=5, mfc="none",
                              color=line.get_color(), gid="marked")  # fmt: skip
        axes[i, 0].set_ylabel(f"{joint}: {ylabels[0]}")
        axes[i, 1].set_ylabel(ylabels[1])
        if zoom_values:
            _zoom(axes[i, 0], columns[0], i, window, symmetric=False)
        if log_error:
            axes[i, 1].set_yscale("log")
            axes[i, 1].set_ylim(bottom=ERROR_FLOOR)
        else:
            _zoom(axes[i, 1], columns[1], i, window, symmetric=True)
        for axis, traces in zip(axes[i], columns, strict=True):
            labels = [t.labels[i] for t in traces]
            if i == 0 or labels != [t.labels[0] for t in traces]:
                _legend_on_top(axis, labels)
    for axis in axes[-1]:
        axis.set_xlabel("t [s]")
    return figure, axes


def _zoom(
    axis: Any, traces: Sequence[Trace], joint: int, window: tuple[float, float], symmetric: bool
) -> None:
    """Set the y range of ``axis`` to the values of joint ``joint`` within ``window``.

    Symmetric: ±1.15 max |value|; else [min, max] widened by a tenth of its span each side.
    Nothing changes when the window holds no finite values.
    """
    inside = np.concatenate(
        [trace.values[(trace.t >= window[0]) & (trace.t <= window[1]), joint] for trace in traces]
    )
    inside = inside[np.isfinite(inside)]
    if not inside.size:
        return
    low, high = float(inside.min()), float(inside.max())
    if symmetric:
        peak = 1.15 * max(abs(low), abs(high))
        low, high = -peak, peak
    else:
        margin = 0.1 * (high - low)
        low, high = low - margin, high + margin
    if high > low:
        axis.set_ylim(low, high)


def _legend_on_top(axis: Any, labels: Sequence[str]) -> None:
    """A legend at the top of ``axis`` with room made for it above the curves.

    Short labels share one line; long ones (more than :data:`LEGEND_LINE` characters in
    all) take a line each.
    """
    shown = [label for label in labels if not label.startswith("_")]
    lines = 1 if sum(len(label) for label in shown) <= LEGEND_LINE else len(shown)
    room = 0.1 + 0.16 * lines
    low, high = axis.get_ylim()
    if axis.get_yscale() == "log":
        axis.set_ylim(low, high * (high / low) ** room)
    else:
        axis.set_ylim(low, high + room * (high - low))
    columns = len(shown) if lines == 1 else 1
    axis.legend(fontsize=7, loc="upper right", ncol=max(columns, 1), framealpha=0.85)


def _definition(record: RunRecord) -> RunDefinition:
    """The run definition the record's metrics were computed with (its windows)."""
    return record_scenario(record).run_definition()


def _numbers(label: str, record: RunRecord, shown: Mapping[str, str]) -> list[str]:
    """Per joint: ``label: `` and the record's metrics of ``shown`` (key → format), as tabled.

    A record without them (a diverged run has no metrics) says where it stopped instead.
    """
    lead = f"{label}: " if label else ""
    n = len(record.controlled_joints)
    if not all(key in record.metrics for key in shown):
        return [f"{lead}no metrics, {record.status.split(':')[0]} at {record.t[-1]:.1f} s"] * n
    return [
        lead + ", ".join(fmt.format(record.metrics[key][i]) for key, fmt in shown.items())
        for i in range(n)
    ]


def _save(plt: Any, figure: Any, path: Path, title: str) -> Any:
    figure.suptitle(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return figure


def _first_peak(values: np.ndarray) -> np.ndarray:
    """The first sample of each column's largest value, where it is > 0, as a mask.

    Args:
        values: Shape (N, n).

    Returns:
        Boolean, shape (N, n), at most one True per column.
    """
    peak = np.zeros(values.shape, dtype=bool)
    first = np.argmax(values, axis=0)
    columns = np.arange(values.shape[1])
    peak[first, columns] = values[first, columns] > 0.0
    return peak


def _angles(runs: Runs) -> list[Trace]:
    """The first run's target and every run's measured angle (what the metrics use) [deg]."""
    reference = runs[0][1]
    n = len(reference.controlled_joints)
    return [Trace(reference.t, reference.eta_des, ["target η_d"] * n, "k:")] + [
        Trace(run.t, run.eta_measured, [label] * n, f"C{k}-") for k, (label, run) in enumerate(runs)
    ]


def step_responses(runs: Runs, path: Path, title: str) -> Any:
    """Each joint's angle and its error |η_f − η| (log axis) beside it, cf. Fig. 3.

    The error axis shows what Tables 2 and 3 measure: the steady-state error is the mean of
    |η_f − η| over the shaded final window (the scenario's ``metrics.steady_window``), the
    overshoot the largest excess beyond η_f in the step's direction over the whole run (the
    circle, where there is one). Angles are the measured ones, which the metrics use.

    Args:
        runs: (label, record) of the step runs of one scenario, the window from the first.
        path: The PNG file.
        title: The figure's title.

    Returns:
        The figure (saved and closed).
    """
    plt = _pyplot()
    reference = runs[0][1]
    definition = _definition(reference)
    shown = {
        "overshoot_deg": "overshoot {:.3g}°",
        "steady_state_error_deg": "steady-state error {:.3g}°",
    }
    errors = []
    for k, (label, run) in enumerate(runs):
        error = definition.target - run.eta_measured
        excess = -error * np.sign(definition.target - definition.initial)
        marked = _first_peak(excess)
        errors.append(Trace(run.t, error, _numbers(label, run, shown), f"C{k}-", marked))
    figure, _ = _joint_rows(
        plt,
        [str(j) for j in reference.controlled_joints],
        (_angles(runs), errors),
        ("angle [deg]", "|η_f − η| [deg]"),
        final_window(reference.t, definition.steady_window),
        log_error=True,
    )
    return _save(plt, figure, path, f"{title}; shaded: the steady-state window")


def sine_tracking(runs: Runs, path: Path, title: str) -> Any:
    """Each joint's angle and its tracking error η_d − η beside it, cf. Fig. 4.

    The error axis shows what Table 4 measures over the shaded window (the scenario's
    ``metrics.window``): MATE, the largest |η_d − η| in it (the circle), and SDE, the standard
    deviation; it is zoomed to the window. Angles are the measured ones, which the metrics use.

    Args:
        runs: (label, record) of the sinusoid runs, the window from the first.
        path: The PNG file.
        title: The figure's title.

    Returns:
        The figure (saved and closed).
    """
    plt = _pyplot()
    reference = runs[0][1]
    start, end = window = _definition(reference).window
    shown = {"mate_deg": "MATE {:.3g}°", "sde_deg": "SDE {:.3g}°"}
    errors = []
    for k, (label, run) in enumerate(runs):
        error = run.eta_des - run.eta_measured
        inside = ((run.t >= start) & (run.t <= end))[:, None]
        marked = _first_peak(np.where(inside, np.abs(error), -np.inf))
        errors.append(Trace(run.t, error, _numbers(label, run, shown), f"C{k}-", marked))
    figure, _ = _joint_rows(
        plt,
        [str(j) for j in reference.controlled_joints],
        (_angles(runs), errors),
        ("angle [deg]", "η_d − η [deg]"),
        window,
    )
    return _save(plt, figure, path, f"{title}; shaded: the metric window")


def control_voltages(runs: Runs, path: Path, title: str) -> Any:
    """Each joint's voltage U with the limits ±u_max, and ΔU beside it, cf. Fig. 5.

    Left: U of every run, its controller's ±u_max dashed and every saturated sample
    (|U| >= u_max, :func:`~uvms_dyn.metrics.saturated`) circled. Right: the per-sample
    difference ΔU_k = U_k − U_{k−1}, zoomed to the shaded window (the scenario's
    ``metrics.window``): Table 5's SD is std(U) and its SDDCV std(ΔU) over that window. The
    widest ΔU is drawn first, so that a narrower one stays visible on top of it.

    Args:
        runs: (label, record) of the runs, the window from the first.
        path: The PNG file.
        title: The figure's title.

    Returns:
        The figure (saved and closed).
    """
    plt = _pyplot()
    reference = runs[0][1]
    start, end = window = _definition(reference).window
    shown = {"voltage_sd_V": "SD {:.3g} V", "sddcv_V": "SDDCV {:.3g} V"}
    volts, steps = [], []
    for k, (label, run) in enumerate(runs):
        limit = controller_params(run).joint_values("u_max", run.U.shape[1])
        at_limit = saturated(run.U, limit)
        shares = [f"{label}: saturated {100 * f:.3g} % of the samples" for f in at_limit.mean(0)]
        volts.append(Trace(run.t, run.U, shares, f"C{k}-", at_limit))
        ends = run.t[[0, -1]]
        for sign in (-1.0, 1.0):
            bound = np.tile(sign * limit, (2, 1))
            volts.append(Trace(ends, bound, [LIMIT_LABEL] * len(limit), f"C{k}--"))
        steps.append(
            Trace(run.t[1:], np.diff(run.U, axis=0), _numbers(label, run, shown), f"C{k}-")
        )
    inside = [s.values[(s.t >= start) & (s.t <= end)] for s in steps]
    spread = [float(np.std(values)) if values.size else 0.0 for values in inside]
    figure, _ = _joint_rows(
        plt,
        [str(j) for j in reference.controlled_joints],
        (volts, [steps[k] for k in np.argsort(spread)[::-1]]),
        ("U [V]", "ΔU per sample [V]"),
        window,
    )
    return _save(plt, figure, path, f"{title}; dashed: ±u_max; shaded: the metric window")


def uncertainty_estimate(record: RunRecord, path: Path, title: str) -> Any:
    """H_true and the controller's Ĥ per joint, and the estimation error H − Ĥ beside it.

    Both are zoomed to the shaded window (the scenario's ``metrics.window``), over which the
    record's metrics give RMS(Ĥ − H_true); the start-up transient leaves the axes.

    Args:
        record: A run whose controller reports Ĥ.
        path: The PNG file.
        title: The figure's title.

    Returns:
        The figure (saved and closed).
    """
    plt = _pyplot()
    n = record.H_true.shape[1]
    values = [
        Trace(record.t, record.H_true, ["H true = U − η̈"] * n, "C7-"),
        Trace(record.t, record.H_hat, ["Ĥ"] * n, "C1-"),
    ]
    shown = {"H_error_rms": "RMS(H − Ĥ) {:.3g} V"}
    error = Trace(record.t, record.H_true - record.H_hat, _numbers("", record, shown), "C0-")
    figure, _ = _joint_rows(
        plt,
        [str(j) for j in record.controlled_joints],
        (values, [error]),
        ("H [V = deg/s²]", "H − Ĥ [V]"),
        _definition(record).window,
        zoom_values=True,
    )
    return _save(plt, figure, path, f"{title}; shaded: the metric window")
