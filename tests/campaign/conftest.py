"""Shared fixtures: a small campaign, its reference run on a LocalCluster, and a Dask cluster
started as separate processes (one scheduler, two workers) on 127.0.0.1."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import pytest
from distributed import Client

from tests.support.checkout import checkout_environment
from tests.support.sockets import listening_addresses, process_tree
from uvms_dyn.campaign.engine import WALL_TIME
from uvms_dyn.campaign.store import read_table

ROOT = Path(__file__).resolve().parents[2]
TINY = """
name = "tiny"
scenario = "paper_step1"
duration = 2.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 4
seed = 3
[perturb]
"actuator.deadband" = { relative = 0.2 }
"sensor.noise" = { uniform = [0.0, 0.05] }
"water.current.velocity" = { normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }
"""
RUNS = 8  # samples × controllers of TINY


def without_wall_time(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in row.items() if k != WALL_TIME} for row in rows]


def worker_environment() -> dict[str, str]:
    """The environment of every process a test starts: this worktree importable first."""
    return checkout_environment(ROOT)


def stop(process: subprocess.Popen, grace: float = 10.0) -> None:
    """Stop a process started in its own session, and everything it started."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGTERM)
        try:
            process.wait(grace)
        except subprocess.TimeoutExpired:
            pass
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


@pytest.fixture(scope="session")
def tiny_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("campaign") / "tiny.toml"
    path.write_text(TINY)
    return path


def campaign_command(file: Path, out: Path, *extra: str) -> list[str]:
    """The ``uvms campaign`` command line, run by this interpreter."""
    entry = "import sys; from uvms_dyn.cli import main; sys.exit(main(sys.argv[1:]))"
    return [sys.executable, "-c", entry, "campaign", str(file), "--out", str(out), *extra]


class Reference(NamedTuple):
    directory: Path
    rows: list[dict[str, Any]]
    listening: set[tuple[str, int]]
    stdout: str


@pytest.fixture(scope="session")
def reference(tiny_file, tmp_path_factory) -> Reference:
    """``uvms campaign`` of TINY on a LocalCluster of two workers (in a process of its own, as a
    user runs it), with the listening sockets of its process tree seen meanwhile."""
    out = tmp_path_factory.mktemp("reference") / "tiny"
    seen: set[tuple[str, int]] = set()
    process = subprocess.Popen(
        campaign_command(tiny_file, out, "--jobs", "2"),
        env=worker_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        while process.poll() is None:
            seen.update(listening_addresses(process_tree(process.pid)))
            time.sleep(0.1)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        stop(process)
    assert process.returncode == 0, stderr
    return Reference(out, read_table(out / "results.parquet"), seen, stdout)


class ExternalCluster(NamedTuple):
    address: str
    processes: list[subprocess.Popen]
    client: Client


def _scheduler_address(file: Path, timeout: float = 60.0) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            return json.loads(file.read_text())["address"]
        except (OSError, ValueError, KeyError):
            time.sleep(0.1)
    raise AssertionError(f"the scheduler wrote no address to {file} in {timeout:g} s")


@pytest.fixture(scope="package")
def external_cluster(tmp_path_factory) -> Iterator[ExternalCluster]:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, as a user starts them.

    The scheduler allows one worker death per task (a second one is KilledWorker). Package
    scope: the processes stop after the last campaign test.
    """
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    dask = str(Path(sys.executable).with_name("dask"))
    env = {**worker_environment(), "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    local = ["--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"]
    commands = [
        [dask, "scheduler", *local, "--port", "0", "--scheduler-file", str(scheduler_file)],
        *[
            [dask, "worker", "--scheduler-file", str(scheduler_file), "--nthreads", "1", *local,
             "--death-timeout", "60"]
            for _ in range(2)
        ],
    ]  # fmt: skip
    processes: list[subprocess.Popen] = []
    client = None
    try:
        for index, command in enumerate(commands):
            log = (folder / f"process{index}.log").open("w")
            processes.append(
                subprocess.Popen(
                    command, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
                )
            )
            if index == 0:
                address = _scheduler_address(scheduler_file)
        client = Client(address, set_as_default=False)
        client.wait_for_workers(2, timeout=120)
        yield ExternalCluster(address, processes, client)
    finally:
        if client is not None:
            client.close()
        for process in reversed(processes):
            stop(process)
