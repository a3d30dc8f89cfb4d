"""The screening: does any plant of the family make the paper's literal gains smooth?

The departure (scaling the printed adaptation gains λ1, λ2) is allowed only if no plant,
sensor, Ts and documented reading of the family makes the literal law smooth: voltage SD
<= ``smooth_sd`` times and SDDCV <= ``smooth_sddcv`` times the paper's on every joint.
The evidence is a Latin hypercube (scipy's ``qmc.LatinHypercube``, seeded) over every
fitted joint parameter of every joint (independently per joint), every shared parameter
and every reading option (each choice an equal stratum of its axis), each point one run
of the literal law. The runs are allowed to saturate for the whole run
(``simulation.saturation_time`` = duration + 1 s), so that each one gives its SD and SDDCV
instead of stopping as diverged.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import qmc

from uvms_dyn.calibrate.config import CalibrationConfig
from uvms_dyn.calibrate.family import Family, Setting
from uvms_dyn.calibrate.objective import Target, values
from uvms_dyn.calibrate.runner import Runner
from uvms_dyn.experiment.scenario import load_scenario


@dataclass(frozen=True)
class ScreeningResult:
    """What the screening found.

    Attributes:
        settings: The drawn settings, one per run.
        sd_ratio: Voltage SD over the paper's, shape (samples, n) (NaN: no metrics).
        sddcv_ratio: SDDCV over the paper's, shape (samples, n).
        smooth_joint: Per run and joint, both ratios within the limits, shape (samples, n).
        statuses: Each run's status.
        limits: (SD limit, SDDCV limit).
    """

    settings: tuple[Setting, ...]
    sd_ratio: np.ndarray
    sddcv_ratio: np.ndarray
    smooth_joint: np.ndarray
    statuses: tuple[str, ...]
    limits: tuple[float, float]

    @property
    def smooth_runs(self) -> int:
        """Runs smooth on every joint."""
        return int(np.sum(np.all(self.smooth_joint, axis=1)))

    @property
    def departure_needed(self) -> bool:
        """No run of the family was smooth on every joint with the literal gains."""
        return self.smooth_runs == 0

    def summary(self, joints: Sequence[str]) -> dict[str, Any]:
        """Plain JSON-ready numbers: counts, smallest ratios, per-joint smooth fractions."""
        over = np.fmax(self.sd_ratio / self.limits[0], self.sddcv_ratio / self.limits[1])
        with np.errstate(invalid="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns give NaN
            worst = np.nanmax(over, axis=1)
            columns = {
                "sd_ratio_min": np.nanmin(self.sd_ratio, axis=0),
                "sd_ratio_median": np.nanmedian(self.sd_ratio, axis=0),
                "sddcv_ratio_min": np.nanmin(self.sddcv_ratio, axis=0),
                "sddcv_ratio_median": np.nanmedian(self.sddcv_ratio, axis=0),
            }
        per_joint = {
            f"{name}_per_joint": dict(zip(joints, values.tolist(), strict=True))
            for name, values in columns.items()
        }
        return {
            "samples": len(self.settings),
            "limits": {"sd": self.limits[0], "sddcv": self.limits[1]},
            "statuses": {s: self.statuses.count(s) for s in sorted(set(self.statuses))},
            "smooth_runs": self.smooth_runs,
            "smooth_fraction_per_joint": dict(
                zip(joints, np.mean(self.smooth_joint, axis=0).tolist(), strict=True)
            ),
            **per_joint,
            "closest_run_worst_ratio_over_limit": float(np.nanmin(worst))
            if np.any(np.isfinite(worst))
            else None,
            "departure_needed": self.departure_needed,
        }


def draw_settings(
    config: CalibrationConfig,
    family: Family,
    samples: int,
    stream: int = 1,
    reading: Mapping[str, Any] | None = None,
) -> list[Setting]:
    """Latin-hypercube settings over the family, seeded by the file's seed and ``stream``.

    Args:
        config: The calibration file.
        family: The family (its blocks are the continuous axes).
        samples: How many.
        stream: Second seed word: 1 for this screening, others for other stages.
        reading: The reading of every setting; None draws each option as an axis too.
    """
    blocks = family.blocks
    options: Mapping[str, tuple[Any, ...]] = config.reading if reading is None else {}
    dimension = sum(blocks.values()) + len(options)
    sampler = qmc.LatinHypercube(d=dimension, rng=np.random.default_rng([config.seed, stream]))
    unit = sampler.random(samples)
    settings = []
    for row in unit:
        point, offset = {}, 0
        for name, size in blocks.items():
            point[name] = row[offset : offset + size]
            offset += size
        drawn = dict(reading or {})
        for name, choices in options.items():
            drawn[name] = choices[min(int(row[offset] * len(choices)), len(choices) - 1)]
            offset += 1
        settings.append(family.setting(point, drawn))
    return settings


def screen(config: CalibrationConfig, family: Family, runner: Runner) -> ScreeningResult:
    """Run the screening (``family`` without the departure: the literal gains)."""
    duration = load_scenario(config.scenario).simulation.duration
    extra = (f"simulation.saturation_time={duration + 1.0}",)
    settings = draw_settings(config, family, config.screening.samples)
    runner.status("screening")
    rows = runner.rows([family.candidate(s, extra=extra) for s in settings], "screening")
    joints = family.joints
    sd, sddcv = Target("table5", "sd", "voltage_sd", "SD", "V"), Target(
        "table5", "sddcv", "sddcv", "SDDCV", "V"
    )
    sd_ratio = np.array([values(row, sd, joints) for row in rows]) / sd.paper(joints)
    sddcv_ratio = np.array([values(row, sddcv, joints) for row in rows]) / sddcv.paper(joints)
    limits = (config.screening.smooth_sd, config.screening.smooth_sddcv)
    with np.errstate(invalid="ignore"):
        smooth = (sd_ratio <= limits[0]) & (sddcv_ratio <= limits[1])
    return ScreeningResult(
        tuple(settings), sd_ratio, sddcv_ratio, smooth, tuple(str(r.get("status")) for r in rows),
        limits,
    )
