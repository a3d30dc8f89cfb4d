"""Everything random in a campaign: each sample's drawn plant and seed, and the sweep points.

Common random numbers: sample i draws one value of every perturbed key and one
scenario seed (``simulation.seed``, which seeds the sensor noise and a Gauss-Markov
current), and every controller and every sweep point of sample i runs on that draw,
so comparisons are paired by sample. Each key has its own numpy Generator, seeded by
(campaign seed, sample, CRC-32 of the key), so a draw depends on nothing but those
three: not on the worker, the order the runs finish in, the number of samples, or the
other keys. A key for every joint or link is drawn as one element per joint (link). A
Latin-hypercube sweep is seeded by the campaign seed alone, so every sample sees the same
sweep points.
"""

from __future__ import annotations

import itertools
import zlib
from typing import Any

import numpy as np
from scipy.stats import qmc

from uvms_dyn.campaign.campaign import Campaign, Perturbation, Sweep

_SWEEP_STREAM = zlib.crc32(b"sweep")


def sample_seed(seed: int, sample: int) -> int:
    """The scenario seed of sample ``sample`` (an integer in [0, 2³²))."""
    return int(np.random.SeedSequence([seed, sample]).generate_state(1)[0])


def draw(perturbation: Perturbation, seed: int, sample: int, scenario: int) -> Any:
    """The value of one perturbed key in one sample: a float, or a list for a vector key.

    Args:
        perturbation: The key and its distribution.
        seed: The campaign seed.
        sample: The sample index (>= 0).
        scenario: Index of the scenario in the campaign (a relative range is centred on
            that scenario's nominal value).
    """
    rng = np.random.default_rng([seed, sample, zlib.crc32(perturbation.key.encode())])
    shape = perturbation.shape(scenario)
    size = () if perturbation.shared else shape
    if perturbation.distribution == "normal":
        variate = np.broadcast_to(rng.standard_normal(size), shape)
        value = np.asarray(perturbation.first) + np.asarray(perturbation.second) * variate
    else:
        unit = np.broadcast_to(rng.random(size), shape)
        if perturbation.nominals is not None:
            factor = 1.0 + perturbation.first * (2.0 * unit - 1.0)
            value = np.asarray(perturbation.nominals[scenario], dtype=float) * factor
        else:
            low, high = np.asarray(perturbation.first), np.asarray(perturbation.second)
            value = low + (high - low) * unit
    return value.tolist() if value.ndim else float(value)


def draws(campaign: Campaign, sample: int, scenario: int) -> dict[str, Any]:
    """Every perturbed key's value in one sample of one scenario, in file order."""
    return {p.key: draw(p, campaign.seed, sample, scenario) for p in campaign.perturbations}


def sweep_points(sweep: Sweep, seed: int) -> tuple[dict[str, Any], ...]:
    """The sweep's points, each a mapping key → value, in the order of ``sweep.designs()``.

    One at a time: the nominal point ``{}``, then ``{key: value}`` for each listed value of
    each key; a grid: every combination of the listed values (the first key varies
    slowest); a Latin hypercube: ``sweep.lhs_points`` points scaled to the bounds (an
    integer key takes the whole numbers low..high, equally often).
    """
    points: list[dict[str, Any]] = []
    if sweep.each:
        points.append({})
        points += [{key: v} for key, values in sweep.each.items() for v in values]
    if sweep.grid:
        keys = tuple(sweep.grid)
        combos = itertools.product(*sweep.grid.values())
        points += [dict(zip(keys, combo, strict=True)) for combo in combos]
    if sweep.lhs:
        keys = tuple(sweep.lhs)
        sampler = qmc.LatinHypercube(d=len(keys), rng=np.random.default_rng([seed, _SWEEP_STREAM]))
        for row in sampler.random(sweep.lhs_points):
            point: dict[str, Any] = {}
            for key, unit in zip(keys, row, strict=True):
                low, high, integer = sweep.lhs[key]
                if integer:
                    levels = int(high - low) + 1
                    point[key] = int(low) + min(int(unit * levels), levels - 1)
                else:
                    point[key] = float(low + (high - low) * unit)
            points.append(point)
    return tuple(points)
