"""A toy evaluation with a known optimum, for the calibration tests (workers import it).

It reads a calibration candidate like the simulation would (per-joint actuator values, the
sensor and the controller's λ1 from the overrides) and returns the fitted metrics as exact
products of powers of the parameters' ratios to :data:`OPTIMUM`: at the optimum every
metric equals the paper's, so the objective is 0 there and nowhere else (the exponent
matrix has full column rank).
"""

from __future__ import annotations

import json
import math

from uvms_dyn.calibrate.evaluation import Candidate
from uvms_dyn.calibrate.objective import fitted_targets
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
