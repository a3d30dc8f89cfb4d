"""Toy evaluations with a known optimum, for the calibration tests (workers import them).

:func:`toy_evaluate` reads a calibration candidate like the simulation would (per-joint
actuator values, the sensor and the controller's λ1 from the overrides) and returns the
fitted metrics as exact products of powers of the parameters' ratios to :data:`OPTIMUM`: at
the optimum every metric equals the paper's, so the objective is 0 there and nowhere else
(the exponent matrix has full column rank). :func:`toy_joint_evaluate` adds the step tables:
a step scenario's overshoot depends on the step smoothing, its steady-state error on the
joint's own rate noise and the smoothing, whose optimum :data:`SMOOTHING` the file's family
lacks until its structural candidate ``prefilter`` adds it.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

from uvms_dyn.calibrate.evaluation import Candidate
from uvms_dyn.calibrate.objective import fitted_targets, step_targets
from uvms_dyn.campaign.engine import Evaluation

JOINTS = ("neck", "shoulder", "elbow", "wrist")
OPTIMUM = {
    "no_load_speed": (0.1, 0.15, 0.2, 0.12),
    "dead_time": (0.05, 0.1, 0.2, 0.08),
    "rate_noise": 0.3,
    "lambda1_scale": 1e-3,
}
PRINTED_LAMBDA1 = 10.0
EXPONENTS = {  # metric → exponents of (no-load speed, dead time, rate noise, λ1 scale)
    "mate": (1.0, 0.5, 0.0, 0.0),
    "sde": (0.5, -1.0, 0.0, 0.3),
    "lag_time": (0.2, 1.0, 0.0, 0.0),
    "sd": (-1.0, 0.0, 0.0, 1.0),
    "sddcv": (0.0, 0.0, 1.0, 0.5),
}


def _override(candidate: Candidate, key: str, default: float) -> float:
    for text in candidate.overrides:
        name, _, value = text.partition("=")
        if name == key:
            return float(json.loads(value))
    return default


SMOOTHING = 2.0
"""The toy's optimal step smoothing [s]; without the key a step counts as smoothed by 0.5 s."""
RATE_NOISE = (0.2, 0.3, 0.5, 0.4)
"""The toy joint fit's optimal rate noise per joint [deg/s]."""
STEP_EXPONENTS = {  # step metric → exponents of (dead time, rate noise, smoothing)
    "overshoot": (0.0, 0.0, -1.0),
    "steady_state_error": (0.0, 1.0, -0.5),
}


def _overrides(candidate: Candidate) -> dict[str, object]:
    return {
        name: json.loads(value)
        for name, _, value in (text.partition("=") for text in candidate.overrides)
    }


def toy_joint_evaluate(candidate: Candidate) -> Evaluation:
    """The toy metrics of the joint fit (module docstring): sinusoid or step by scenario."""
    overrides = _overrides(candidate)
    rates = overrides["sensor.rate_noise"]
    if candidate.scenario == "paper_sine":
        if "reference.smoothing" in overrides:
            return Evaluation({"status": "failed", "message": "no smoothing on a sinusoid"})
        scalar = [o for o in candidate.overrides if not o.startswith("sensor.rate_noise=")]
        optimal = f"sensor.rate_noise={OPTIMUM['rate_noise']}"
        row = dict(toy_evaluate(replace(candidate, overrides=(*scalar, optimal))).row)
        for index, joint in enumerate(JOINTS):  # the rate noise moves the sinusoid's SDDCV
            row[f"sddcv_{joint}"] *= rates[index] / RATE_NOISE[index]
        return Evaluation(row)
    table = {"paper_step1": "table2", "paper_step2": "table3"}[candidate.scenario]
    smoothing = overrides.get("reference.smoothing", [0.5] * len(JOINTS))
    row = {"status": "ok", "message": ""}
    values = dict(candidate.actuators)
    for index, joint in enumerate(JOINTS):
        logs = (
            math.log(dict(values[joint])["dead_time"] / OPTIMUM["dead_time"][index]),
            math.log(rates[index] / RATE_NOISE[index]),
            math.log(smoothing[index] / SMOOTHING),
        )
        for target in step_targets(table):
            exponent = sum(e * x for e, x in zip(STEP_EXPONENTS[target.metric], logs, strict=True))
            row[f"{target.column}_{joint}"] = float(target.paper([joint])[0]) * math.exp(exponent)
    return Evaluation(row)


def toy_evaluate(candidate: Candidate) -> Evaluation:
    """The toy metrics of a candidate (module docstring)."""
    sigma = _override(candidate, "sensor.rate_noise", 1.0)
    lambda1 = _override(candidate, "controllers.options.asmc_pid_fat.lambda1", PRINTED_LAMBDA1)
    logs_shared = (
        math.log(sigma / OPTIMUM["rate_noise"]),
        math.log(lambda1 / PRINTED_LAMBDA1 / OPTIMUM["lambda1_scale"]),
    )
    row: dict[str, object] = {"status": "ok", "message": ""}
    values = dict(candidate.actuators)
    for index, joint in enumerate(JOINTS):
        actuator = dict(values[joint])
        logs = (
            math.log(actuator["no_load_speed"] / OPTIMUM["no_load_speed"][index]),
            math.log(actuator["dead_time"] / OPTIMUM["dead_time"][index]),
            *logs_shared,
        )
        for target in fitted_targets("reversal_dwell_s"):
            exponent = sum(e * x for e, x in zip(EXPONENTS[target.metric], logs, strict=True))
            paper = float(target.paper([joint])[0])
            row[f"{target.column}_{joint}"] = paper * math.exp(exponent)
    return Evaluation(row)
