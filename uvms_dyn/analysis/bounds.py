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
  constant bound any ρ could be (:func:`uvms_dyn.analysis.fits.fit_time_basis`);
* the floor swept over m and ω, and on the state basis of normalised angles
  (Note 2), which shows whether H depends on time or on the configuration;
* the eq. 5 decomposition over the window: which physical term dominates H.

:func:`analyse` computes all of it for a run. Its output is written by
:mod:`uvms_dyn.analysis.output` (``bounds.json`` and the figures of
:mod:`uvms_dyn.analysis.figures`) and summarised by :mod:`uvms_dyn.analysis.summary`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvms_dyn.analysis import fits
from uvms_dyn.analysis.controller import controller_basis
from uvms_dyn.analysis.lyapunov import FAT_CONTROLLERS, LyapunovTrace, lyapunov
from uvms_dyn.analysis.uncertainty import GROUPS, TERM_NAMES, TERMS, Decomposition, decompose
from uvms_dyn.errors import InputError
from uvms_dyn.experiment.record import jsonable

DEFAULT_ORDERS = tuple(range(1, 13))
"""Orders m of the best-fit sweep."""

DEFAULT_OMEGAS = (math.pi / 100.0, 2.0 * math.pi / 100.0, 0.1, 0.2, 0.5, 1.0)
"""Basis frequencies ω [rad/s] of the sweep: half and once the eq. 32 frequency 2π/100, the
paper's 0.2, and neighbours. The controller's own ω is added when it is not among them."""

TRANSIENT_FRACTION = 0.25
"""Default transient, as a fraction of the run, when the scenario's metric window starts at 0."""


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
    mask = fits.window_mask(t, window)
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
            (``own``, ``all``; :data:`uvms_dyn.fits.STATE_INPUTS`).
        decomposition: The eq. 5 split of the whole run.
        t: Sample times of the run [s], shape (N,).
        H_hat: The controller's Ĥ, shape (N, n) (NaN when it has none).
        rho_hat: The controller's ρ̂, shape (N, n) (NaN when it has none).
        lyapunov: V of eq. 21 over the window for the FAT controllers
            (:mod:`uvms_dyn.analysis.lyapunov`), else None.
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
    floor: fits.BestFit | None
    time_sweep: fits.FitSweep
    state_sweeps: Mapping[str, fits.FitSweep]
    decomposition: Decomposition
    t: np.ndarray
    H_hat: np.ndarray
    rho_hat: np.ndarray
    lyapunov: LyapunovTrace | None = None

    def windowed_H_true(self) -> np.ndarray:
        """H_true over the window, shape (N_w, n): what the best fits approximate."""
        return self.decomposition.select(*self.window).H_true

    def rms_H_true(self) -> np.ndarray:
        """RMS of H_true over the window [V], shape (n,)."""
        return np.sqrt(np.mean(self.windowed_H_true() ** 2, axis=0))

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
        data: dict[str, Any] = {
            "scenario": self.scenario,
            "controller": self.controller,
            "preset": self.preset,
            "status": self.status,
            "joints": list(self.joints),
            "units": "V = deg/s^2 (eq. 4); times in s; omega in rad/s",
            "transient_s": self.transient,
            "window_s": list(self.window),
            "rms_H_true": self.rms_H_true(),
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
            "lyapunov": None
            if self.lyapunov is None
            else {
                "definition": "V of eq. 21; P* = best fit of H_true on the controller's basis "
                "over the window, rho* = its peak |eps_m| (docs/calibration.md)",
                "P_star": self.lyapunov.P_star,
                "rho_star": self.lyapunov.rho_star,
                **self.lyapunov.rises(),
            },
        }
        return jsonable(data)


def _sweep_dict(sweep: fits.FitSweep) -> dict[str, Any]:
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
    mask = fits.window_mask(t, window)
    has_estimates = bool(np.isfinite(H_hat[mask]).all() and np.isfinite(rho_hat[mask]).all())
    online = bound_statistics(t, H_true, H_hat, rho_hat, window) if has_estimates else None
    floor = None if basis is None else fits.fit_time_basis(t, H_true, *basis, window)
    eta, eta_dot = np.asarray(record.eta, dtype=float), np.asarray(record.eta_dot, dtype=float)
    trace = None
    if basis is not None and record.controller in FAT_CONTROLLERS:
        trace = lyapunov(record, H_true, window, basis)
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
        time_sweep=fits.sweep_time_basis(t, H_true, orders, omega_list, window),
        state_sweeps={
            inputs: fits.sweep_state_basis(t, eta, H_true, orders, window, inputs, eta_dot)
            for inputs in fits.STATE_INPUTS
        },
        decomposition=decomposition,
        t=t,
        H_hat=H_hat,
        rho_hat=rho_hat,
        lyapunov=trace,
    )
