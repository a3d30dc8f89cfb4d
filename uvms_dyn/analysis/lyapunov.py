"""The Lyapunov function V of eq. 21 along a run of a FAT controller, from its record.

Per controlled joint i (the proof's vector form, stacked over the joints; V = Σ_i V_i):

    V_i = ½ s_i² + ½ E_iᵀ P0_i E_i + ‖P*_i − P̂_i‖²/(2 λ1_i) + (ρ*_i − ρ̂_i)²/(2 λ2_i)

with E_i = [e_i, ė_i] the controller's errors (from the measured angles and rates), P0 its
Lyapunov matrix, P̂ its Legendre coefficients and ρ̂ its bound. The paper leaves the ideal
P* and ρ* undefined; here P* is the offline best fit of the true H on the controller's own
basis φ(sin ωt) over the analysis window (:func:`uvms_dyn.analysis.fits.fit_time_basis`) and
ρ* the peak |ε_m| of that fit, the smallest constant bound that holds there. A term with
λ = 0 (a fixed P̂ or ρ̂) is left out. For ``fat_zirkohi`` (a reconstruction) the function
is its own, V_i = ½ E_iᵀ P_i E_i + ‖p*_i − p̂_i‖²/(2 λ1_i): no s, a fixed ρ0.

P̂ is not in the record (it would add (N, m+1, n) numbers); it is **replayed**: the
controller is rebuilt from the record's parameters and its compiled law run at every sample
on the recorded measurements and reference, as calls once per sample would, which
reproduces its states exactly (the law is deterministic and sees nothing else). The replay
is checked against the recorded U, s, Ĥ and ρ̂ sample by sample, so a record the replay
cannot reproduce is refused.

The paper's proof claims V̇ <= −½EᵀQE <= 0. Along a sampled run V is evaluated at the
controller samples; :class:`LyapunovTrace` reports the fraction of samples at which V rises
(V_k > V_{k−1}) and by how much.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from uvms_control import make_controller
from uvms_control.base import SAMPLE_TIME_TOLERANCE
from uvms_control.laws import ASMC_STATE, FAT_STATE, law_along

from uvms_dyn.analysis import fits
from uvms_dyn.analysis.controller import controller_params
from uvms_dyn.errors import RunRecordError

REPLAY_TOLERANCE = 1e-9
"""Largest |replayed − recorded| of U [V], s, Ĥ [V] and ρ̂ accepted (relative to 1 + |value|)."""
FAT_CONTROLLERS = ("asmc_pid_fat", "fat_zirkohi")
"""The controllers whose V this module knows."""
STATE_LAYOUTS = {"asmc_pid_fat": ASMC_STATE, "fat_zirkohi": FAT_STATE}
"""Each FAT controller's packed law state (:mod:`uvms_control.laws`), where its P̂ is."""


@dataclass(frozen=True)
class Replay:
    """The controller's states at every sample of a run, replayed from its record.

    Attributes:
        P_hat: Legendre coefficients P̂, shape (N, m+1, n).
        rho_hat: Bound ρ̂ (the fixed ρ0 for ``fat_zirkohi``), shape (N, n).
        s: Sliding variable s (γ for ``fat_zirkohi``), shape (N, n).
        error: e and ė [deg, deg/s] the controller saw, shape (N, 2, n).
        P0: Lyapunov matrix per joint, shape (n, 2, 2).
        lambda1: λ1 per joint, shape (n,).
        lambda2: λ2 per joint, shape (n,) (0 for ``fat_zirkohi``).
    """

    P_hat: np.ndarray
    rho_hat: np.ndarray
    s: np.ndarray
    error: np.ndarray
    P0: np.ndarray
    lambda1: np.ndarray
    lambda2: np.ndarray


@dataclass(frozen=True)
class LyapunovTrace:
    """V of eq. 21 over a window, and how often and how much it rises.

    Attributes:
        controller: The controller.
        window: (start, end) [s].
        t: Sample times of the window [s], shape (N_w,).
        V: Σ_i V_i, shape (N_w,).
        V_joint: V_i per joint, shape (N_w, n).
        terms: Term name → its sum over the joints, each (N_w,): ``s`` (½s²), ``E``
            (½EᵀP0E), ``P`` (the P̃ term), ``rho`` (the ρ̃ term; absent when λ2 = 0).
        P_star: P* per joint, shape (m+1, n).
        rho_star: ρ* per joint, shape (n,).
    """

    controller: str
    window: tuple[float, float]
    t: np.ndarray
    V: np.ndarray
    V_joint: np.ndarray
    terms: Mapping[str, np.ndarray]
    P_star: np.ndarray
    rho_star: np.ndarray

    def rises(self) -> dict[str, Any]:
        """Fraction of samples where V rises, the largest rises, the total rise; per joint too.

        ``largest_relative_rise`` is max_k (V_k − V_{k−1})/V_{k−1}; ``total_rise_over_start``
        is Σ_k max(0, V_k − V_{k−1})/V(start), the climbing V did over the window relative to
        where it began.
        """

        def stats(v: np.ndarray) -> dict[str, float]:
            dv = np.diff(v)
            up = dv > 0.0
            previous = v[:-1]
            with np.errstate(divide="ignore", invalid="ignore"):
                relative = np.where(previous > 0.0, dv / previous, np.inf)
            return {
                "fraction_rising": float(np.mean(up)),
                "largest_rise": float(dv.max(initial=0.0)),
                "largest_relative_rise": float(relative[up].max(initial=0.0)),
                "total_rise_over_start": float(np.sum(dv[up]) / v[0]) if v[0] > 0 else np.inf,
                "V_start": float(v[0]),
                "V_end": float(v[-1]),
            }

        per_joint = [stats(self.V_joint[:, i]) for i in range(self.V_joint.shape[1])]
        return {
            "total": stats(self.V),
            "per_joint": {key: [p[key] for p in per_joint] for key in per_joint[0]},
            "terms_mean": {name: float(np.mean(value)) for name, value in self.terms.items()},
        }


def controller_of(record: Any) -> Any:
    """The run's controller, rebuilt from its record (preset and overrides, Ts).

    Raises:
        RunRecordError: the parameters cannot be rebuilt, or the controller has no FAT.
    """
    if record.controller not in FAT_CONTROLLERS:
        raise RunRecordError(
            f"{record.path or 'run record'}: V of eq. 21 is defined for {FAT_CONTROLLERS}, "
            f"not {record.controller!r}"
        )
    params = controller_params(record)
    period = float(record.scenario["simulation"]["control_period"])
    n = len(record.controlled_joints)
    return make_controller(record.controller, n, period, None, **_overrides(params))


def _overrides(params: Any) -> dict[str, Any]:
    return {name: getattr(params, name) for name in params.names()}


def replay(record: Any) -> Replay:
    """The rebuilt controller's law at every sample of the record; its states (module docstring).

    The law runs compiled over the whole record (:func:`uvms_control.laws.law_along`: the same
    :func:`~uvms_control.laws.law_step`, saturation and anti-windup as calling the controller
    once per sample).

    Raises:
        RunRecordError: not a FAT controller, samples not one control period apart, or the
            replay departs from the recorded U, s, Ĥ or ρ̂ (the message names the sample and
            the quantity).
    """
    ctrl = controller_of(record)
    where = record.path or "run record"
    t = np.ascontiguousarray(record.t, dtype=float)
    steps = np.diff(t)
    uneven = np.flatnonzero(np.abs(steps - ctrl.Ts) > SAMPLE_TIME_TOLERANCE * ctrl.Ts)
    if uneven.size:
        k = int(uneven[0]) + 1
        raise RunRecordError(
            f"{where}: sample {k} (t = {t[k]:g} s) is {steps[k - 1]:g} s after the one before, "
            f"not the control period {ctrl.Ts:g} s: the controller cannot be replayed"
        )
    N, n = record.U.shape
    law = ctrl.compiled_law
    error = np.empty((N, 2, n))
    error[:, 0] = record.eta_des - record.eta_measured
    error[:, 1] = record.eta_des_dot - record.eta_dot_measured
    replayed = {name: np.empty((N, n)) for name in ("U", "s", "H_hat", "rho_hat")}
    states = np.empty((N, law.state.size))
    law_along(
        law.code, law.params, law.state, n, t, np.ascontiguousarray(error[:, 0]),
        np.ascontiguousarray(error[:, 1]), np.ascontiguousarray(record.eta_des_ddot, dtype=float),
        np.ascontiguousarray(ctrl.u_max, dtype=float), replayed["U"], replayed["s"],
        replayed["H_hat"], replayed["rho_hat"], states,
    )  # fmt: skip
    for name, value in replayed.items():
        recorded = np.asarray(getattr(record, name), dtype=float)
        agrees = np.abs(value - recorded) <= REPLAY_TOLERANCE * (1.0 + np.abs(recorded))
        departs = np.flatnonzero(~agrees.all(axis=1))
        if departs.size:
            k = int(departs[0])
            raise RunRecordError(
                f"{where}: the replayed controller departs from the record at sample {k} "
                f"(t = {t[k]:g} s) in {name}: {value[k].tolist()} vs {recorded[k].tolist()}"
            )
    m1 = ctrl.P_hat.shape[0]
    start, stop = STATE_LAYOUTS[record.controller].offsets(n, m1 - 1)["P_hat"]
    P_hat = states[:, start:stop].reshape(N, m1, n)
    lambda1 = ctrl.params.joint_values("lambda1", n)
    lambda2 = (
        ctrl.params.joint_values("lambda2", n) if hasattr(ctrl.params, "lambda2") else np.zeros(n)
    )
    return Replay(P_hat, replayed["rho_hat"], replayed["s"], error, np.asarray(ctrl.P0),
                  lambda1, lambda2)  # fmt: skip


def lyapunov(
    record: Any,
    H_true: np.ndarray,
    window: tuple[float, float],
    basis: tuple[int, float],
    states: Replay | None = None,
) -> LyapunovTrace:
    """V of eq. 21 over ``window`` (module docstring).

    Args:
        record: The run record of a FAT controller.
        H_true: The true H [V], shape (N, n) (the record's, or the decomposition's).
        window: (start, end) [s] of the best fit and of V.
        basis: The controller's (m, ω [rad/s]).
        states: A replay of the record (default: replayed here).

    Raises:
        RunRecordError: as :func:`replay`.
        InputError: a window outside the record.
    """
    states = replay(record) if states is None else states
    t = np.asarray(record.t, dtype=float)
    fit = fits.fit_time_basis(t, H_true, basis[0], basis[1], window)
    P_star, rho_star = fit.coefficients, fit.peak
    mask = fits.window_mask(t, window)
    E = states.error[mask]
    quadratic = 0.5 * np.einsum("kan,nab,kbn->kn", E, states.P0, E)
    terms = {"E": quadratic}
    if record.controller == "asmc_pid_fat":
        terms["s"] = 0.5 * states.s[mask] ** 2
    with np.errstate(divide="ignore"):
        weight1 = np.where(states.lambda1 > 0.0, 0.5 / states.lambda1, 0.0)
        weight2 = np.where(states.lambda2 > 0.0, 0.5 / states.lambda2, 0.0)
    terms["P"] = weight1 * np.sum((P_star[None] - states.P_hat[mask]) ** 2, axis=1)
    if np.any(states.lambda2 > 0.0):
        terms["rho"] = weight2 * (rho_star[None] - states.rho_hat[mask]) ** 2
    V_joint = sum(terms.values())
    return LyapunovTrace(
        controller=str(record.controller),
        window=(float(t[mask][0]), float(t[mask][-1])),
        t=t[mask],
        V=V_joint.sum(axis=1),
        V_joint=V_joint,
        terms={name: value.sum(axis=1) for name, value in terms.items()},
        P_star=P_star,
        rho_star=rho_star,
    )
