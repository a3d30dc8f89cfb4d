"""Where the time of ``uvms reproduce`` goes: wall and CPU per stage, and in total.

One whole ``reproduce`` (default: full durations, one worker per core, at most 4) into a
temporary folder, with the stages timed where they run (in the worker processes too):
simulation, writing the runs, the eq. 5 split of H (``decompose``), the best fits, the
bound figures, the playback pages and the report figures. Printed: per stage the number
of calls, their summed CPU and wall time [s]; the total wall time, the CPU time of this
process and its workers, and the machine's cores and load average before and after (the
machine is shared: compare the CPU column, and wall times only under a similar load).

Stages are found by name in the modules that call them, so the same script times an older
revision of the package too (put it first on PYTHONPATH). Usage:

    python benchmarks/bench_reproduce.py [--quick] [--jobs N] [--keep DIR]
"""

from __future__ import annotations

import argparse
import functools
import importlib
import os
import resource
import tempfile
import time
from collections import defaultdict
from pathlib import Path

STAGES = (
    ("simulate", "uvms_dyn.reproduce.experiments", "simulate"),
    ("write runs", "uvms_dyn.reproduce.experiments", "write_run"),
    ("decompose H", "uvms_dyn.analysis.bounds", "decompose"),
    ("best fits", "uvms_dyn.analysis.fits", "sweep_time_basis"),
    ("best fits", "uvms_dyn.analysis.fits", "sweep_state_basis"),
    ("best fits", "uvms_dyn.analysis.fits", "fit_time_basis"),
    ("bound figures", "uvms_dyn.analysis.output", "bounds_figures"),
    ("playback pages", "uvms_dyn.reproduce.report", "playback_page"),
    ("playback pages", "uvms_dyn.reproduce.pipeline", "playback_page"),
    ("report figures", "uvms_dyn.analysis.figures", "step_responses"),
    ("report figures", "uvms_dyn.analysis.figures", "sine_tracking"),
    ("report figures", "uvms_dyn.analysis.figures", "control_voltages"),
    ("report figures", "uvms_dyn.analysis.figures", "uncertainty_estimate"),
)
"""(stage, module, function): each function is timed where that module calls it."""


def instrument(log_path: Path) -> list[str]:
    """Wrap every stage function found; each call appends 'stage cpu wall' to ``log_path``.

    The wrappers are in place before the worker processes fork, so they time there too
    (one short line per call, appended: safe from several processes).
    """
    found = []
    for stage, module_name, name in STAGES:
        try:
            module = importlib.import_module(module_name)
        except ImportError:
            continue
        function = getattr(module, name, None)
        if function is None:
            continue

        def timed(*args, __function=function, __stage=stage, **kwargs):
            cpu, wall = time.process_time(), time.perf_counter()
            try:
                return __function(*args, **kwargs)
            finally:
                line = (f"{__stage}\t{time.process_time() - cpu:.6f}\t"
                        f"{time.perf_counter() - wall:.6f}\n")  # fmt: skip
                with open(log_path, "a") as log:
                    log.write(line)

        setattr(module, name, functools.wraps(function)(timed))
        found.append(f"{module_name}.{name}")
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="seconds-long runs")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes")
    parser.add_argument("--keep", metavar="DIR", help="write the report here (kept)")
    args = parser.parse_args()
    start_wall, start_cpu = time.perf_counter(), time.process_time()
    from uvms_dyn.reproduce.report import reproduce

    import_wall = time.perf_counter() - start_wall
    with tempfile.TemporaryDirectory() as scratch:
        log_path = Path(scratch) / "stages.tsv"
        found = instrument(log_path)
        out = Path(args.keep) if args.keep else Path(scratch) / "report"
        load_before = os.getloadavg()
        wall = time.perf_counter()
        reproduce(out, quick=args.quick, jobs=args.jobs, log=lambda _: None)
        wall = time.perf_counter() - wall
        load_after = os.getloadavg()
        totals: dict[str, list[float]] = defaultdict(lambda: [0, 0.0, 0.0])
        for line in log_path.read_text().splitlines():
            stage, cpu, stage_wall = line.split("\t")
            totals[stage][0] += 1
            totals[stage][1] += float(cpu)
            totals[stage][2] += float(stage_wall)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    own_cpu = time.process_time() - start_cpu
    worker_cpu = children.ru_utime + children.ru_stime
    jobs = args.jobs or min(4, os.cpu_count() or 1)
    print(f"machine: {os.cpu_count()} cores; load average before {load_before[0]:.2f} "
          f"{load_before[1]:.2f} {load_before[2]:.2f}, after {load_after[0]:.2f} "
          f"{load_after[1]:.2f} {load_after[2]:.2f}")  # fmt: skip
    print(f"uvms reproduce{' --quick' if args.quick else ''}, {jobs} worker(s); "
          f"{len(found)} stage functions timed")  # fmt: skip
    print(f"{'stage':<18}{'calls':>7}{'CPU s':>9}{'wall s':>9}   (summed over calls)")
    seen = []
    for stage, *_ in STAGES:
        if stage in totals and stage not in seen:
            seen.append(stage)
            calls, cpu, stage_wall = totals[stage]
            print(f"{stage:<18}{calls:>7}{cpu:>9.2f}{stage_wall:>9.2f}")
    print(f"{'import':<18}{'':>7}{'':>9}{import_wall:>9.2f}")
    print(f"total wall {wall + import_wall:.2f} s (reproduce {wall:.2f} s); CPU {own_cpu:.2f} s "
          f"here + {worker_cpu:.2f} s in workers = {own_cpu + worker_cpu:.2f} s")  # fmt: skip


if __name__ == "__main__":
    main()
