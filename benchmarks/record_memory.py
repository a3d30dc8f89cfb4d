"""Peak memory of a long run against the size of its record.

Runs ``uvms run paper_sine -c pid --duration D --out DIR`` in a fresh process for a short
and a long duration and reads each process's peak resident set (``wait4``). The growth
from the short to the long run is compared with the in-memory size of the long run's record
arrays (:func:`uvms_dyn.experiment.limits.estimate`); the loop should hold the record once
(ratio about 1), not a log and a copy of it (about 2). ``--record-every K`` runs the long
run decimated too.

Usage (about a minute)::

    python benchmarks/record_memory.py [--short 30] [--long 1800] [--record-every 10]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from uvms_dyn.experiment.limits import estimate
from uvms_dyn.experiment.scenario import load_scenario, with_duration


def peak_rss(duration: float, folder: Path, *options: str) -> int:
    """Peak resident set [bytes] of one ``uvms run`` of paper_sine."""
    command = [sys.executable, "-m", "uvms_dyn.cli", "run", "paper_sine", "-c", "pid",
               "--duration", str(duration), "--out", str(folder), *options]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(command)} failed")
    return usage.ru_maxrss * 1024  # kilobytes on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", type=float, default=30.0)
    parser.add_argument("--long", type=float, default=1800.0)
    parser.add_argument("--record-every", type=int, default=10)
    args = parser.parse_args()
    mib = 2.0**20
    with tempfile.TemporaryDirectory() as scratch:
        short = peak_rss(args.short, Path(scratch) / "short")
        long = peak_rss(args.long, Path(scratch) / "long")
        decimated = peak_rss(args.long, Path(scratch) / "decimated", "--record-every",
                             str(args.record_every))  # fmt: skip
    scenario = with_duration(load_scenario("paper_sine"), args.long)
    record = estimate(scenario).record_bytes
    kept = estimate(scenario, args.record_every)
    print(f"peak RSS {args.short:g} s: {short / mib:.1f} MiB; "
          f"{args.long:g} s: {long / mib:.1f} MiB")
    print(f"record arrays of {args.long:g} s: {record / mib:.1f} MiB")
    print(f"growth / record = {(long - short) / record:.3f} (limit 1.2)")
    print(f"--record-every {args.record_every}: peak RSS {decimated / mib:.1f} MiB, growth "
          f"{(decimated - short) / mib:.1f} MiB (estimate: record {kept.record_bytes / mib:.1f} "
          f"MiB + full-rate metric signals {kept.metric_bytes / mib:.1f} MiB)")  # fmt: skip


if __name__ == "__main__":
    main()
