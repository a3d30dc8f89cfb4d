"""Margin study: can the paper's literal asmc_pid_fat be stable, and on which plants?

For the shipped arm, the pool-calibrated arm, the shipped arm under the ``sim`` preset (a
control: a law with positive margins) and the valve-gain × dead-time grid of
:mod:`uvms_dyn.analysis.margin_study`, prints one markdown row per case: the smallest gain and
phase margin of each joint loop over the operating points of ``paper_sine``, the valve factor
that would put the worst loop on its boundary, whether the loop with every joint closed is
stable, the verdict, and the check by two 40 s runs (the law as given and with its adaptation
off): each joint's voltage-SD ratio, the largest SDDCV and fraction saturated, smooth or chatter,
and whether it agrees. Then the agreement count over the grid, and the commands of the runs.

Usage (about 3 minutes on one core):

    python benchmarks/margin_study.py [--out margin_study.json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from uvms_dyn.analysis import margin_study as study

JOINTS = ("neck", "shoulder", "elbow", "wrist")


def cases() -> list[tuple[str, study.Case]]:
    """(group, case): the arms as shipped, the control, then the grid."""
    shipped = study.Case("shipped arm (uvms_arm)")
    return [
        ("arm", shipped),
        ("arm", study.Case("pool arm (--arm pool: the joint fit, Ts = 2 ms)", arm="pool")),
        ("control", shipped._replace(label="shipped arm, `sim` preset", preset="sim")),
        *(("grid", case) for case in study.grid_cases()),
    ]


def numbers(values: np.ndarray, digits: int = 0) -> str:
    def one(v: float) -> str:
        if math.isnan(v):
            return "—"
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        return f"{v:.{digits}f}".replace("-", "−")

    return " / ".join(one(float(v)) for v in values)


def row(case: study.Case, prediction, run) -> str:
    agreement = study.agrees(prediction, run)
    factor = prediction.valve_factor
    factor_text = "—" if math.isnan(factor) else f"{factor:.2g}"
    return (
        f"| {case.label} | {numbers(prediction.gain_margin_db)} | "
        f"{numbers(prediction.phase_margin_deg)} | {factor_text} | "
        f"{'yes' if prediction.stable else 'no'} | {prediction.verdict} | "
        f"{numbers(run.ratio, 2)} | {run.sddcv.max():.3g} | {run.saturated.max():.2f} | "
        f"{'smooth' if run.smooth else 'chatter'}"
        f"{'' if run.status == 'completed' else ' (diverged)'} | "
        f"{'—' if agreement is None else ('yes' if agreement else 'no')} |"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="also write the numbers as JSON here")
    args = parser.parse_args(argv)
    print(f"operating times {study.OPERATING_TIMES} s; runs of {study.RUN_DURATION:g} s; "
          f"margins per joint {'/'.join(JOINTS)}\n")  # fmt: skip
    print("| case | GM [dB] | PM [deg] | K_v factor to boundary | all closed stable | "
          "verdict | SD ratio | SDDCV max [V] | saturated max | run | agrees |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    results, grid = [], []
    start = time.perf_counter()
    for group, case in cases():
        prediction = study.predict(case)
        run = study.check(case)
        print(row(case, prediction, run), flush=True)
        agreement = study.agrees(prediction, run)
        if group == "grid":
            grid.append(agreement)
        results.append({
            "group": group, "label": case.label, "preset": case.preset,
            "command": case.command(), "verdict": prediction.verdict,
            "gain_margin_db": prediction.gain_margin_db.tolist(),
            "phase_margin_deg": prediction.phase_margin_deg.tolist(),
            "valve_factor": prediction.valve_factor, "all_closed_stable": prediction.stable,
            "voltage_sd_V": run.voltage_sd.tolist(),
            "voltage_sd_off_V": run.voltage_sd_off.tolist(),
            "sddcv_V": run.sddcv.tolist(), "saturated": run.saturated.tolist(),
            "status": run.status, "smooth": run.smooth, "agrees": agreement,
        })  # fmt: skip
    judged = [a for a in grid if a is not None]
    print(f"\ngrid agreement: {sum(judged)} of {len(judged)} cases "
          f"({len(grid) - len(judged)} saturated, not judged); "
          f"{time.perf_counter() - start:.0f} s\n")  # fmt: skip
    for result in results:
        print(f"{result['label']}: {result['command']}")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as stream:
            json.dump(results, stream, indent=2, allow_nan=True)


if __name__ == "__main__":
    main()
