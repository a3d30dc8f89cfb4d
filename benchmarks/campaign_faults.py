"""Campaign faults on a real campaign: determinism, a killed worker, a killed command, --resume.

A copy of a campaign file with ``--samples`` samples runs as ``uvms campaign`` on a local
cluster of ``--jobs`` workers, four times, each in a folder of its own:

1. uninterrupted (the reference table);
2. uninterrupted again: the table must equal the reference, wall times aside (determinism);
3. one worker process SIGKILLed while runs are in flight: the command must finish with every
   run once and the reference table (Dask reschedules the killed worker's run);
4. the whole command (its process group: client, cluster and workers) SIGKILLed mid-campaign,
   then ``--resume``: again every run exactly once and the reference table.

It prints, for each, the rows stored, whether any run is duplicated or missing, and whether the
table equals the reference. Run it from a checkout with the environment of the tests (the
project importable); the campaign's scenarios must be shipped names or absolute paths.

Usage:

    python benchmarks/campaign_faults.py [--campaign paper_claims] [--samples 4] [--jobs 2]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import psutil
import tomli_w

from uvms_dyn.campaign.engine import WALL_TIME
from uvms_dyn.campaign.schema import resolve_campaign
from uvms_dyn.campaign.store import read_table

ENTRY = "import sys; from uvms_dyn.cli import main; sys.exit(main(sys.argv[1:]))"


def command(file: Path, out: Path, jobs: int, *extra: str) -> list[str]:
    """``uvms campaign FILE --out OUT --jobs N ...`` run by this interpreter."""
    return [sys.executable, "-c", ENTRY, "campaign", str(file), "--out", str(out),
            "--jobs", str(jobs), *extra]  # fmt: skip


def start(arguments: list[str]) -> subprocess.Popen:
    """Start a command in a session of its own (so that its whole group can be killed)."""
    return subprocess.Popen(
        arguments, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip


def rows_stored(out: Path) -> int:
    """Row files in the store (finished runs)."""
    folder = out / "rows"
    return len(list(folder.glob("*.json"))) if folder.is_dir() else 0


def wait_for_rows(out: Path, count: int, process: subprocess.Popen, timeout: float = 900) -> None:
    """Wait until ``count`` rows are stored (the process must still run)."""
    deadline = time.monotonic() + timeout
    while rows_stored(out) < count:
        if process.poll() is not None:
            raise SystemExit(f"the campaign ended early: {process.communicate()}")
        if time.monotonic() > deadline:
            raise SystemExit(f"fewer than {count} rows after {timeout:g} s")
        time.sleep(0.05)


def workers(process: subprocess.Popen) -> list[psutil.Process]:
    """The local cluster's worker processes (multiprocessing children of the command)."""
    children = psutil.Process(process.pid).children(recursive=True)
    return [c for c in children if "spawn_main" in " ".join(c.cmdline())]


def table(out: Path) -> list[dict]:
    """The campaign's table without the wall-time column."""
    return [
        {k: v for k, v in row.items() if k != WALL_TIME}
        for row in read_table(out / "results.parquet")
    ]


def check(name: str, out: Path, expected: int, reference: list[dict] | None) -> list[dict]:
    """Print the rows, duplicates and equality with the reference; return the table."""
    rows = table(out)
    names = {(r["scenario"], r["sweep_point"], r["sample"], r["controller"]) for r in rows}
    same = "reference" if reference is None else f"equal to the reference: {rows == reference}"
    print(
        f"{name}: {rows_stored(out)} row files, {len(rows)} table rows for {expected} runs, "
        f"{len(rows) - len(names)} duplicated; {same}"
    )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default="paper_claims")
    parser.add_argument("--samples", type=int, default=4)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    data = tomllib.loads(resolve_campaign(args.campaign).read_text(encoding="utf-8"))
    data["samples"] = args.samples
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        file = folder / "faults.toml"
        file.write_text(tomli_w.dumps(data), encoding="utf-8")
        # 1 and 2: two uninterrupted runs
        started = time.perf_counter()
        subprocess.run(command(file, folder / "first", args.jobs), check=True, capture_output=True)
        print(f"uninterrupted run: {time.perf_counter() - started:.0f} s")
        reference = check("first run", folder / "first", len(table(folder / "first")), None)
        expected = len(reference)
        subprocess.run(command(file, folder / "second", args.jobs), check=True, capture_output=True)
        check("second run (determinism)", folder / "second", expected, reference)
        # 3: one worker killed mid-campaign
        out = folder / "worker"
        process = start(command(file, out, args.jobs))
        wait_for_rows(out, expected // 3, process)
        victim = workers(process)[0]
        os.kill(victim.pid, signal.SIGKILL)
        print(f"killed worker {victim.pid} with {rows_stored(out)} of {expected} rows stored")
        process.communicate(timeout=1800)
        print(f"  the command exited with {process.returncode}")
        check("worker killed", out, expected, reference)
        # 4: the whole command killed mid-campaign, then --resume
        out = folder / "command"
        process = start(command(file, out, args.jobs))
        wait_for_rows(out, expected // 2, process)
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(60)
        print(f"killed the command's process group with {rows_stored(out)} of {expected} rows")
        resumed = subprocess.run(
            command(file, out, args.jobs, "--resume"), capture_output=True, text=True, check=True
        )
        print(f"  --resume: {resumed.stdout.splitlines()[0]}")
        check("command killed, then --resume", out, expected, reference)


if __name__ == "__main__":
    main()
