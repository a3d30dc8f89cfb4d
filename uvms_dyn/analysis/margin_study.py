"""For which plants can the paper's literal law be stable? Linear margins, checked by runs.

The question: ``asmc_pid_fat`` with its ``paper`` preset (λ1 = 10, λ2 = 1, Q = 400·I, Section 4)
on the sinusoid of ``scenarios/paper_sine.toml``. Each case is that scenario with overrides
(an arm, a valve gain, a dead time). For a case:

* the prediction: every controlled joint's margins (:mod:`uvms_dyn.analysis.joint_loops`) at the
  operating points :data:`OPERATING_TIMES` of the reference; per joint the smallest gain and
  phase margins over the points where its actuator can deliver the torque. The case is
  ``positive`` when all are > 0, ``negative`` when one is not, ``saturated`` when no point is
  reachable (no small-signal loop). The gain margin also says how much slower the valve would
  have to be: the loop gain is proportional to the no-load speed K_v (∂τ/∂U = B_h·K_v/(U_max −
  U₀), the rest of the loop independent of it), so a negative margin of G dB is met by
  K_v·10^(G/20) (:attr:`CasePrediction.valve_factor`);
* the check: two runs of :data:`RUN_DURATION` s, the law as given and with its adaptation off
  (``lambda1 = lambda2 = 0``: P̂ and ρ̂ stay at 0, U = [kp·ė + ki·e + kd·η̈_d]/kd). The run is
  ``smooth`` when every controlled joint's voltage SD (``voltage_sd_V`` over the run) is within
  :data:`SMOOTH_RATIO` times that of the run with adaptation off, else it ``chatters``. The
  SD of the per-sample difference (SDDCV) and the fraction of samples at ±U_max are kept beside.

The valve-gain and dead-time grid (:func:`grid_cases`) scales every joint's K_v of the arm's URDF
by :data:`VALVE_FACTORS` and sets every joint's dead time to :data:`DEAD_TIMES`.
``benchmarks/margin_study.py`` runs the study and prints its table; docs/linearized_loop.md
holds the result.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from uvms_control import preset_params

from uvms_dyn import assets
from uvms_dyn.analysis.joint_loops import LoopMargins, loop_margins
from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.build import build_plant, make_controller_for
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import Scenario, load_scenario, with_duration
from uvms_dyn.metrics import saturated

SCENARIO = "paper_sine"
"""The scenario of every case."""
CONTROLLER = "asmc_pid_fat"
"""The law studied."""
OPERATING_TIMES = (0.0, 12.5, 25.0)
"""t* [s]: the reference at its peak rate, at 45° of its period, and at its turn (rest)."""
VALVE_FACTORS = (1.0, 0.5, 0.25)
"""Factors on every joint's no-load speed K_v; at 0.25 the neck still reaches the sinusoid's
peak rate of 0.055 rad/s (K_v = 0.0625 rad/s), below it no joint follows the reference."""
DEAD_TIMES = (0.0, 0.05, 0.2)
"""Every joint's dead time T_d [s] (the shipped arm's is 0.05 s, ``sine_lag``'s 0.2 s)."""
RUN_DURATION = 40.0
"""Duration [s] of each run of the check."""
SMOOTH_RATIO = 1.3
"""A run is smooth when its voltage SD is within this factor of the run with adaptation off."""
ADAPTATION_OFF = (
    f"controllers.options.{CONTROLLER}.lambda1=0",
    f"controllers.options.{CONTROLLER}.lambda2=0",
)
"""The overrides that switch the law's adaptation off (P̂ and ρ̂ stay at their zero start)."""


class Case(NamedTuple):
    """One plant (and preset) of the study.

    Attributes:
        label: What the case is, for the table.
        overrides: ``--set`` overrides of :data:`SCENARIO` (``KEY=VALUE``).
        preset: The controller's preset (``paper``: the literal law).
        arm: A shipped arm as ``uvms run --arm`` takes it (its URDF and overlay), or None for
            the scenario's.
    """

    label: str
    overrides: tuple[str, ...] = ()
    preset: str = "paper"
    arm: str | None = None

    def scenario(self, duration: float | None = None) -> Scenario:
        """The case's scenario, shortened to ``duration`` [s] when given."""
        arm = () if self.arm is None else tuple(assets.arm_overrides(self.arm))
        scenario = load_scenario(SCENARIO, (*arm, *self.overrides))
        return scenario if duration is None else with_duration(scenario, duration)

    def command(self, duration: float = RUN_DURATION) -> str:
        """The ``uvms run`` command line of the case's run (with adaptation on)."""
        words = [f"uvms run {SCENARIO} -c {CONTROLLER}@{self.preset} --duration {duration:g}"]
        words += [] if self.arm is None else [f"--arm {self.arm}"]
        words += [f"--set {o}" for o in self.overrides]
        return " ".join(words)


class CasePrediction(NamedTuple):
    """The linear prediction of one case.

    Attributes:
        loops: The loop at each operating time (:data:`OPERATING_TIMES`).
        gain_margin_db: Per controlled joint, the smallest gain margin over the reachable
            points [dB] (nan: none reachable), shape (n,).
        phase_margin_deg: Per joint, the smallest phase margin over them [deg], shape (n,)
            (nan: none reachable, or |L| > 1 up to π/Ts at one of them).
        verdict: ``positive``, ``negative`` or ``saturated`` (module docstring).
        valve_factor: 10^(min gain margin/20): the factor on K_v at which the worst loop
            reaches its boundary (> 1: room to spare; 0: no valve gain stabilizes it; nan:
            saturated).
        stable: Whether the loop with every joint closed is stable at every operating point
            where every controlled joint is reachable (False when there is none).
    """

    loops: tuple[LoopMargins, ...]
    gain_margin_db: np.ndarray
    phase_margin_deg: np.ndarray
    verdict: str
    valve_factor: float
    stable: bool


class CaseRun(NamedTuple):
    """The check of one case by two runs (module docstring).

    Attributes:
        voltage_sd: Per controlled joint, the voltage SD [V] of the run, shape (n,).
        voltage_sd_off: The same with adaptation off [V], shape (n,).
        sddcv: Per joint, the SD of the per-sample voltage difference [V], shape (n,).
        saturated: Per joint, the fraction of samples at ±U_max, shape (n,).
        status: The run's status (``completed`` or ``diverged: ...``).
    """

    voltage_sd: np.ndarray
    voltage_sd_off: np.ndarray
    sddcv: np.ndarray
    saturated: np.ndarray
    status: str

    @property
    def ratio(self) -> np.ndarray:
        """voltage_sd / voltage_sd_off per joint."""
        return self.voltage_sd / self.voltage_sd_off

    @property
    def smooth(self) -> bool:
        """Every joint's ratio within :data:`SMOOTH_RATIO` and the run completed."""
        return bool(np.all(self.ratio <= SMOOTH_RATIO)) and self.status == "completed"


def grid_cases(
    valve_factors: Sequence[float] = VALVE_FACTORS, dead_times: Sequence[float] = DEAD_TIMES
) -> list[Case]:
    """The valve-gain × dead-time grid on the shipped arm, one case per pair (factor outermost)."""
    arm = load_scenario(SCENARIO).arm.model
    cases = []
    for factor in valve_factors:
        speeds = tuple(
            f"actuator.{joint.name}.no_load_speed={factor * joint.actuator.no_load_speed:.12g}"
            for joint in arm.joints
        )
        for dead_time in dead_times:
            label = f"K_v × {factor:g}, T_d = {dead_time:g} s"
            cases.append(Case(label, (*speeds, f"actuator.dead_time={dead_time:g}")))
    return cases


def predict(case: Case, times: Sequence[float] = OPERATING_TIMES) -> CasePrediction:
    """The case's joint loops at the operating times and its verdict (module docstring)."""
    scenario = case.scenario()
    plant = build_plant(scenario)
    controller = make_controller_for(scenario, f"{CONTROLLER}@{case.preset}", plant)
    loops = tuple(loop_margins(scenario, plant, controller, t) for t in times)
    gains = np.array([[j.gain_margin_db for j in loop.joints] for loop in loops])
    phases = np.array([[j.phase_margin_deg for j in loop.joints] for loop in loops])
    columns = [scenario.arm.model.joint_index(name) for name in scenario.arm.controlled]
    reachable = np.array([loop.point.reachable[columns] for loop in loops])
    # the smallest over the reachable points; a nan phase margin (|L| > 1 throughout) stays nan
    gain = np.where(reachable, gains, np.inf).min(axis=0)
    phase = np.where(reachable, phases, np.inf).min(axis=0)
    none = ~reachable.any(axis=0)
    gain[none], phase[none] = math.nan, math.nan
    judged = ~none
    if none.all():
        verdict = "saturated"
    elif np.all(gain[judged] > 0.0) and np.all(phase[judged] > 0.0):
        verdict = "positive"
    else:
        verdict = "negative"
    worst = float(np.nanmin(gain)) if not none.all() else math.nan
    whole = [loop.stable for loop, row in zip(loops, reachable, strict=True) if row.all()]
    return CasePrediction(
        loops, gain, phase, verdict, 10.0 ** (worst / 20.0), bool(whole) and all(whole)
    )


def _voltages(scenario: Scenario, preset: str) -> tuple[np.ndarray, str]:
    """U [V] of every controller sample of a run, shape (N, n), and the run's status."""
    try:
        record = simulate(scenario, f"{CONTROLLER}@{preset}", progress=False)
    except SimulationDiverged as stopped:
        record = stopped.record
    return np.asarray(record.U), str(record.status)


def check(case: Case, duration: float = RUN_DURATION) -> CaseRun:
    """The case's two runs of ``duration`` seconds (module docstring)."""
    voltage, status = _voltages(case.scenario(duration), case.preset)
    off_case = case._replace(overrides=(*case.overrides, *ADAPTATION_OFF))
    voltage_off, _ = _voltages(off_case.scenario(duration), case.preset)
    limit = preset_params(CONTROLLER, case.preset).joint_values("u_max", voltage.shape[1])
    return CaseRun(
        voltage.std(axis=0), voltage_off.std(axis=0), np.diff(voltage, axis=0).std(axis=0),
        saturated(voltage, limit).mean(axis=0), status,
    )  # fmt: skip


def agrees(prediction: CasePrediction, run: CaseRun) -> bool | None:
    """Whether a positive margin came with a smooth run and a negative one with chatter.

    None for a saturated prediction (no small-signal loop to judge).
    """
    if prediction.verdict == "saturated":
        return None
    return (prediction.verdict == "positive") == run.smooth
