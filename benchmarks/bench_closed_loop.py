"""Closed-loop speed: real-time factor of paper_sine per method, and the wall time of reproduce.

The real-time factor (RTF) is simulated seconds per wall-clock second on one core, at the
scenario's default plant step and controller period, measured on the first ``--duration``
seconds of ``paper_sine`` (a run that diverges earlier counts the time it ran). Each method
is run ``--repeat`` times and the best (least disturbed) RTF is kept; the RTF per CPU second
of the process is printed too (on a shared machine the wall-clock figure depends on the load).
Targets (issue 5): RTF >= 20 for the proposed controller, ``uvms reproduce`` <= 3 min.

Usage:

    python benchmarks/bench_closed_loop.py [--duration 60] [--repeat 2] [--reproduce]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from uvms_dyn.errors import SimulationDiverged
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration
from uvms_dyn.reproduce.experiments import METHODS
from uvms_dyn.reproduce.report import reproduce


def real_time_factor(scenario, method):
    """(simulated s per wall s, simulated s per CPU s of this process, note)."""
    start, cpu = time.perf_counter(), time.process_time()
    try:
        record = simulate(scenario, method.controller, preset=method.preset, progress=False)
        note = ""
    except SimulationDiverged as exc:
        record, note = exc.record, "diverged"
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    simulated = float(record.t[-1])
    return simulated / wall, simulated / cpu, note


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--reproduce", action="store_true", help="also time `uvms reproduce`")
    args = parser.parse_args()
    scenario = with_duration(load_scenario("paper_sine"), args.duration)
    simulate(with_duration(scenario, 0.5), "pid", progress=False)  # imports, numba caches
    print(
        f"paper_sine, {args.duration:g} s, plant step {scenario.simulation.plant_step} s, "
        f"controller period {scenario.simulation.control_period} s, best of {args.repeat}"
    )
    for method in METHODS:
        results = [real_time_factor(scenario, method) for _ in range(args.repeat)]
        rtf, rtf_cpu, note = max(results)
        print(f"  {method.label:<22} RTF {rtf:6.1f} (per CPU second {rtf_cpu:6.1f})  {note}",
              flush=True)  # fmt: skip
    if args.reproduce:
        with tempfile.TemporaryDirectory() as folder:
            start, cpu = time.perf_counter(), time.process_time()
            reproduce(Path(folder) / "report", log=lambda line: None, progress=False)
            print(f"uvms reproduce: {time.perf_counter() - start:.1f} s wall, "
                  f"{time.process_time() - cpu:.1f} s CPU")  # fmt: skip


if __name__ == "__main__":
    main()
