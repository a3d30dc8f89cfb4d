"""Tuning of the ``sim`` presets of the two FAT controllers and of the pid/smc defaults on the arm.

Why: the ``paper`` gains (and the first ``sim`` preset, the paper's with Q = I) suit the paper's
unit-gain model U = η̈ + H. The shipped arm's valves make each joint a velocity source,
η̇ ≈ k·(U − U₀·sgn U) with k = K_v/(U_max − U₀) ≈ 0.39 deg/s per V (0.46 on the wrist), behind
≈ 0.1 s of lag (50 ms dead time, 30 ms spool, the ZOH, the joint's M/B_h), and those gains
chatter at saturation there (reference rows below).

Procedure (a grid search; every candidate is a closed-loop run of the shipped arm at the
scenario defaults, plant step 1.25 ms, control period 10 ms, no sensor noise):

* Tuning experiments only: ``scenarios/tuning_step.toml`` (20 s, other initial and target
  angles than the paper's steps) and ``scenarios/tuning_sine.toml`` (60 s, period 40 s, other
  amplitudes and offsets than eq. 32). The paper's scenarios are never run here.
* Cost of one run over the scenario's metric window ([8, 20] s and [20, 60] s), averaged over
  the 4 joints: J = RMS(e) [deg] + 1 deg/V · SDDCV [V] + 10 deg · (fraction of samples at
  ±U_max); a diverged run costs 1000. A candidate's cost is the sum over the two experiments.
* Stage 1, the parameters both FAT methods share, chosen by the SUM of both methods' costs
  (36 candidates, 144 runs): the error dynamics are the paper's sped up by a factor c
  (kp = 0.5c, ki = 0.1c², kd = 1, so the paper's damping ζ = 0.79 is kept; the comparison
  method gets k1 = kp/kd, k0 = ki/kd), Q = q·I, and λ1 = g/p22, with g the adaptation gain on
  the velocity error in γ = p12·e + p22·ė (it sets the adaptation loop's crossover; the
  comparison method depends on q and λ1 only through g). ω = 0.2 rad/s and m = 4 stay at the
  paper's ω and our m = 4 (docs/controllers.md, departure 16). Both robust terms are off in
  this stage (proposed: λ2 = 0, so ρ̂ = 0; comparison: ρ0 = 0), so it compares the methods'
  common part. Grid: c ∈ {1 (paper), 3, 6, 12},
  q ∈ {1, 10, 100}, g ∈ {3, 10, 30}; the optimum is interior in each (a first, wider run also
  had q = 0.1 and g = 1 worse everywhere).
* Stage 2, each method's bound parameters on the stage-1 winner, the same procedure and budget
  (16 candidates each): proposed ρ_max ∈ {0.03, 0.1, 0.3, 1} × λ2 ∈ {0.1, 1} × K2 ∈ {0.5, 1.5}
  with K1 = 1.5 (the paper's; ρ_max and K1 enter the robust term as the product ρ̂·K1, so K1
  is not varied separately); comparison ρ0 ∈ 16 log-spaced values in [0.05, 10] V.
* Baselines, the same cost on the same experiments (their bandwidth is chosen by the same
  procedure as the FAT methods'): ``pid`` kp ∈ {5, 10, 20, 40} × ki/kp ∈ {0.5, 1, 2} × kd ∈
  {0, 1} (24); ``smc`` Λ ∈ {1, 2, 3, 4} × K ∈ {0.25, 1} × Φ ∈ {5, 20}, k_switch = 5 V (16). A
  baseline's shipped default is replaced only when the grid's best costs less than half of it
  (rule ``FAR_OFF``), i.e. when the default is far off on the arm; so a re-run on the shipped
  code changes nothing unless the arm changed a lot. (The first run replaced pid's earlier
  default kp 3, ki 1, kd 3, cost 5.3, by kp 20, ki 20, kd 1.)

Reference rows (not candidates) show the cost of the ``paper`` presets, the earlier ``sim``
preset, pid's earlier default and the shipped pid/smc defaults.

Usage (about 6-10 minutes on 2 cores, depending on the load):

    python benchmarks/tune_presets.py [--workers 2] [--json tuning.json]

It prints every table it chose from and the chosen values, which are the ``SIM`` presets in
``control/uvms_control/asmc_pid_fat.py`` / ``fat_zirkohi.py`` and the defaults of ``pid.py``
(and of ``smc.py`` if the rule replaces them).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import itertools
import json
import os
import time
from multiprocessing import Pool

import numpy as np
from uvms_control.asmc_pid_fat import error_dynamics_matrix
from uvms_control.fat import lyapunov_p0

from uvms_dyn import metrics
from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import ControllerChoice, ControllersSection, load_scenario

TUNING_SCENARIOS = ("tuning_step", "tuning_sine")
SDDCV_WEIGHT = 1.0
"""Cost weight of the SDDCV [deg per V]."""
SATURATION_WEIGHT = 10.0
"""Cost weight of the fraction of samples at the voltage limit [deg]."""
DIVERGED_COST = 1000.0
FAR_OFF = 0.5
"""A baseline default is replaced when the grid's best costs less than FAR_OFF × its cost."""

SPEED_FACTORS = (1.0, 3.0, 6.0, 12.0)
"""c: kp = 0.5c, ki = 0.1c² (the paper's error dynamics, c times faster)."""
Q_SCALES = (1.0, 10.0, 100.0)
"""q: Q = q·I."""
ADAPTATION_GAINS = (3.0, 10.0, 30.0)
"""g: λ1 = g/p22 [V per deg, per unit |φ|², per s]."""

ASMC_RHO_MAX = (0.03, 0.1, 0.3, 1.0)
ASMC_LAMBDA2 = (0.1, 1.0)
ASMC_K2 = (0.5, 1.5)
ZIRKOHI_RHO0 = tuple(float(f"{v:.2g}") for v in np.geomspace(0.05, 10.0, 16))

PID_KP = (5.0, 10.0, 20.0, 40.0)
PID_KI_RATIO = (0.5, 1.0, 2.0)
PID_KD = (0.0, 1.0)
SMC_LAMBDA = (1.0, 2.0, 3.0, 4.0)
SMC_K = (0.25, 1.0)
SMC_PHI = (5.0, 20.0)

REFERENCES = {
    "asmc_pid_fat": [
        ("paper preset", "paper", {}),
        ("earlier sim (paper, Q = I)", "paper", {"Q": 1.0}),
    ],
    "fat_zirkohi": [
        ("paper preset", "paper", {}),
        ("earlier sim (paper, Q = I)", "paper", {"Q": 1.0}),
    ],
    "pid": [
        ("earlier default", None, {"kp": 3.0, "ki": 1.0, "kd": 3.0}),
        ("shipped default", None, {}),
    ],
    "smc": [("shipped default", None, {})],
}
"""Reference rows: (label, preset, parameters over the preset); {} is the shipped default."""


def significant(value: float, digits: int = 2) -> float:
    """``value`` rounded to ``digits`` significant digits (grid values readable in a preset)."""
    return float(f"{value:.{digits}g}")


def shared_parameters(c: float, q: float, g: float) -> dict[str, dict[str, float]]:
    """Stage-1 candidate (c, q, g) as the parameters of each FAT method (robust terms off)."""
    kp, ki, kd = significant(0.5 * c, 3), significant(0.1 * c * c, 3), 1.0
    p22 = lyapunov_p0(error_dynamics_matrix(kp, ki, kd, "from_gains"), q * np.eye(2), "tuning")[
        1, 1
    ]
    lambda1 = significant(g / p22)
    common = {"Q": q, "lambda1": lambda1}
    return {
        "asmc_pid_fat": {"kp": kp, "ki": ki, "kd": kd, **common, "lambda2": 0.0},
        "fat_zirkohi": {"k1": kp / kd, "k0": ki / kd, **common, "rho0": 0.0},
    }


@functools.cache
def _scenario(name: str):
    return load_scenario(name)


def evaluate(job: tuple[str, str, str | None, dict]) -> dict:
    """One closed-loop run: (scenario, controller, preset, parameters) -> cost and metrics."""
    scenario_name, controller, preset, params = job
    scenario = _scenario(scenario_name)
    choice = ControllerChoice(controller, preset, dict(params))
    scenario = dataclasses.replace(
        scenario, controllers=ControllersSection(names=(controller,), options={controller: choice})
    )
    start = time.perf_counter()
    try:
        record = simulate(scenario, controller, progress=False)
    except SimulationDiverged as exc:
        return {"cost": DIVERGED_COST, "diverged": str(exc), "wall_s": time.perf_counter() - start}
    mask = metrics.window_mask(record.t, *scenario.metrics.window)
    error = (record.eta_des - record.eta)[mask]
    voltage = record.U[mask]
    u_max = np.array(
        [scenario.arm.model.joints[scenario.arm.model.joint_index(j)].actuator.voltage_max
         for j in scenario.arm.controlled]
    )  # fmt: skip
    rms = float(np.mean(metrics.rmse(error)))
    sddcv = float(np.mean(metrics.sddcv(voltage)))
    saturated = float(np.mean(np.abs(voltage) >= u_max * (1.0 - 1e-9)))
    return {
        "cost": rms + SDDCV_WEIGHT * sddcv + SATURATION_WEIGHT * saturated,
        "rms_deg": rms,
        "sddcv_V": sddcv,
        "saturated": saturated,
        "rms_per_joint_deg": metrics.rmse(error).round(4).tolist(),
        "wall_s": time.perf_counter() - start,
    }


def run_all(pool: Pool, candidates: list[dict]) -> None:
    """Evaluate every candidate on every tuning scenario (in place: adds ``runs`` and ``cost``)."""
    jobs = [
        (scenario, cand["controller"], cand.get("preset"), cand["params"])
        for cand in candidates
        for scenario in TUNING_SCENARIOS
    ]
    order = sorted(range(len(jobs)), key=lambda i: jobs[i][0] != "tuning_sine")  # long runs first
    results = dict(zip(order, pool.imap(evaluate, [jobs[i] for i in order]), strict=True))
    for index, cand in enumerate(candidates):
        runs = [results[index * len(TUNING_SCENARIOS) + k] for k in range(len(TUNING_SCENARIOS))]
        cand["runs"] = dict(zip(TUNING_SCENARIOS, runs, strict=True))
        cand["cost"] = sum(run["cost"] for run in runs)


def _run_text(run: dict) -> str:
    if "diverged" in run:
        return f"{'diverged':>22}"
    return f"{run['rms_deg']:7.3f} {run['sddcv_V']:7.3f} {run['saturated']:6.3f}"


def print_table(title: str, rows: list[dict], keys: list[str], chosen: dict | None) -> None:
    """One table: the varied values, per scenario RMS/SDDCV/saturation, the cost."""
    print(f"\n## {title}")
    head = " ".join(f"{k:>9}" for k in keys)
    runs = " | ".join(f"{s + ': rms sddcv sat':>22}" for s in TUNING_SCENARIOS)
    print(f"{head} | {runs} | {'cost':>8}")
    for row in rows:
        values = " ".join(f"{row['label'][k]:>9.4g}" if isinstance(row["label"][k], float)
                          else f"{row['label'][k]!s:>9}" for k in keys)  # fmt: skip
        text = " | ".join(_run_text(row["runs"][s]) for s in TUNING_SCENARIOS)
        mark = " *" if row is chosen else ""
        print(f"{values} | {text} | {row['cost']:8.3f}{mark}")


def stage_shared(pool: Pool) -> tuple[dict, list[dict]]:
    """Stage 1: the shared FAT parameters by the sum of both methods' costs."""
    candidates, rows = [], []
    for c, q, g in itertools.product(SPEED_FACTORS, Q_SCALES, ADAPTATION_GAINS):
        params = shared_parameters(c, q, g)
        pair = [{"controller": name, "params": p} for name, p in params.items()]
        candidates += pair
        rows.append({"label": {"c": c, "q": q, "g": g, "lambda1": params["fat_zirkohi"]["lambda1"]},
                     "pair": pair, "params": params})  # fmt: skip
    run_all(pool, candidates)
    for row in rows:
        row["cost"] = sum(cand["cost"] for cand in row["pair"])
    best = min(rows, key=lambda row: row["cost"])
    print("\n## Stage 1: shared FAT parameters (robust terms off); cost = proposed + comparison")
    print("   c     q     g  lambda1     kp     ki | proposed: step    sine | comparison: step    "
          "sine |     cost")  # fmt: skip
    for row in rows:
        label, params = row["label"], row["params"]["asmc_pid_fat"]
        costs = [cand["runs"][s]["cost"] for cand in row["pair"] for s in TUNING_SCENARIOS]
        mark = " *" if row is best else ""
        print(
            f"{label['c']:4g} {label['q']:5g} {label['g']:5g} {label['lambda1']:8.4g} "
            f"{params['kp']:6.3g} {params['ki']:6.3g} | {costs[0]:14.3f} {costs[1]:7.3f} | "
            f"{costs[2]:16.3f} {costs[3]:7.3f} | {row['cost']:8.3f}{mark}"
        )
    return best, rows


def stage_bounds(pool: Pool, shared: dict) -> dict[str, tuple[dict, list[dict]]]:
    """Stage 2: each method's bound parameters, 16 candidates each, with the shared winner."""
    asmc_base = {k: v for k, v in shared["asmc_pid_fat"].items() if k != "lambda2"}
    zirkohi_base = {k: v for k, v in shared["fat_zirkohi"].items() if k != "rho0"}
    grids = {
        "asmc_pid_fat": [
            {"rho_max": r, "lambda2": l2, "K1": 1.5, "K2": k2}
            for r, l2, k2 in itertools.product(ASMC_RHO_MAX, ASMC_LAMBDA2, ASMC_K2)
        ],
        "fat_zirkohi": [{"rho0": r} for r in ZIRKOHI_RHO0],
    }
    bases = {"asmc_pid_fat": asmc_base, "fat_zirkohi": zirkohi_base}
    return _grid_stage(pool, grids, bases, "Stage 2: bound parameters")


def stage_baselines(pool: Pool) -> dict[str, tuple[dict, list[dict]]]:
    """Baselines: pid (24 candidates) and smc (16), the same cost."""
    grids = {
        "pid": [
            {"kp": kp, "ki": kp * ratio, "kd": kd}
            for kp, ratio, kd in itertools.product(PID_KP, PID_KI_RATIO, PID_KD)
        ],
        "smc": [
            {"Lambda": lam, "K": k, "k_switch": 5.0, "Phi": phi}
            for lam, k, phi in itertools.product(SMC_LAMBDA, SMC_K, SMC_PHI)
        ],
    }
    return _grid_stage(pool, grids, {"pid": {}, "smc": {}}, "Baselines")


def _grid_stage(pool: Pool, grids: dict, bases: dict, title: str) -> dict:
    """Evaluate each controller's grid and its reference rows; print the tables.

    Candidates are the controller's default preset (``paper`` for the FAT methods) with the
    base and the varied values as overrides. Returns name -> (cheapest candidate, all rows).
    """
    candidates = []
    for name, grid in grids.items():
        for varied in grid:
            candidates.append(
                {"controller": name, "params": {**bases[name], **varied}, "label": varied}
            )
        for label, preset, params in REFERENCES[name]:
            candidates.append(
                {"controller": name, "params": params, "preset": preset, "reference": label}
            )
    run_all(pool, candidates)
    chosen = {}
    for name, grid in grids.items():
        rows = [c for c in candidates if c["controller"] == name]
        best = min((c for c in rows if "reference" not in c), key=lambda row: row["cost"])
        grid_rows = [c for c in rows if "reference" not in c]
        print_table(f"{title}: {name} (base {bases[name]})", grid_rows, list(grid[0]), best)
        for ref in (c for c in rows if "reference" in c):
            runs = " | ".join(_run_text(ref["runs"][s]) for s in TUNING_SCENARIOS)
            print(f"  reference, {ref['reference']}: {runs} | {ref['cost']:8.3f}")
        chosen[name] = (best, rows)
    return chosen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--json", help="write every candidate's runs and costs to this file")
    args = parser.parse_args()
    start = time.perf_counter()
    print(f"Tuning on {TUNING_SCENARIOS}; cost = RMS(e) + {SDDCV_WEIGHT:g}*SDDCV + "
          f"{SATURATION_WEIGHT:g}*saturated fraction (per run, mean over joints), summed over the "
          f"experiments; diverged = {DIVERGED_COST:g}")  # fmt: skip
    with Pool(args.workers) as pool:
        shared, shared_rows = stage_shared(pool)
        bounds = stage_bounds(pool, shared["params"])
        baselines = stage_baselines(pool)
    print("\n## Chosen")
    for name in ("asmc_pid_fat", "fat_zirkohi"):
        best = bounds[name][0]
        print(f"{name} sim: {best['params']}  (cost {best['cost']:.3f})")
    for name in ("pid", "smc"):
        best, rows = baselines[name]
        shipped = next(row for row in rows if row.get("reference") == "shipped default")
        replace = best["cost"] < FAR_OFF * shipped["cost"]
        verdict = "replaces" if replace else f"does not replace (not < {FAR_OFF:g} x)"
        print(f"{name} grid best: {best['params']}  (cost {best['cost']:.3f}); {verdict} the "
              f"shipped default (cost {shipped['cost']:.3f})")  # fmt: skip
    wall = time.perf_counter() - start
    print(f"\nwall time {wall:.0f} s with {args.workers} workers")
    if args.json:
        tables = {
            "shared": [
                {"label": row["label"], "cost": row["cost"], "methods": row["pair"]}
                for row in shared_rows
            ],
            "bounds": {name: rows for name, (_, rows) in bounds.items()},
            "baselines": {name: rows for name, (_, rows) in baselines.items()},
        }
        with open(args.json, "w") as stream:
            json.dump({"wall_s": wall, "tables": tables}, stream, indent=1, default=str)


if __name__ == "__main__":
    main()
