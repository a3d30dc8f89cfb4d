"""Bound validation: the FAT controllers' Ĥ and ρ̂ held against the true H of a run.

The paper's proof needs |ε_m| ≤ ρ (eq. 12 ff.), with ε_m the approximation
error of H by Pᵀφ(sin ωt), and adapts ρ̂ online because a good bound is hard to
choose. The simulator knows H exactly (:mod:`uvms_dyn.analysis.uncertainty`), so per
joint, over a window that starts after a stated transient:

* the online estimation error ε(t) = H_true − Ĥ and its mean |ε|, RMS and peak;
* ρ̂(t), and the fraction of samples with |ε| ≤ ρ̂ (does ρ̂ bound the error?);
* the best-fit floor: the residual ε_m of the least-squares projection of
  H_true onto the controller's own basis (its m and ω) over the window — no
  choice of fixed coefficients does better, so max |ε_m| is the smallest
  constant bound any ρ could be (:func:`uvms_dyn.legendre.fit_time_basis`);
* the floor swept over m and ω, and on the state basis of normalised angles
  (Note 2), which shows whether H depends on time or on the configuration;
* the eq. 5 decomposition over the window: which physical term dominates H.

:func:`analyse` computes all of it for a run, :func:`write_bounds` writes
``bounds.json`` and the figures, :func:`report_section` gives the short
section of ``uvms reproduce``'s report.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvms_dyn import legendre
from uvms_dyn.analysis.uncertainty import GROUPS, TERM_NAMES, TERMS, Decomposition, decompose
from uvms_dyn.errors import ControllerError, InputError, RunRecordError, SimulationDiverged
from uvms_dyn.experiment.record import RunRecord, jsonable, load_run, new_directory, write_run

DEFAULT_ORDERS = tuple(range(1, 13))
"""Orders m of the best-fit sweep."""

DEFAULT_OMEGAS = (math.pi / 100.0, 2.0 * math.pi / 100.0, 0.1, 0.2, 0.5, 1.0)
"""Basis frequencies ω [rad/s] of the sweep: half and once the eq. 32 frequency 2π/100, the
paper's 0.2, and neighbours. The controller's own ω is added when it is not among them."""

TRANSIENT_FRACTION = 0.25
"""Default transient, as a fraction of the run, when the scenario's metric window starts at 0."""

FIGURES = (
    "bounds_estimate.png",
    "bounds_error.png",
    "bounds_bestfit.png",
    "bounds_terms.png",
    "bounds_terms_rms.png",
)

SMOOTHING = 1.0
"""Moving-average width of the time-series figures [s] (runs shorter than 10 widths: none)."""


# --------------------------------------------------------------------------- online statistics


@dataclass(frozen=True)
class BoundStatistics:
    """How well Ĥ estimates H and whether ρ̂ bounds the error, per joint, over a window.

    Attributes:
        window: (start, end) [s] of the samples used.
        samples: Number of samples in the window.
        fraction_bounded: Fraction of samples with |H_true − Ĥ| <= ρ̂, shape (n,).
        mean_abs_error: Time average of |ε| = |H_true − Ĥ| [V], shape (n,).
        rms_error: RMS of ε [V], shape (n,).
        peak_abs_error: Largest |ε| [V], shape (n,).
        rms_H: RMS of H_true [V], shape (n,) (the scale the errors compare with).
        mean_rho: Time average of ρ̂, shape (n,).
        peak_rho: Largest ρ̂, shape (n,).
    """

    window: tuple[float, float]
    samples: int
    fraction_bounded: np.ndarray
    mean_abs_error: np.ndarray
    rms_error: np.ndarray
    peak_abs_error: np.ndarray
    rms_H: np.ndarray
    mean_rho: np.ndarray
    peak_rho: np.ndarray

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data (arrays as lists)."""
        return {
            name: (value.tolist() if isinstance(value, np.ndarray) else value)
            for name, value in self.__dict__.items()
        }


def bound_statistics(
    t: np.ndarray,
    H_true: np.ndarray,
    H_hat: np.ndarray,
    rho_hat: np.ndarray,
    window: tuple[float, float] | None = None,
) -> BoundStatistics:
    """Online estimation error ε = H_true − Ĥ and the bound ρ̂ over a window.

    Args:
        t: Sample times [s], shape (N,).
        H_true: True lumped uncertainty [V], shape (N, n).
        H_hat: The controller's estimate Ĥ [V], shape (N, n).
        rho_hat: The controller's error bound ρ̂, shape (N, n).
        window: (start, end) [s], inclusive; None for the whole record.

    Returns:
        The statistics (a sample with |ε| equal to ρ̂ counts as bounded).

    Raises:
        InputError: arrays of different shapes, NaN in the window (a controller
            without Ĥ or ρ̂), or a window outside the record.
    """
    t = np.asarray(t, dtype=float)
    mask = legendre.window_mask(t, window)
    arrays = {"H_true": H_true, "H_hat": H_hat, "rho_hat": rho_hat}
    values = {}
    for name, array in arrays.items():
        array = np.asarray(array, dtype=float)
        if array.ndim != 2 or array.shape[0] != t.size:
            raise InputError(f"{name}: expected shape ({t.size}, n), got {array.shape}")
        if not np.all(np.isfinite(array[mask])):
            raise InputError(f"{name}: NaN or inf in the window (a controller without {name}?)")
        values[name] = array[mask]
    shapes = {value.shape for value in values.values()}
    if len(shapes) != 1:
        raise InputError(f"H_true, H_hat, rho_hat: shapes differ {sorted(shapes)}")
    error = np.abs(values["H_true"] - values["H_hat"])
    rho = values["rho_hat"]
    window_t = t[mask]
    return BoundStatistics(
        window=(float(window_t[0]), float(window_t[-1])),
        samples=int(window_t.size),
        fraction_bounded=np.mean(error <= rho, axis=0),
        mean_abs_error=error.mean(axis=0),
        rms_error=np.sqrt(np.mean(error**2, axis=0)),
        peak_abs_error=error.max(axis=0),
        rms_H=np.sqrt(np.mean(values["H_true"] ** 2, axis=0)),
        mean_rho=rho.mean(axis=0),
        peak_rho=rho.max(axis=0),
    )


# --------------------------------------------------------------------------- one run


@dataclass(frozen=True)
class BoundsAnalysis:
    """Everything ``uvms bounds`` measures on one run.

    Attributes:
        scenario: Scenario name.
        controller: Controller name.
        preset: Controller preset name (``"custom"`` for overridden parameters).
        status: The run's status.
        joints: Controlled joints, length n.
        transient: Samples before this time [s] are left out of every statistic.
        window: (start, end) [s] of the statistics and fits.
        basis: (m, ω [rad/s]) of the controller's FAT, or None (no FAT).
        online: Ĥ and ρ̂ statistics, or None when the controller reports neither.
        floor: Best fit of H_true on the controller's basis over the window, or None.
        time_sweep: Best-fit errors on φ(sin ωt) over orders and ω.
        state_sweeps: Best-fit errors on the normalised-angle bases, by inputs
            (``own``, ``all``; :data:`uvms_dyn.legendre.STATE_INPUTS`).
        decomposition: The eq. 5 split of the whole run.
        t: Sample times of the run [s], shape (N,).
        H_hat: The controller's Ĥ, shape (N, n) (NaN when it has none).
        rho_hat: The controller's ρ̂, shape (N, n) (NaN when it has none).
    """

    scenario: str
    controller: str
    preset: str
    status: str
    joints: tuple[str, ...]
    transient: float
    window: tuple[float, float]
    basis: tuple[int, float] | None
    online: BoundStatistics | None
    floor: legendre.BestFit | None
    time_sweep: legendre.FitSweep
    state_sweeps: Mapping[str, legendre.FitSweep]
    decomposition: Decomposition
    t: np.ndarray
    H_hat: np.ndarray
    rho_hat: np.ndarray

    def term_rms(self) -> dict[str, np.ndarray]:
        """RMS over the window of every eq. 5 term [V], each shape (n,)."""
        part = self.decomposition.select(*self.window)
        return {name: np.sqrt(np.mean(part.terms[name] ** 2, axis=0)) for name in TERM_NAMES}

    def group_rms(self) -> dict[str, np.ndarray]:
        """RMS over the window of every term group [V], each shape (n,)."""
        part = self.decomposition.select(*self.window)
        return {name: np.sqrt(np.mean(v**2, axis=0)) for name, v in part.groups().items()}

    def dominant_terms(self) -> list[str]:
        """Per joint, the eq. 5 term with the largest RMS over the window."""
        rms = self.term_rms()
        table = np.array([rms[name] for name in TERM_NAMES])
        return [TERM_NAMES[i] for i in np.argmax(table, axis=0)]

    def dominant_groups(self) -> list[str]:
        """Per joint, the term group with the largest RMS over the window."""
        rms = self.group_rms()
        table = np.array([rms[name] for name in GROUPS])
        return [GROUPS[i] for i in np.argmax(table, axis=0)]

    def summary(self) -> dict[str, Any]:
        """``bounds.json``: plain JSON-ready data (NaN written as None)."""
        part = self.decomposition.select(*self.window)
        rms_H = np.sqrt(np.mean(part.H_true**2, axis=0))
        data: dict[str, Any] = {
            "scenario": self.scenario,
            "controller": self.controller,
            "preset": self.preset,
            "status": self.status,
            "joints": list(self.joints),
            "units": "V = deg/s^2 (eq. 4); times in s; omega in rad/s",
            "transient_s": self.transient,
            "window_s": list(self.window),
            "rms_H_true": rms_H,
            "controller_basis": None
            if self.basis is None
            else {"m": self.basis[0], "omega": self.basis[1]},
            "online": None if self.online is None else self.online.as_dict(),
            "best_fit_floor": None
            if self.floor is None
            else {"rms": self.floor.rms, "peak": self.floor.peak},
            "best_fit_time_basis": _sweep_dict(self.time_sweep),
            "best_fit_state_basis": {k: _sweep_dict(v) for k, v in self.state_sweeps.items()},
            "decomposition": {
                "terms": {term.name: term.description for term in TERMS},
                "rms": self.term_rms(),
                "group_rms": self.group_rms(),
                "dominant_term": self.dominant_terms(),
                "dominant_group": self.dominant_groups(),
                "closure_error": self.decomposition.closure_error(),
                "held_joints": list(self.decomposition.held_joints),
                "actuator_models": list(self.decomposition.actuator_models),
            },
        }
        return jsonable(data)


def _sweep_dict(sweep: legendre.FitSweep) -> dict[str, Any]:
    return {
        "orders": sweep.orders,
        "omegas": sweep.omegas,
        "rms": sweep.rms,
        "peak": sweep.peak,
        "shape": "[omega][order][joint]",
    }


def default_transient(record: Any) -> float:
    """The transient left out by default [s].

    The scenario's metric-window start when it is > 0 and inside the record (the
    sinusoids: one period), else :data:`TRANSIENT_FRACTION` of the recorded time.
    """
    metrics = record.scenario.get("metrics", {}) if isinstance(record.scenario, Mapping) else {}
    window = metrics.get("window", [0.0])
    start = float(window[0]) if window else 0.0
    end = float(record.t[-1])
    if 0.0 < start < end:
        return start
    return TRANSIENT_FRACTION * end


def controller_basis(record: Any) -> tuple[int, float] | None:
    """(m, ω) of the run's FAT controller, or None for a controller without one.

    The parameters are the recorded preset's, or, for ``"custom"``, the scenario's
    preset and overrides of that controller.
    """
    from uvms_control import preset_params

    preset = str(record.provenance.get("preset", "")) if record.provenance else ""
    options = record.scenario.get("controllers", {}).get("options", {}).get(record.controller, {})
    try:
        if preset and preset != "custom":
            params = preset_params(record.controller, preset)
        else:
            overrides = {k: v for k, v in options.items() if k != "preset"}
            params = preset_params(record.controller, options.get("preset"), **overrides)
    except ControllerError as exc:
        raise RunRecordError(
            f"{record.path or 'run record'}: controller parameters: {exc}"
        ) from None
    if not hasattr(params, "omega") or not hasattr(params, "m"):
        return None
    return int(params.m), float(params.omega)


def analyse(
    record: Any,
    transient: float | None = None,
    orders: Sequence[int] = DEFAULT_ORDERS,
    omegas: Sequence[float] = DEFAULT_OMEGAS,
    plant: Any | None = None,
) -> BoundsAnalysis:
    """Bound validation of one run (see the module docstring).

    Args:
        record: A run record (:class:`~uvms_dyn.experiment.record.RunRecord`).
        transient: Samples before this time [s] are left out; default
            :func:`default_transient`.
        orders: Orders m of the best-fit sweeps (each >= 0).
        omegas: Basis frequencies ω [rad/s] of the time-basis sweep (each > 0);
            the controller's own ω is added.
        plant: The run's plant, when the scenario cannot rebuild it
            (see :func:`uvms_dyn.analysis.uncertainty.decompose`).

    Returns:
        The analysis.

    Raises:
        RunRecordError: a record with missing or malformed fields.
        InputError: a transient outside the run, a bad order or ω.
    """
    decomposition = decompose(record, plant)
    t = decomposition.t
    start = default_transient(record) if transient is None else float(transient)
    if not (math.isfinite(start) and t[0] <= start < t[-1]):
        raise InputError(
            f"transient: {transient!r} s is not within the run [{t[0]:g}, {t[-1]:g}) s"
        )
    window = (start, float(t[-1]))
    basis = controller_basis(record)
    omega_list = [float(w) for w in omegas]
    if basis is not None and not any(math.isclose(basis[1], w) for w in omega_list):
        omega_list.append(basis[1])
    H_true = decomposition.H_true
    H_hat, rho_hat = np.asarray(record.H_hat, dtype=float), np.asarray(record.rho_hat, dtype=float)
    mask = legendre.window_mask(t, window)
    has_estimates = bool(np.isfinite(H_hat[mask]).all() and np.isfinite(rho_hat[mask]).all())
    online = bound_statistics(t, H_true, H_hat, rho_hat, window) if has_estimates else None
    floor = None if basis is None else legendre.fit_time_basis(t, H_true, *basis, window)
    eta, eta_dot = np.asarray(record.eta, dtype=float), np.asarray(record.eta_dot, dtype=float)
    return BoundsAnalysis(
        scenario=str(record.scenario.get("name", "")),
        controller=str(record.controller),
        preset=str(record.provenance.get("preset", "")) if record.provenance else "",
        status=str(record.status),
        joints=decomposition.joints,
        transient=start,
        window=window,
        basis=basis,
        online=online,
        floor=floor,
        time_sweep=legendre.sweep_time_basis(t, H_true, orders, omega_list, window),
        state_sweeps={
            inputs: legendre.sweep_state_basis(t, eta, H_true, orders, window, inputs, eta_dot)
            for inputs in legendre.STATE_INPUTS
        },
        decomposition=decomposition,
        t=t,
        H_hat=H_hat,
        rho_hat=rho_hat,
    )


# --------------------------------------------------------------------------- command input


def parse_orders(text: str) -> list[int]:
    """Orders from ``"1..12"`` (inclusive range), ``"2,4,6"`` or ``"4"``.

    Raises:
        InputError: anything else, or a negative order.
    """
    try:
        if ".." in text:
            low, high = (int(part) for part in text.split(".."))
            orders = list(range(low, high + 1))
        else:
            orders = [int(part) for part in text.split(",")]
    except ValueError:
        raise InputError(
            f"--orders {text!r}: expected FIRST..LAST, a list 2,4,6 or one order"
        ) from None
    if not orders or min(orders) < 0:
        raise InputError(f"--orders {text!r}: expected orders >= 0, at least one")
    return orders


def parse_omegas(text: str) -> list[float]:
    """Basis frequencies [rad/s] from ``"0.1,0.2"``.

    Raises:
        InputError: not a comma-separated list of positive numbers.
    """
    try:
        omegas = [float(part) for part in text.split(",")]
    except ValueError:
        raise InputError(f"--omegas {text!r}: expected numbers [rad/s] such as 0.1,0.2") from None
    if not all(math.isfinite(w) and w > 0.0 for w in omegas):
        raise InputError(f"--omegas {text!r}: every ω must be a finite number > 0 [rad/s]")
    return omegas


def obtain_run(
    target: str | Path,
    controller: str | None = None,
    preset: str | None = None,
    duration: float | None = None,
    overrides: Sequence[str] = (),
    progress: bool | None = None,
) -> tuple[RunRecord, bool]:
    """The run to analyse: a saved run directory, or a fresh simulation of a scenario.

    Args:
        target: A run directory, or a scenario file / shipped scenario name.
        controller: Controller to simulate (default: the scenario's first); for a
            run directory, it must match the run's controller if given.
        preset: Controller preset of the simulation.
        duration: Simulated time [s] (default: the scenario's).
        overrides: Scenario ``key=value`` overrides.
        progress: Progress line of the simulation.

    Returns:
        (record, simulated): a diverged simulation gives its partial record.

    Raises:
        RunRecordError: an unreadable run directory, or one of another controller.
        ScenarioError, ControllerError: a bad scenario or controller.
    """
    from uvms_dyn.experiment.scenario import load_scenario, with_duration
    from uvms_dyn.experiment.simulate import simulate

    if Path(target).is_dir():
        record = load_run(target)
        if controller is not None and controller != record.controller:
            raise RunRecordError(
                f"{target}: is a run of {record.controller!r}, not of -c {controller!r}"
            )
        return record, False
    scenario = load_scenario(target, list(overrides))
    if duration is not None:
        scenario = with_duration(scenario, duration)
    name = controller or (scenario.controllers[0].name if scenario.controllers else None)
    if name is None:
        raise RunRecordError(f"{scenario.path}: names no controllers; give one with -c NAME")
    try:
        return simulate(scenario, name, preset=preset, progress=progress), True
    except SimulationDiverged as exc:
        if exc.record is None or exc.record.samples < 2:
            raise
        return exc.record, True


# --------------------------------------------------------------------------- output


def summary_text(analysis: BoundsAnalysis) -> str:
    """A plain-text table of the key numbers, one column per joint."""
    joints = list(analysis.joints)
    lines = [
        f"{analysis.scenario} / {analysis.controller} (preset {analysis.preset}): "
        f"{analysis.status}; window {analysis.window[0]:g}-{analysis.window[1]:g} s",
        f"{'quantity [V = deg/s^2]':<34}" + "".join(f"{j:>18}" for j in joints),
    ]

    def row(label: str, values: Any, fmt: str = ".4g") -> None:
        lines.append(f"{label:<34}" + "".join(f"{format(float(v), fmt):>18}" for v in values))

    part = analysis.decomposition.select(*analysis.window)
    row("RMS H_true", np.sqrt(np.mean(part.H_true**2, axis=0)))
    if analysis.online is not None:
        row("RMS |H_true - H_hat|", analysis.online.rms_error)
        row("peak |H_true - H_hat|", analysis.online.peak_abs_error)
        row("mean rho_hat", analysis.online.mean_rho)
        row("fraction |eps| <= rho_hat", analysis.online.fraction_bounded, ".3f")
    if analysis.floor is not None:
        m, omega = analysis.basis  # type: ignore[misc]
        row(f"best-fit floor RMS (m={m}, w={omega:g})", analysis.floor.rms)
        row(f"best-fit floor peak (m={m}, w={omega:g})", analysis.floor.peak)
    sweep = analysis.time_sweep
    best = np.unravel_index(np.argmin(sweep.rms.mean(axis=2)), sweep.rms.shape[:2])
    row(
        f"best sine-basis RMS (m={sweep.orders[best[1]]}, w={sweep.omegas[best[0]]:.3g})",
        sweep.rms[best],
    )
    for inputs, state in analysis.state_sweeps.items():
        row(f"state basis '{inputs}' RMS (m={state.orders[-1]})", state.rms[0, -1])
    for label, names in (
        ("dominant eq. 5 term", analysis.dominant_terms()),
        ("dominant term group", analysis.dominant_groups()),
    ):
        lines.append(f"{label:<34}" + "".join(f"{name:>18}" for name in names))
    row("closure error (relative)", analysis.decomposition.closure_error(), ".1e")
    return "\n".join(lines) + "\n"


def write_bounds(
    analysis: BoundsAnalysis, out: str | Path, force: bool = False, record: Any | None = None
) -> Path:
    """Write ``bounds.json`` and the figures into a new directory (atomically).

    Args:
        analysis: The analysis.
        out: The new directory.
        force: Replace an existing directory.
        record: The analysed run, written as the run directory ``out/run`` (for a run
            simulated by ``uvms bounds``), or None.

    Returns:
        The directory.

    Raises:
        RunRecordError: ``out`` exists and ``force`` is false, or it cannot be written.
    """
    target = Path(out)
    with new_directory(target, force) as staging:
        write_files(analysis, staging)
        if record is not None:
            write_run(record, staging / "run")
    return target


def write_files(analysis: BoundsAnalysis, folder: Path, prefix: str = "") -> list[str]:
    """Write ``<prefix>bounds.json`` and the figures into an existing folder; return the names."""
    text = json.dumps(analysis.summary(), indent=2, allow_nan=False)
    (folder / f"{prefix}bounds.json").write_text(text + "\n")
    return [f"{prefix}bounds.json", *write_figures(analysis, folder, prefix)]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _smoothed(values: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average over ``width`` samples along axis 0 (edges: nearest value)."""
    from scipy.ndimage import uniform_filter1d

    return values if width <= 1 else uniform_filter1d(values, width, axis=0, mode="nearest")


def write_figures(analysis: BoundsAnalysis, folder: Path, prefix: str = "") -> list[str]:
    """The figures of :data:`FIGURES` (those that apply); returns the file names.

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

    def grid() -> tuple[Any, list[Any]]:
        rows = math.ceil(len(joints) / 2)
        figure, axes = plt.subplots(rows, 2, figsize=(11, 3.2 * rows), squeeze=False)
        for axis in axes.flat[len(joints) :]:
            axis.set_visible(False)
        return figure, list(axes.flat[: len(joints)])

    def save(figure: Any, name: str) -> None:
        figure.suptitle(title)
        figure.tight_layout()
        figure.savefig(folder / f"{prefix}{name}", dpi=90)
        plt.close(figure)
        names.append(f"{prefix}{name}")

    if np.isfinite(analysis.H_hat).any():
        figure, axes = grid()
        H_smooth = _smoothed(H_true, width)
        for i, axis in enumerate(axes):
            axis.plot(t, H_true[:, i], lw=0.3, color="0.75", label="H true = U − η̈")
            axis.plot(t, H_smooth[:, i], lw=1.0, color="C0", label=f"H true, {smooth_label}")
            axis.plot(t, analysis.H_hat[:, i], lw=1.0, color="C1", label="Ĥ")
            axis.axvline(analysis.transient, color="k", ls=":", lw=0.8)
            axis.set_title(joints[i])
            axis.set_xlabel("t [s]")
            axis.set_ylabel("[V = deg/s²]")
        axes[0].legend(fontsize=7, loc="upper right")
        save(figure, FIGURES[0])
    if analysis.online is not None:
        figure, axes = grid()
        error = H_true - analysis.H_hat
        error_rms = np.sqrt(_smoothed(error**2, width))
        for i, axis in enumerate(axes):
            axis.semilogy(t, np.maximum(np.abs(error[:, i]), 1e-6), lw=0.3, color="0.75",
                          label="|H − Ĥ|")  # fmt: skip
            axis.semilogy(t, np.maximum(error_rms[:, i], 1e-6), lw=1.0, color="C0",
                          label=f"RMS of H − Ĥ, {smooth_label}")  # fmt: skip
            if analysis.floor is not None:
                floor_rms = np.sqrt(_smoothed(analysis.floor.residual**2, width))
                axis.semilogy(analysis.floor.t, np.maximum(floor_rms[:, i], 1e-6), lw=1.0,
                              color="C2", label="RMS of best-fit ε_m")  # fmt: skip
            axis.semilogy(t, np.maximum(analysis.rho_hat[:, i], 1e-6), lw=1.5, color="C1",
                          label="ρ̂")  # fmt: skip
            axis.axvline(analysis.transient, color="k", ls=":", lw=0.8)
            fraction = analysis.online.fraction_bounded[i]
            axis.set_title(f"{joints[i]}: |ε| <= ρ̂ on {100 * fraction:.1f} % after transient")
            axis.set_xlabel("t [s]")
        axes[0].legend(fontsize=7, loc="lower right")
        save(figure, FIGURES[1])
    figure, axes = grid()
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
        axis.axhline(np.sqrt(np.mean(sweep_signal(analysis)[:, i] ** 2)), color="k", lw=0.8,
                     label="RMS H (no fit)")  # fmt: skip
        axis.set_title(joints[i])
        axis.set_xlabel("Legendre order m")
        axis.set_ylabel("RMS best-fit error ε_m [V]")
    axes[0].legend(fontsize=6, ncol=2, loc="lower left")
    save(figure, FIGURES[2])
    figure, axes = grid()
    groups = analysis.decomposition.groups()
    averaged = np.array([_smoothed(groups[name], width) for name in GROUPS])  # (g, N, n)
    colours = [plt.get_cmap("tab10")(k) for k in range(len(GROUPS))]
    H_smooth = _smoothed(H_true, width)
    for i, axis in enumerate(axes):
        values = averaged[:, :, i]
        axis.stackplot(t, np.clip(values, 0.0, None), colors=colours, labels=GROUPS)
        axis.stackplot(t, np.clip(values, None, 0.0), colors=colours)
        axis.plot(t, H_smooth[:, i], "k", lw=0.8, label="H true")
        axis.set_title(f"{joints[i]} ({smooth_label})")
        axis.set_xlabel("t [s]")
        axis.set_ylabel("[V = deg/s²]")
    axes[0].legend(fontsize=6, ncol=2, loc="upper right")
    save(figure, FIGURES[3])
    figure, axes = grid()
    rms = analysis.term_rms()
    for i, axis in enumerate(axes):
        values = [rms[name][i] for name in TERM_NAMES]
        axis.barh(TERM_NAMES, values, color=[colours[GROUPS.index(t.group)] for t in TERMS])
        axis.invert_yaxis()
        axis.set_xscale("symlog", linthresh=0.01)
        axis.set_title(f"{joints[i]}: RMS over {analysis.window[0]:g}-{analysis.window[1]:g} s")
        axis.set_xlabel("[V = deg/s²]")
        axis.tick_params(axis="y", labelsize=7)
    save(figure, FIGURES[4])
    return names


def sweep_signal(analysis: BoundsAnalysis) -> np.ndarray:
    """H_true over the analysis window, shape (N_w, n) (what the best fits approximate)."""
    return analysis.decomposition.select(*analysis.window).H_true


# --------------------------------------------------------------------------- uvms reproduce


def _cells(values: Any, digits: int = 3) -> str:
    if values is None:
        return "—"
    return "(" + ", ".join(f"{float(v):.{digits}g}" for v in values) + ")"


def report_section(outcomes: Mapping[tuple[str, str], Any], folder: Path) -> str:
    """The bound-validation section of ``uvms reproduce``'s report (markdown).

    Analyses every run of ``outcomes`` that holds a record (a diverged run: its
    samples up to the divergence), writes ``bounds/<scenario>/<label>/`` (the
    ``bounds.json`` and figures of :func:`write_files`) into ``folder`` and
    returns one table row per run.

    Args:
        outcomes: (scenario, method label) → an outcome with ``record`` and ``error``
            (:class:`uvms_dyn.reproduce.report.RunOutcome`).
        folder: The report folder.
    """
    lines = [
        "## Bound validation: the true H against the estimate Ĥ and the bound ρ̂",
        "",
        "H_true = U − η̈ (eq. 4) at every controller sample, in V = deg/s², from the exact plant "
        "acceleration. Per joint (neck, shoulder, elbow, wrist), over the window after the "
        "transient: RMS of H; RMS of the online error ε = H − Ĥ; the fraction of samples with "
        "|ε| <= ρ̂; the best-fit floor (RMS of the least-squares residual of H on the "
        "controller's own basis φ(sin ωt), the best any fixed coefficients can do); the best "
        "RMS over the sweep of φ(sin ωt) (m <= 12, several ω) and on the normalised own angle "
        "and rate ('own_state'); the eq. 5 term group with the largest RMS. Details and "
        "figures: `bounds/<scenario>/<method>/`.",
        "",
        "| scenario | method | window [s] | RMS H | RMS H − Ĥ | fraction \\|ε\\| <= ρ̂ "
        "| floor RMS (m, ω) | best φ(sin ωt) RMS (m, ω) | 'own_state' RMS (m) | dominant |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for (scenario, label), outcome in sorted(outcomes.items()):
        record = getattr(outcome, "record", None)
        if record is None:
            continue
        try:
            analysis = analyse(record)
        except (InputError, RunRecordError) as exc:
            lines.append(f"| `{scenario}` | `{label}` | not analysed: {exc} |||||||")
            continue
        target = folder / "bounds" / scenario / label
        target.mkdir(parents=True, exist_ok=True)
        write_files(analysis, target)
        online = analysis.online
        floor = "—"
        if analysis.floor is not None and analysis.basis is not None:
            floor = f"{_cells(analysis.floor.rms)} ({analysis.basis[0]}, {analysis.basis[1]:g})"
        sweep = analysis.time_sweep
        w, m = np.unravel_index(np.argmin(sweep.rms.mean(axis=2)), sweep.rms.shape[:2])
        state = analysis.state_sweeps["own_state"]
        diverged = " (diverged)" if getattr(outcome, "error", None) else ""
        lines.append(
            f"| `{scenario}` | `{label}`{diverged} | {analysis.window[0]:g}-{analysis.window[1]:g} "
            f"| {_cells(np.sqrt(np.mean(sweep_signal(analysis) ** 2, axis=0)))} "
            f"| {_cells(None if online is None else online.rms_error)} "
            f"| {_cells(None if online is None else online.fraction_bounded, 2)} "
            f"| {floor} | {_cells(sweep.rms[w, m])} ({sweep.orders[m]}, {sweep.omegas[w]:.3g}) "
            f"| {_cells(state.rms[0, -1])} ({state.orders[-1]}) "
            f"| {', '.join(analysis.dominant_groups())} |"
        )
    return "\n".join(lines) + "\n"
