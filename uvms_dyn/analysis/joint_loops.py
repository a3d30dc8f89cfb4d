"""The linearized sampled loop of a scenario and each joint loop's gain and phase margins.

The loop as the simulator runs it (:mod:`uvms_dyn.experiment.loop`), linearized at an
:class:`~uvms_dyn.analysis.operating_point.OperatingPoint`:

    controller (discrete, Ts)  →  ZOH  →  dead time  →  actuated plant  →  sample η, η̇

* the plant: :meth:`ActuatedPlant.linearize <uvms_dyn.plant.actuated.ActuatedPlant.linearize>`
  at the point (continuous A, B), its outputs in the paper's units, η = sign·degrees(q) and
  η̇ = sign·degrees(q̇) of every joint, its inputs sign·U (:func:`plant_body`);
* joint j's dead time T_d,j = d·Ts + r (d whole samples, 0 <= r < Ts) at its input: the
  fraction r as the (N, N) Padé approximant of ``control.pade``, N = :data:`PADE_ORDER` = 8
  (:func:`pade_system`), before the plant; the d whole samples as the exact shift z^(−d) after
  the hold (:func:`sample_shift`: a held command delayed by whole samples is the delayed samples,
  held). The approximant is an all-pass of unit gain whose phase differs from e^(−jωT)'s by
  7e-6° at ωT = 5, 0.26° at ωT = 10 and 35° at ωT = 15.7 (N = 5: 0.15°, 37°, 135°); for a
  fraction of a sample ωr < π up to π/Ts, where it errs by less than 1e-6°.
  ``whole_samples=False`` puts the approximant on the whole T_d: on the pool arm's wrist
  (T_d = 0.23 s, Ts = 1 ms) it is then 136° off at the loop's gain crossover, and where it is
  accurate at a crossover the hold still folds onto it the frequencies ω + 2πk/Ts where it is
  not (an integrator behind one sample of dead time: 0.19 dB of gain margin,
  tests/test_linearize.py). :class:`JointMargins` states the approximant's error at the two
  frequencies its margins are read at;
* plant and delays sampled together at the controller period with a zero-order hold
  (``control.sample_system(..., method="zoh")``), which is what the held command does;
* the controlled joints' law: ``asmc_pid_fat`` linearized (:mod:`uvms_dyn.analysis.linear_law`)
  on e = −δη, ė = −δη̇; the held joints' proportional hold δU = −gain·δη (``[hold]``).

Joint loops. Joint i's loop is broken at its command with the other joints' commands held at
the point (each joint has its own controller; the loop with every joint closed is judged by its
poles, below). L_i(z) is the return ratio (negative feedback: the loop closes as 1 + L_i). Its
gain margin comes from the stability boundaries of 1 + κ·L_i in the gain κ:
``control.stability_margins`` (``returnall``, on the frequency response from 1e-3 rad/s to π/Ts)
gives 1/|L_i| at every −180° crossing; there the closed loop's poles are tested on both sides
and the boundary refined by bisection (:func:`siso_margins`). A stable loop's gain margin is the
first boundary above κ = 1 (positive dB: how much more gain it takes to destabilize it); an
unstable loop's is minus the distance to the nearest boundary beyond which it closes stably
(negative dB: by how much its gain must change, down for every loop of the study); −inf when no
gain stabilizes it. The phase margin is ``stability_margins``' (at the gain crossover with the
smallest |margin|; nan when |L_i| > 1 up to π/Ts, inf when |L_i| < 1 throughout). The loops
are of type 3 (the joint angle, z and Ĥ integrate), so a stable one is conditionally stable:
too little gain destabilizes it too; that lower margin is not reported. A joint whose valve sits
in its deadband at the point has zero command slope, so its loop is open (L_i = 0, infinite
margins); one whose actuator cannot deliver the point's torque (the command at ±U_max) has no
small-signal loop there (nan margins).

The other joints, their commands held, drift in the linear model (their angles integrate, and
gravity and buoyancy make some of them slightly unstable, growing at up to 0.012 1/s on the
shipped arm): poles on or outside the unit circle within :data:`SLOW_GROWTH`·Ts of z = 1 do not
count as unstable, in a joint loop as in the loop with every joint closed, which is stable when
its spectral radius is below 1 (:attr:`LoopMargins.stable`). Closing the other joints changes a
joint's margins little on the shipped arm: with the ``sim`` preset at t = 37.5 s, by 0–3.6 dB
and 0–12°.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from uvms_control.asmc_pid_fat import AsmcPidFat

from uvms_dyn.analysis.linear_law import LinearLaw, linear_law
from uvms_dyn.analysis.operating_point import OperatingPoint, operating_point
from uvms_dyn.experiment.scenario import Scenario
from uvms_dyn.plant.actuated import ActuatedPlant
from uvms_dyn.plant.linearize import import_control

PADE_ORDER = 8
"""Order N of the (N, N) Padé approximant of every dead time."""
WHOLE_TOLERANCE = 1e-9
"""A dead time within this many samples of a whole number of samples is taken as that number."""
FREQUENCIES = 3000
"""Points of the logarithmic frequency grid, 1e-3 rad/s to the Nyquist frequency π/Ts."""
BOUNDARY_BRACKET = 1.2
"""Factor on either side of a phase-crossover gain within which a stability boundary is sought."""
BISECTIONS = 40
"""Halvings (in log κ) of the bracket of a stability boundary: a relative accuracy of 1e-13."""
SLOW_GROWTH = 0.05
"""Rate [1/s] below which a slow closed-loop mode (a pole within SLOW_GROWTH·Ts of z = 1) does not
count as unstable (it doubles in 14 s or more): the open joints' drift, not a loop's oscillation."""


class JointMargins(NamedTuple):
    """The margins of one joint's loop at one operating point (module docstring).

    Attributes:
        joint: The joint's name.
        gain_margin_db: The gain margin [dB]: > 0 for a stable loop (inf: no boundary above),
            < 0 for an unstable one (−inf: no gain stabilizes it).
        phase_margin_deg: Phase margin [deg] (inf: |L| < 1 throughout; nan: |L| > 1 up to π/Ts).
        phase_crossover: Frequency of the gain margin's boundary [rad/s] (nan without one).
        gain_crossover: Frequency of the phase margin [rad/s] (nan without one).
        gain_pade_error_deg: Phase error of the joint's Padé approximant at phase_crossover
            [deg] (0 without dead time or frequency).
        phase_pade_error_deg: The same at gain_crossover [deg].
    """

    joint: str
    gain_margin_db: float
    phase_margin_deg: float
    phase_crossover: float
    gain_crossover: float
    gain_pade_error_deg: float
    phase_pade_error_deg: float

    @property
    def positive(self) -> bool:
        """Both margins > 0 (the loop has room in gain and in phase)."""
        return self.gain_margin_db > 0.0 and self.phase_margin_deg > 0.0


class LoopMargins(NamedTuple):
    """The linearized loop of a scenario at one operating point.

    Attributes:
        point: The operating point.
        law: The controlled joints' linear law there.
        joints: The margins of each controlled joint's loop, in ``arm.controlled`` order.
        spectral_radius: Largest |z| of the closed loop's poles, those on the unit circle or
            outside it that grow slower than :data:`SLOW_GROWTH` (the open joints' drift) left
            out.
        stable: spectral_radius < 1.
    """

    point: OperatingPoint
    law: LinearLaw
    joints: tuple[JointMargins, ...]
    spectral_radius: float
    stable: bool


def pade_phase_error(dead_time: float, order: int, omega: float) -> float:
    """|phase of Padé(T, N) at jω + ωT| [deg], wrapped into [0, 180]; 0 at a non-finite ω."""
    if dead_time == 0.0 or not math.isfinite(omega):
        return 0.0
    control = import_control()
    num, den = control.pade(dead_time, order)
    value = np.polyval(num, 1j * omega) / np.polyval(den, 1j * omega)
    error = (np.angle(value) + omega * dead_time + math.pi) % (2.0 * math.pi) - math.pi
    return abs(math.degrees(error))


def pade_system(dead_time: float, order: int = PADE_ORDER) -> Any:
    """e^(−sT) as the (N, N) Padé approximant of ``control.pade``, a SISO ``StateSpace``.

    The approximant of e^(−s) is realized once and its time scaled by T (A/T, B/T), which
    keeps the realization as well conditioned for T = 1e-5 s as for 1 s (the coefficients of
    ``pade(T, N)`` span T^N). T = 0 is the unit gain.
    """
    control = import_control()
    if dead_time == 0.0:
        return control.ss([], [], [], [[1.0]])
    unit = control.tf2ss(control.tf(*control.pade(1.0, order)))
    return control.ss(unit.A / dead_time, unit.B / dead_time, unit.C, unit.D)


def sample_shift(samples: int, period: float) -> Any:
    """z^(−d): a delay of d whole samples as a discrete SISO ``StateSpace`` (dt = period)."""
    control = import_control()
    if samples == 0:
        return control.ss([], [], [], [[1.0]], period)
    shift = np.eye(samples, k=-1)
    first, last = np.eye(samples)[:, :1], np.eye(samples)[-1:]
    return control.ss(shift, first, last, [[0.0]], period)


def split_delays(
    dead_times: np.ndarray, period: float, whole_samples: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """(d, r) of T_d = d·Ts + r per input: whole samples (int, shape (k,)), remainders [s].

    Without ``whole_samples`` d = 0 and r = T_d.
    """
    times = np.asarray(dead_times, dtype=float)
    if not whole_samples:
        return np.zeros(times.shape, dtype=int), times
    whole = np.floor(times / period + WHOLE_TOLERANCE).astype(int)
    rest = times - whole * period
    return whole, np.where(rest > WHOLE_TOLERANCE * period, rest, 0.0)


def sampled_with_delays(
    system: Any,
    dead_times: np.ndarray,
    period: float,
    order: int = PADE_ORDER,
    whole_samples: bool = True,
) -> Any:
    """A continuous system behind one dead time per input, sampled with a zero-order hold.

    Args:
        system: A continuous ``StateSpace`` with k inputs.
        dead_times: T_d of each input [s], shape (k,), >= 0.
        period: The sample period Ts [s].
        order: Padé order N.
        whole_samples: Split T_d = d·Ts + r (d whole, 0 <= r < Ts): z^(−d) exact after the
            hold, the Padé approximant for r only (module docstring). False: the Padé
            approximant of the whole T_d.

    Returns:
        The discrete ``StateSpace`` (dt = Ts) of ZOH → delays → system.
    """
    control = import_control()
    whole, rest = split_delays(dead_times, period, whole_samples)
    approximants = control.append(*(pade_system(float(r), order) for r in rest))
    sampled = control.sample_system(control.series(approximants, system), period, method="zoh")
    if not np.any(whole):
        return sampled
    shifts = control.append(*(sample_shift(int(d), period) for d in whole))
    return control.series(shifts, sampled)


def dead_times(plant: ActuatedPlant) -> np.ndarray:
    """T_d of every joint's actuator [s], shape (na,) (0 for the ``ideal`` model)."""
    return np.array([0.0 if p.model == "ideal" else p.dead_time for p in plant.actuators.params])


def plant_body(scenario: Scenario, plant: ActuatedPlant, point: OperatingPoint) -> Any:
    """The linearized plant in paper units, continuous: U [V] of every joint → [η, η̇].

    Returns:
        A ``StateSpace`` with na inputs (the controller's voltages, velocity order; the plant
        receives sign·U) and 2 na outputs: η [deg], then η̇ [deg/s], of every joint.
    """
    control = import_control()
    arm = scenario.arm.model
    sign = np.array([joint.angle_map.sign for joint in arm.joints], dtype=float)
    linear = plant.linearize(point.state, point.command, point.time)
    n = arm.nv
    outputs = np.zeros((2 * n, 3 * n))
    outputs[:n, :n] = np.diag(np.degrees(sign))
    outputs[n:, n : 2 * n] = np.diag(np.degrees(sign))
    return control.ss(linear.A, linear.B @ np.diag(sign), outputs, np.zeros((2 * n, n)))


def controller_system(scenario: Scenario, law: LinearLaw) -> Any:
    """The linear controller of every joint: [η, η̇] of all joints → U [V] of all joints.

    The controlled joints run ``law`` on e = −δη, ė = −δη̇; the held ones δU = −gain·δη.
    """
    control = import_control()
    arm = scenario.arm.model
    n, count = arm.nv, scenario.n
    pick = np.zeros((count, n))
    for i, name in enumerate(scenario.arm.controlled):
        pick[i, arm.joint_index(name)] = 1.0
    errors = -np.block([[pick, np.zeros_like(pick)], [np.zeros_like(pick), pick]])
    feedthrough = pick.T @ law.D @ errors
    for name in scenario.hold.angles:
        joint = arm.joint_index(name)
        feedthrough[joint, joint] -= scenario.hold.gain
    return control.ss(law.A, law.B @ errors, pick.T @ law.C, feedthrough, law.period)


def _spectral_radius(system: Any) -> float:
    """Largest |z| of a discrete system's poles, the slow drift (:data:`SLOW_GROWTH`) left out.

    The drift: poles on or outside the unit circle within SLOW_GROWTH·Ts of z = 1.
    """
    poles = np.linalg.eigvals(system.A)
    size = np.abs(poles)
    slow = (size >= 1.0 - 1e-9) & (np.abs(poles - 1.0) <= SLOW_GROWTH * system.dt)
    return float(size[~slow].max(initial=0.0))


def _closed_stable(loop: Any, gain: float) -> bool:
    """Whether 1 + gain·L closes stably (slow drift left out)."""
    control = import_control()
    return _spectral_radius(control.feedback(gain * loop, 1.0)) < 1.0


def _boundary(loop: Any, gain: float) -> tuple[float, bool] | None:
    """The gain κ near ``gain`` at which 1 + κL changes stability, and whether it is stable below.

    ``gain`` (1/|L| at a −180° crossing of the interpolated response) is bracketed by a factor
    :data:`BOUNDARY_BRACKET` on either side; where the closed loop's stability differs at the two
    ends, κ is refined by bisection in log κ on the poles themselves; else None.
    """
    low, high = gain / BOUNDARY_BRACKET, gain * BOUNDARY_BRACKET
    below = _closed_stable(loop, low)
    if below == _closed_stable(loop, high):
        return None
    for _ in range(BISECTIONS):
        middle = math.sqrt(low * high)
        if _closed_stable(loop, middle) == below:
            low = middle
        else:
            high = middle
    return math.sqrt(low * high), below


def siso_margins(
    name: str, loop: Any, dead_time: float = 0.0, order: int = PADE_ORDER, shift: int = 0
) -> JointMargins:
    """The margins of the SISO discrete loop z^(−shift)·L (negative feedback), module docstring.

    Args:
        name: The loop's name (a joint's).
        loop: A discrete SISO ``StateSpace`` L.
        dead_time: The part of the loop's dead time that the Padé approximant stands for [s]
            (for the stated error; 0 when the delay is whole samples).
        order: Its Padé order N.
        shift: A delay of whole samples d in the loop, kept out of L: it multiplies L's
            response by e^(−jωd·Ts) and joins its poles as z^(−d) (:func:`sample_shift`).
    """
    control = import_control()
    omega = np.logspace(-3.0, math.log10(math.pi / loop.dt), FREQUENCIES + 1)[:-1]
    values = np.asarray(loop(np.exp(1j * omega * loop.dt))) * np.exp(-1j * omega * loop.dt * shift)
    gains, phases, _, w_gains, w_phases, _ = control.stability_margins(
        control.frd(values, omega), returnall=True
    )
    whole = loop if shift == 0 else control.series(sample_shift(shift, loop.dt), loop)
    crossings = list(zip(np.asarray(gains, dtype=float), np.asarray(w_gains), strict=True))
    gain_db, w_gain = -math.inf, math.nan
    if _closed_stable(whole, 1.0):
        gain_db = math.inf
        # the first boundary above κ = 1: more gain destabilizes
        for gain, frequency in sorted(c for c in crossings if c[0] > 1.0):
            found = _boundary(whole, gain)
            if found is not None and found[1]:
                gain_db, w_gain = 20.0 * math.log10(found[0]), float(frequency)
                break
    else:
        # the boundary nearest to κ = 1 beyond which (away from 1) the loop closes stably
        for gain, frequency in sorted(crossings, key=lambda c: abs(math.log(c[0]))):
            found = _boundary(whole, gain)
            if found is not None and (found[0] < 1.0) == found[1]:
                gain_db, w_gain = -abs(20.0 * math.log10(found[0])), float(frequency)
                break
    if len(phases):
        nearest = int(np.argmin(np.abs(phases)))
        phase, w_phase = float(phases[nearest]), float(w_phases[nearest])
    else:  # no gain crossover below π/Ts: |L| < 1 throughout (inf) or > 1 throughout (nan)
        phase, w_phase = (math.inf if abs(values[-1]) < 1.0 else math.nan), math.nan
    return JointMargins(
        name, gain_db, phase, w_gain, w_phase,
        pade_phase_error(dead_time, order, w_gain), pade_phase_error(dead_time, order, w_phase),
    )  # fmt: skip


def joint_law(law: LinearLaw, i: int) -> Any:
    """Controlled joint i's part of the linear law: [e_i, ė_i] → δU_i, a discrete ``StateSpace``.

    With e = −δη, δU = law(−P δU): the joint's loop closes as 1 + law·P, so L = law·P.
    """
    control = import_control()
    n = law.C.shape[0]
    rows = [i, n + i]
    return control.ss(
        law.A[np.ix_(rows, rows)], law.B[np.ix_(rows, rows)], law.C[np.ix_([i], rows)],
        law.D[np.ix_([i], rows)], law.period,
    )  # fmt: skip


def loop_margins(
    scenario: Scenario,
    plant: ActuatedPlant,
    controller: AsmcPidFat,
    t: float,
    order: int = PADE_ORDER,
    whole_samples: bool = True,
) -> LoopMargins:
    """Each controlled joint's margins at the operating point of time t (module docstring).

    Args:
        scenario: A fixed-base scenario.
        plant: Its plant.
        controller: Its ``asmc_pid_fat`` controller (parameters, n, Ts; not called).
        t: Operating time t* [s].
        order: Padé order N of the dead times.
        whole_samples: As :func:`sampled_with_delays`.
    """
    control = import_control()
    point = operating_point(scenario, plant, t)
    law = linear_law(controller, t)
    body = plant_body(scenario, plant, point)
    arm, period = scenario.arm.model, law.period
    n = arm.nv
    whole, approximated = split_delays(dead_times(plant), period, whole_samples)
    joints = []
    for i, name in enumerate(scenario.arm.controlled):
        j = arm.joint_index(name)
        if not point.reachable[j]:
            joints.append(JointMargins(name, math.nan, math.nan, math.nan, math.nan, 0.0, 0.0))
            continue
        if point.deadband[j]:
            joints.append(JointMargins(name, math.inf, math.inf, math.nan, math.nan, 0.0, 0.0))
            continue
        # joint j's own loop: its command to its angle and rate, the others' commands held
        column = control.ss(body.A, body.B[:, [j]], body.C[[j, n + j]], body.D[[j, n + j]][:, [j]])
        sampled = sampled_with_delays(column, approximated[[j]], period, order, whole_samples=False)
        loop = control.series(sampled, joint_law(law, i))
        joints.append(siso_margins(name, loop, approximated[j], order, int(whole[j])))
    every = sampled_with_delays(body, dead_times(plant), period, order, whole_samples)
    opened = control.series(every, controller_system(scenario, law))
    radius = _spectral_radius(control.feedback(opened, np.eye(n), sign=1))
    return LoopMargins(point, law, tuple(joints), radius, radius < 1.0)
