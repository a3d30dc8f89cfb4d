"""The controller protocol and the shared sampling/saturation logic.

A controller is built from its parameter dataclass, the joint count n and its
sample period Ts, and is then called once per sample:

    U = controller(t, eta, eta_dot, ref)

* ``t``: sample time [s]; successive calls must be exactly Ts apart (the
  controller integrates its own states with step Ts and checks the spacing;
  :meth:`Controller.reset` starts a new run at any time).
* ``eta``, ``eta_dot``: measured paper joint angles [deg] and rates [deg/s], shape (n,).
* ``ref``: a :class:`Reference` with η_d [deg], η̇_d [deg/s], η̈_d [deg/s²], each shape (n,).
* ``U``: the control voltage [V], shape (n,), saturated to ±u_max.

After each call ``controller.diagnostics`` is a :class:`Diagnostics` record of
that sample. Its estimate fields (``s``, ``H_hat``, ``rho_hat``, ``P_hat``)
are arrays for the controllers that have the quantity and ``None`` for those
that do not; the class attribute ``diagnostic_fields`` names the ones a
controller provides, so a logger can allocate columns (and write NaN for the
rest) before the first call. Provided fields are always finite.

Conventions shared by all controllers: tracking errors e = η_d − η and
ė = η̇_d − η̇ (eq. 13b); the first call after construction or ``reset()`` uses
the initial states without integrating (z(0) = 0, P̂(0) = 0, ...); later calls
advance the states by one step Ts. Anti-windup, where a controller has
integrators, uses the saturation of the previous sample (``Diagnostics.saturation``).

The fast path. A controller whose law is one of the compiled kernels of
:mod:`uvms_control.laws` (``pid``, ``smc``, ``asmc_pid_fat``, ``fat_zirkohi``,
``computed_torque``) returns it from :attr:`ControllerBase.compiled_law`; every other
controller (a user's) returns None and is called per sample. A compiled closed loop runs
:func:`~uvms_control.laws.law_step` on the law's arrays for a chunk of samples (the
controller's own states advance in place), saturates as :meth:`ControllerBase.__call__`
does, and then calls :meth:`ControllerBase.synchronise` with the chunk's last sample, after
which the object is exactly as if it had been called at every sample.

Controllers are found by name in :mod:`uvms_control.registry`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from uvms_dyn.errors import ControllerError, InputError
from uvms_dyn.validate import positive, vector

from .laws import CompiledLaw, law_step
from .params import ControllerParams

SAMPLE_TIME_TOLERANCE = 1e-6
"""Allowed relative deviation of a sample's time step from Ts (a controller's call; the
Lyapunov replay of a record, :mod:`uvms_dyn.analysis.lyapunov`)."""


def checked_sample_time(
    name: str, t: Any, previous: float | None, period: float, label: str = "period"
) -> float:
    """A sample's time, checked to be one period after the previous sample's.

    Args:
        name: The controller's name (the first word of an error).
        t: The sample time [s].
        previous: The previous sample's time [s], or None on a first sample (any t).
        period: The controller's sample period [s].
        label: The period's name in the message (``Ts`` for the joint controllers).

    Returns:
        t as a float.

    Raises:
        InputError: t is not a finite number.
        ControllerError: t is not ``period`` after ``previous`` (relative tolerance 1e-6).
    """
    if isinstance(t, bool) or not isinstance(t, int | float | np.integer | np.floating):
        raise InputError(f"{name}: t must be a number [s], got {t!r}")
    t = float(t)
    if not math.isfinite(t):
        raise InputError(f"{name}: t = {t}, expected a finite time [s]")
    if previous is not None:
        step = t - previous
        if abs(step - period) > SAMPLE_TIME_TOLERANCE * period:
            raise ControllerError(
                f"{name}: called at t = {t!r} s after t = {previous!r} s "
                f"(step {step!r} s); this controller integrates its states with "
                f"{label} = {period!r} s and must be called every {label} (call reset() to "
                "start over)"
            )
    return t


class Reference(NamedTuple):
    """The desired joint trajectory at one sample.

    Attributes:
        eta_d: Desired paper angles η_d [deg], shape (n,).
        eta_d_dot: Desired rates η̇_d [deg/s], shape (n,).
        eta_d_ddot: Desired accelerations η̈_d [deg/s²], shape (n,).
    """

    eta_d: np.ndarray
    eta_d_dot: np.ndarray
    eta_d_ddot: np.ndarray


class Estimates(NamedTuple):
    """The internal quantities a controller reports for one sample (None: not provided).

    Attributes:
        s: Sliding variable, shape (n,); unit of the controller's surface.
        H_hat: Estimate Ĥ of the lumped uncertainty H of eq. 4 [V], shape (n,).
        rho_hat: Error-bound estimate ρ̂ (or a fixed bound), shape (n,).
        P_hat: Legendre coefficients P̂, shape (m+1, n), column i for joint i.
    """

    s: np.ndarray | None = None
    H_hat: np.ndarray | None = None
    rho_hat: np.ndarray | None = None
    P_hat: np.ndarray | None = None


NO_ESTIMATES = Estimates()


class Diagnostics(NamedTuple):
    """What a controller computed at its latest sample (fresh arrays; safe to keep).

    Attributes:
        u_unsaturated: Control voltage before saturation [V], shape (n,).
        saturation: Per joint −1 / 0 / +1 when U was clipped at −u_max / not
            clipped / clipped at +u_max, shape (n,), float.
        s: See :class:`Estimates`; None when the controller has no such quantity.
        H_hat: See :class:`Estimates`.
        rho_hat: See :class:`Estimates`.
        P_hat: See :class:`Estimates`.
    """

    u_unsaturated: np.ndarray
    saturation: np.ndarray
    s: np.ndarray | None
    H_hat: np.ndarray | None
    rho_hat: np.ndarray | None
    P_hat: np.ndarray | None


@runtime_checkable
class Controller(Protocol):
    """What the simulator relies on (see the module docstring for units and shapes)."""

    name: ClassVar[str]
    diagnostic_fields: ClassVar[frozenset[str]]
    n: int
    Ts: float
    params: ControllerParams
    diagnostics: Diagnostics | None

    def reset(self) -> None:
        """Restore the initial state (as right after construction)."""

    def __call__(
        self, t: float, eta: np.ndarray, eta_dot: np.ndarray, ref: Reference
    ) -> np.ndarray:
        """Return the saturated control voltage U [V], shape (n,), for one sample."""
        ...


class ControllerBase(ABC):
    """Shared implementation: input checks, sample timing, saturation, diagnostics.

    Subclasses set ``name``, ``Params`` and ``diagnostic_fields``, resolve their
    parameters in ``__init__`` (after calling this one), reset their own states in
    :meth:`_reset_states` and compute the unsaturated voltage in :meth:`_control`.

    Args:
        params: The controller's parameter dataclass instance.
        n: Number of controlled joints (>= 1).
        Ts: Sample period [s] (> 0).

    Raises:
        ControllerError: ``params`` of the wrong type, n < 1, bad Ts, or a
            per-joint parameter of the wrong length.
    """

    name: ClassVar[str] = "controller"
    Params: ClassVar[type[ControllerParams]] = ControllerParams
    diagnostic_fields: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, params: ControllerParams, n: int, Ts: float):
        if not isinstance(params, self.Params):
            raise ControllerError(
                f"{self.name}: params must be a {self.Params.__name__}, got {type(params).__name__}"
            )
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ControllerError(
                f"{self.name}: n (joint count) must be an integer >= 1, got {n!r}"
            )
        try:
            self.Ts = positive("Ts", Ts)
        except (InputError, TypeError, ValueError):
            raise ControllerError(
                f"{self.name}: Ts (sample period) must be a number > 0 [s], got {Ts!r}"
            ) from None
        self.params = params
        self.n = int(n)
        self.u_max = params.joint_values("u_max", self.n)
        self._u_min = -self.u_max
        self._shape = (self.n,)
        self._t_previous: float | None = None
        self._saturation = np.zeros(self.n)
        self.diagnostics: Diagnostics | None = None

    def reset(self) -> None:
        """Restore the initial state: the next call is a first call again.

        A compiled law's ``state`` array is refilled in place (the same array).
        """
        self._t_previous = None
        self._saturation = np.zeros(self.n)
        self.diagnostics = None
        self._reset_states()

    @property
    def compiled_law(self) -> CompiledLaw | None:
        """The controller's law in compiled form, or None (then it runs only per sample).

        The arrays are the controller's own: :func:`~uvms_control.laws.law_step` on them
        advances this controller's states, and :meth:`reset` refills ``state`` in place,
        so a :class:`~uvms_control.laws.CompiledLaw` fetched once stays valid. After
        running the law outside :meth:`__call__`, call :meth:`synchronise`.
        """
        return None

    def synchronise(
        self,
        t: float,
        saturation: Any,
        u_unsaturated: Any,
        s: Any,
        H_hat: Any,
        rho_hat: Any,
    ) -> None:
        """Catch the object up after a compiled loop ran :attr:`compiled_law` up to time t.

        The loop has advanced the states in place; this sets what :meth:`__call__`
        would have set at its last sample: the time of the last call (so the next call
        must come at t + Ts), the saturation signs for the next sample's anti-windup and
        :attr:`diagnostics` (with P̂ from the states where the controller has it). The
        arguments are copied.

        Args:
            t: Time of the last sample the loop ran [s].
            saturation: That sample's saturation signs (−1, 0, +1), shape (n,).
            u_unsaturated: That sample's unsaturated voltage [V], shape (n,).
            s: ``law_step``'s ``s`` output of that sample, shape (n,).
            H_hat: Its ``H_hat`` output, shape (n,).
            rho_hat: Its ``rho_hat`` output, shape (n,). Outputs the controller does not
                provide (NaN from the kernel) are ignored.

        Raises:
            ControllerError: The controller has no compiled law.
            InputError: A wrong shape, a non-finite value where the controller provides
                the quantity, or a saturation entry other than −1, 0, +1.
        """
        if self.compiled_law is None:
            raise ControllerError(
                f"{self.name}: has no compiled law to synchronise; call it at every sample"
            )
        if isinstance(t, bool) or not isinstance(t, int | float | np.integer | np.floating):
            raise InputError(f"{self.name}: synchronise: t must be a number [s], got {t!r}")
        if not math.isfinite(t):
            raise InputError(f"{self.name}: synchronise: t = {t}, expected a finite time [s]")
        saturation = vector(f"{self.name}: synchronise: saturation", saturation, self.n).copy()
        if not np.all((saturation == -1.0) | (saturation == 0.0) | (saturation == 1.0)):
            raise InputError(
                f"{self.name}: synchronise: saturation = {saturation.tolist()}, "
                f"expected entries -1, 0 or +1"
            )
        u_unsaturated = vector(f"{self.name}: synchronise: u_unsaturated", u_unsaturated, self.n)
        provided = {}
        for label, value in (("s", s), ("H_hat", H_hat), ("rho_hat", rho_hat)):
            if label in self.diagnostic_fields:
                provided[label] = vector(f"{self.name}: synchronise: {label}", value, self.n).copy()
            else:
                provided[label] = None
        estimates = self._estimates(provided["s"], provided["H_hat"], provided["rho_hat"])
        self._t_previous = float(t)
        self._saturation = saturation
        self.diagnostics = Diagnostics(u_unsaturated.copy(), saturation, *estimates)

    @property
    def _first_sample(self) -> bool:
        """True during the first call after construction or reset()."""
        return self._t_previous is None

    def __call__(self, t: float, eta: Any, eta_dot: Any, ref: Reference) -> np.ndarray:
        """Compute the control voltage for one sample.

        Args:
            t: Sample time [s]; Ts after the previous call (any value on a first call).
            eta: Measured paper angles η [deg], shape (n,).
            eta_dot: Measured paper rates η̇ [deg/s], shape (n,).
            ref: Desired trajectory at t.

        Returns:
            U [V], shape (n,), within ±u_max (a new array).

        Raises:
            InputError: An argument has the wrong shape or a non-finite entry.
            ControllerError: ``t`` is not one sample period after the previous call.
        """
        t = self._checked_time(t)
        try:
            eta_d, eta_d_dot, eta_d_ddot = ref
        except (TypeError, ValueError):
            raise InputError(
                f"{self.name}: ref must be a Reference(eta_d, eta_d_dot, eta_d_ddot), got {ref!r}"
            ) from None
        eta = self._vector("eta", eta)
        eta_dot = self._vector("eta_dot", eta_dot)
        eta_d = self._vector("ref.eta_d", eta_d)
        eta_d_dot = self._vector("ref.eta_d_dot", eta_d_dot)
        eta_d_ddot = self._vector("ref.eta_d_ddot", eta_d_ddot)
        e = eta_d - eta
        e_dot = eta_d_dot - eta_dot
        # One cheap finiteness test (a NaN or inf in any input reaches e, ė or η̈_d);
        # the culprit is named only on failure.
        if not math.isfinite(e.dot(e) + e_dot.dot(e_dot) + eta_d_ddot.dot(eta_d_ddot)):
            self._name_non_finite(eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot)
        u_unsaturated, estimates = self._control(t, e, e_dot, eta_d_ddot, eta, eta_dot)
        if not math.isfinite(u_unsaturated.dot(u_unsaturated)):
            raise ControllerError(
                f"{self.name}: the control law gave a non-finite voltage {u_unsaturated.tolist()} "
                f"at t = {t!r} s; its states diverged (call reset())"
            )
        u = np.minimum(np.maximum(u_unsaturated, self._u_min), self.u_max)
        saturation = np.sign(u_unsaturated - u)
        self._saturation = saturation
        self._t_previous = t
        self.diagnostics = Diagnostics(u_unsaturated, saturation, *estimates)
        return u

    def _reset_states(self) -> None:  # noqa: B027 - controllers without states need nothing
        """Reset the subclass's own states (integrators, estimates)."""

    def _estimates(
        self, s: np.ndarray | None, H_hat: np.ndarray | None, rho_hat: np.ndarray | None
    ) -> Estimates:
        """The sample's :class:`Estimates`, the fields named in ``diagnostic_fields``.

        P̂ is a copy of the controller's ``P_hat`` attribute.
        """
        fields = self.diagnostic_fields
        return Estimates(
            s=s if "s" in fields else None,
            H_hat=H_hat if "H_hat" in fields else None,
            rho_hat=rho_hat if "rho_hat" in fields else None,
            P_hat=self.P_hat.copy() if "P_hat" in fields else None,  # type: ignore[attr-defined]
        )

    @abstractmethod
    def _control(
        self,
        t: float,
        e: np.ndarray,
        e_dot: np.ndarray,
        eta_d_ddot: np.ndarray,
        eta: np.ndarray,
        eta_dot: np.ndarray,
    ) -> tuple[np.ndarray, Estimates]:
        """Advance the states and return (unsaturated U [V] shape (n,), estimates).

        ``self._first_sample`` tells whether this is the first call; ``self._saturation``
        holds the previous sample's saturation signs for anti-windup.
        """

    def _checked_time(self, t: Any) -> float:
        return checked_sample_time(self.name, t, self._t_previous, self.Ts, "Ts")

    def _vector(self, label: str, value: Any) -> np.ndarray:
        # float64, C-contiguous: the one signature of law_step (module laws)
        if (
            type(value) is np.ndarray
            and value.shape == self._shape
            and value.dtype == np.float64
            and value.flags.c_contiguous
        ):
            return value
        return np.ascontiguousarray(vector(f"{self.name}: {label}", value, self.n))

    def _name_non_finite(self, *arrays: np.ndarray) -> None:
        labels = ("eta", "eta_dot", "ref.eta_d", "ref.eta_d_dot", "ref.eta_d_ddot")
        for label, array in zip(labels, arrays, strict=True):
            vector(f"{self.name}: {label}", array, self.n)
        raise InputError(f"{self.name}: measurements or reference too large (|value| > 1e150)")


class CompiledLawController(ControllerBase):
    """A controller whose law is a compiled kernel of :mod:`uvms_control.laws`.

    The subclass packs its :class:`~uvms_control.laws.CompiledLaw` into ``self._law`` in
    ``__init__`` (its state attributes views into ``self._law.state``) and refills the
    state in place in :meth:`_reset_states`. Per-sample calls and compiled loops then run
    the same :func:`~uvms_control.laws.law_step`.
    """

    _law: CompiledLaw

    @property
    def compiled_law(self) -> CompiledLaw:
        """The law's code, packed constants and states (see :class:`ControllerBase`)."""
        return self._law

    def _control(self, t, e, e_dot, eta_d_ddot, eta, eta_dot):
        law, n = self._law, self.n
        u, s, H_hat, rho_hat = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        law_step(
            law.code, law.params, law.state, n, t, self._t_previous is None,
            e, e_dot, eta_d_ddot, self._saturation, u, s, H_hat, rho_hat,
        )  # fmt: skip
        return u, self._estimates(s, H_hat, rho_hat)
