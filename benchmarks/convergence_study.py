"""Convergence study: how the paper metrics move with the plant step, the integrator and T_s.

Two studies:

* ``halving`` (default): for each (plant step Δt, controller period T_s) in the grid, run the
  step-1 and the sinusoid scenarios with each method of ``uvms reproduce`` (but the oracle) and
  compare every paper metric with the run at half Δt (same T_s) and at half T_s (same Δt);
* ``--against-reference``: every method of ``uvms reproduce`` (the oracle too) on the paper's
  three experiments at their full durations, each candidate integrator and step
  (``--candidate rosenbrock 0.005``, repeatable) against a fine reference, RK4 at a quarter of
  1.25 ms (0.3125 ms), at the default T_s.

The relative change |m' − m| / max(|m'|, floor) is reported per metric (max over joints);
``floor`` (0.01 deg, 0.01 s, 0.01 V) keeps metrics that are ~0 (e.g. a zero overshoot) from
showing huge relative changes. SDDCV is a per-sample difference and scales with T_s by
definition, so the study compares its rate form std(ΔU/T_s) [V/s] instead.

Usage (minutes on one core):

    python benchmarks/convergence_study.py [--base 0.00125 0.01] [--out convergence.json]
    python benchmarks/convergence_study.py --against-reference --candidate rosenbrock 0.005
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario
from uvms_dyn.reproduce.experiments import METHODS

METRICS = {
    "step": ("overshoot_deg", "steady_state_error_deg", "voltage_sd_V", "sddcv_rate_V_per_s"),
    "sine": ("mate_deg", "sde_deg", "lag_time_s", "voltage_sd_V", "sddcv_rate_V_per_s"),
}
FLOOR = 0.01
REFERENCE = ("rk4", 0.0003125)
"""The fine reference of ``--against-reference``: RK4 at a quarter of 1.25 ms."""


def run(name, duration, window, plant_step, control_period, method, integrator=None):
    overrides = [
        f"simulation.plant_step={plant_step}",
        f"simulation.control_period={control_period}",
    ]
    if duration is not None:
        overrides.append(f"simulation.duration={duration}")
    if integrator is not None:
        overrides.append(f'simulation.integrator="{integrator}"')
    if window is not None:
        overrides.append(f"metrics.window={window}")
    scenario = load_scenario(name, overrides)
    start = time.perf_counter()
    try:
        record = simulate(scenario, method.controller, preset=method.preset, progress=False)
    except SimulationDiverged as exc:
        return {"diverged": str(exc)}, time.perf_counter() - start
    return record.metrics, time.perf_counter() - start


def change(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(b - a) / np.maximum(np.abs(b), FLOOR)))


def against_reference(candidates, methods, out):
    """Every method on the paper's experiments: each candidate against the fine reference."""
    results = []
    for name, kind in (("paper_step1", "step"), ("paper_step2", "step"), ("paper_sine", "sine")):
        period = load_scenario(name).simulation.control_period
        for method in methods:
            reference, _ = run(name, None, None, REFERENCE[1], period, method, REFERENCE[0])
            for integrator, step in candidates:
                metrics, wall = run(name, None, None, step, period, method, integrator)
                row = {"scenario": name, "method": method.label, "integrator": integrator,
                       "plant_step": step, "wall_s": wall}  # fmt: skip
                if "diverged" in reference or "diverged" in metrics:
                    row["change"] = "diverged"
                else:
                    row["change"] = {k: change(reference[k], metrics[k]) for k in METRICS[kind]}
                results.append(row)
                print(json.dumps(row), flush=True)
    with open(out, "w") as stream:
        json.dump(results, stream, indent=1)
    print()
    print(f"{'scenario':<12}{'method':<20}{'integrator':<12}{'dt ms':>7}  largest change vs RK4 "
          f"{REFERENCE[1] * 1e3:g} ms")  # fmt: skip
    for row in results:
        value = row["change"]
        if isinstance(value, str):
            cell = value
        else:
            key = max(value, key=value.get)
            cell = f"{100 * value[key]:8.4f} % {key}"
        print(f"{row['scenario']:<12}{row['method']:<20}{row['integrator']:<12}"
              f"{1000 * row['plant_step']:>7g}  {cell}")  # fmt: skip


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against-reference", action="store_true",
                        help="candidates against RK4 at 0.3125 ms on the paper's experiments")
    parser.add_argument("--candidate", nargs=2, action="append", metavar=("INTEGRATOR", "DT"),
                        help="an integrator and plant step [s] (with --against-reference)")
    parser.add_argument("--step-duration", type=float, default=20.0)
    parser.add_argument("--sine-duration", type=float, default=150.0)
    parser.add_argument(
        "--base",
        type=float,
        nargs=2,
        action="append",
        metavar=("DT", "TS"),
        help="base (plant step, controller period) [s]; repeatable",
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        help="method labels (default: every one of "
        "uvms reproduce except the oracle), e.g. pid asmc_pid_fat-sim",
    )
    parser.add_argument("--out", default="convergence.json")
    args = parser.parse_args()
    if args.against_reference:
        candidates = [(name, float(step)) for name, step in args.candidate or []]
        chosen = [m for m in METHODS if not args.methods or m.label in args.methods]
        against_reference(candidates or [("rosenbrock", 0.005)], chosen, args.out)
        return
    bases = args.base or [(0.00125, 0.01)]
    methods = [m for m in METHODS if m.controller != "computed_torque"]
    if args.methods:
        methods = [m for m in METHODS if m.label in args.methods]
    experiments = [
        ("paper_step1", "step", args.step_duration, None),
        (
            "paper_sine",
            "sine",
            args.sine_duration,
            f"[{args.sine_duration / 3:g}, {args.sine_duration:g}]",
        ),
    ]
    results = []
    for plant_step, control_period in bases:
        for name, kind, duration, window in experiments:
            for method in methods:
                base, wall = run(name, duration, window, plant_step, control_period, method)
                half_dt, _ = run(name, duration, window, plant_step / 2, control_period, method)
                half_ts, _ = run(name, duration, window, plant_step, control_period / 2, method)
                row = {
                    "scenario": name,
                    "method": method.label,
                    "plant_step": plant_step,
                    "control_period": control_period,
                    "rtf": duration / wall,
                }
                for label, other in (
                    ("half_plant_step", half_dt),
                    ("half_control_period", half_ts),
                ):
                    if "diverged" in base or "diverged" in other:
                        row[label] = "diverged"
                        continue
                    row[label] = {key: change(base[key], other[key]) for key in METRICS[kind]}
                results.append(row)
                print(json.dumps(row), flush=True)
    with open(args.out, "w") as stream:
        json.dump(results, stream, indent=1)
    print()
    print(
        f"{'scenario':<12}{'method':<20}{'dt ms':>6}{'Ts ms':>6}  "
        f"{'max change, dt/2':>18}{'max change, Ts/2':>18}"
    )
    for row in results:
        cells = []
        for label in ("half_plant_step", "half_control_period"):
            value = row[label]
            if isinstance(value, str):
                cells.append(f"{value:>18}")
            else:
                key = max(value, key=value.get)
                cells.append(f"{100 * value[key]:>8.2f} % {key[:8]:>8}")
        print(
            f"{row['scenario']:<12}{row['method']:<20}{1000 * row['plant_step']:>6g}"
            f"{1000 * row['control_period']:>6g}  " + "".join(cells)
        )


if __name__ == "__main__":
    main()
