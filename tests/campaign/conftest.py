"""Shared fixtures: a small campaign, its reference run on a LocalCluster, and a Dask cluster
started as separate processes (one scheduler, two workers) on 127.0.0.1."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, NamedTuple

import pytest
from distributed import Client

from tests.support.sockets import listening_addresses, process_tree
from uvms_dyn.campaign import run_campaign
from uvms_dyn.campaign.engine import WALL_TIME
from uvms_dyn.campaign.store import read_table

ROOT = Path(__file__).resolve().parents[2]
RESAMPLES = 999
TINY = """
name = "tiny"
scenario = "paper_step1"
duration = 2.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 4
seed = 3
[perturb]
"actuator.deadband" = { relative = 0.2, shared = true }
"sensor.noise" = { uniform = [0.0, 0.05] }
"water.current.velocity" = { normal = [[0.1, 0.0, 0.0], [0.05, 0.05, 0.0]] }
"""
RUNS = 8  # samples × controllers of TINY


def without_wall_time(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [{k: v for k, v in row.items() if k != WALL_TIME} for row in rows]


def worker_environment() -> dict[str, str]:
    """The environment of every process a test starts: this worktree importable first."""
    paths = [str(ROOT), str(ROOT / "control"), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}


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


class Reference(NamedTuple):
    directory: Path
    rows: list[dict[str, Any]]
    listening: set[tuple[str, int]]
    result: Any


@pytest.fixture(scope="session")
def reference(tiny_file, tmp_path_factory) -> Reference:
    """TINY on a LocalCluster of two workers, with the listening sockets seen meanwhile."""
    out = tmp_path_factory.mktemp("reference") / "tiny"
    seen: set[tuple[str, int]] = set()
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            seen.update(listening_addresses(process_tree(os.getpid())))
            time.sleep(0.1)

    watcher = threading.Thread(target=watch)
    watcher.start()
    try:
        result = run_campaign(tiny_file, out, jobs=2, progress=False, resamples=RESAMPLES)
    finally:
        done.set()
        watcher.join()
    return Reference(out, read_table(out / "results.parquet"), seen, result)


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


@pytest.fixture(scope="session")
def external_cluster(tmp_path_factory) -> Iterator[ExternalCluster]:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1, as a user starts them.

    The scheduler allows one worker death per task (a second one is KilledWorker).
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
