"""A small campaign end to end: a LocalCluster, an external cluster, a killed worker, Ctrl-C and a
killed command, each completed by --resume into the same table."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import dask
import psutil
import pyarrow.csv
import pytest

from tests.campaign.conftest import (
    RUNS,
    campaign_command,
    stop,
    without_wall_time,
    worker_environment,
)
from tests.support.sockets import listening_addresses, process_tree
from uvms_dyn.campaign import run_campaign
from uvms_dyn.campaign.store import read_table
from uvms_dyn.errors import CampaignError
from uvms_dyn.experiment.record import load_run

CONTROLLERS = ("asmc_pid_fat@sim", "pid")
DEADBANDS = tuple(f"actuator.{j}.deadband" for j in ("neck", "shoulder", "elbow", "wrist", "claw"))
DRAWN = (
    "simulation.seed", *DEADBANDS, "sensor.noise",
    "water.current.velocity[0]", "water.current.velocity[1]", "water.current.velocity[2]",
)  # fmt: skip


def test_local_cluster_campaign_end_to_end(reference):
    rows = reference.rows
    assert [(r["sample"], r["controller"]) for r in rows] == [
        (sample, controller) for sample in range(4) for controller in CONTROLLERS
    ]
    assert f"{RUNS} runs: {RUNS} ok, 0 diverged, 0 failed (0 stored before)" in reference.stdout
    assert {r["status"] for r in rows} == {"ok"} and {r["message"] for r in rows} == {""}
    for sample in range(4):  # common random numbers: one draw per sample for both controllers
        first, second = (r for r in rows if r["sample"] == sample)
        assert [first[c] for c in DRAWN] == [second[c] for c in DRAWN]
    assert len({r["simulation.seed"] for r in rows}) == 4
    assert len({r["actuator.neck.deadband"] for r in rows}) == 4
    assert all(2.4 <= r[c] <= 3.6 for r in rows for c in DEADBANDS)  # 3 V ± 20 %, each joint
    assert all(len({r[c] for c in DEADBANDS}) == 5 for r in rows)  # drawn apart per joint
    assert all(0.0 <= r["sensor.noise"] <= 0.05 for r in rows)
    assert all(r["water.current.velocity[2]"] == 0.0 for r in rows)  # standard deviation 0
    metrics = [c for c in rows[0] if c.startswith(("overshoot_", "steady_state_", "voltage_sd_"))]
    assert len(metrics) == 4 * 4
    for row in rows:
        assert all(row[c] >= 0.0 for c in metrics)
        assert row["wall_time_s"] > 0.0
        assert (row["H_error_rms_neck"] is not None) == (row["controller"] == "asmc_pid_fat@sim")
    csv = pyarrow.csv.read_csv(reference.directory / "results.csv")
    assert csv.num_rows == RUNS and csv.column_names == list(rows[0])

    statistics = json.loads((reference.directory / "statistics.json").read_text())
    comparisons = statistics["comparisons"]
    # one pair x (overshoot, two steady-state errors, voltage SD, SDDCV, SDDCV rate) x 4 joints;
    # H_error_rms has no pid values, so it is not compared
    assert statistics["tests"] == len(comparisons) == 24
    assert {(c["a"], c["b"]) for c in comparisons} == {CONTROLLERS}
    assert all(c["n"] == 4 and c["p_holm"] >= c["p_value"] for c in comparisons)
    assert [a["ok"] for a in statistics["arms"]] == [4, 4]
    report = (reference.directory / "report.md").read_text()
    assert "| paper_step1 | asmc_pid_fat@sim | pid | overshoot [deg] | neck | 4 |" in report
    figure = reference.directory / "figures" / "paper_step1_overshoot_differences.png"
    assert figure.read_bytes()[:4] == b"\x89PNG" and f"figures/{figure.name}" in report


def test_the_local_cluster_listens_on_127_0_0_1_only(reference):
    assert reference.listening, "no listening socket seen while the cluster ran"
    assert {host for host, _ in reference.listening} == {"127.0.0.1"}


def test_an_external_cluster_gives_the_same_table(reference, tiny_file, external_cluster, tmp_path):
    out = tmp_path / "tiny"
    run_campaign(tiny_file, out, scheduler=external_cluster.address, progress=False)
    assert without_wall_time(read_table(out / "results.parquet")) == without_wall_time(
        reference.rows
    )
    ours = json.loads((out / "statistics.json").read_text())
    assert ours == json.loads((reference.directory / "statistics.json").read_text())
    pids = [pid for process in external_cluster.processes for pid in process_tree(process.pid)]
    listening = listening_addresses(pids)
    assert len(listening) >= 3 and {host for host, _ in listening} == {"127.0.0.1"}

    again = run_campaign(
        tiny_file, out, scheduler=external_cluster.address, resume=True, progress=False
    )
    assert again.tally == (RUNS, 0, 0, RUNS)  # every run was stored: none ran again
    assert without_wall_time(read_table(out / "results.parquet")) == without_wall_time(
        reference.rows
    )


def test_a_killed_worker_costs_only_its_run(reference, tiny_file, external_cluster, tmp_path):
    client = external_cluster.client
    client.wait_for_workers(2, timeout=120)
    out = tmp_path / "tiny"
    with ThreadPoolExecutor(1) as pool:
        running = pool.submit(
            run_campaign, tiny_file, out, scheduler=external_cluster.address, progress=False
        )
        victim = None
        deadline = time.monotonic() + 120
        while victim is None and not running.done():
            assert time.monotonic() < deadline, "no task was seen running"
            busy = [address for address, keys in client.processing().items() if keys]
            if busy:
                victim = client.run(os.getpid, workers=busy[:1])[busy[0]]
                stored = len(list((out / "rows").glob("*.json")))
                os.kill(victim, signal.SIGKILL)
            else:
                time.sleep(0.02)
        result = running.result(timeout=300)
    assert victim is not None and stored < RUNS, "the worker was killed after the campaign"
    assert not psutil.pid_exists(victim) or psutil.Process(victim).status() == "zombie"
    assert result.tally == (RUNS, 0, 0, 0)
    assert without_wall_time(read_table(out / "results.parquet")) == without_wall_time(
        reference.rows
    )


def _start(command: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        command, env=worker_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, start_new_session=True,
    )  # fmt: skip


def _stored(out: Path) -> list[Path]:
    return sorted((out / "rows").glob("*.json")) if (out / "rows").is_dir() else []


def _wait_for_rows(out: Path, count: int, process: subprocess.Popen) -> None:
    deadline = time.monotonic() + 180
    while len(_stored(out)) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, f"fewer than {count} rows after 180 s"
        time.sleep(0.05)


def _session_processes(session: int) -> list[psutil.Process]:
    """Live (non-zombie) processes of a session."""
    found = []
    for process in psutil.process_iter(["status"]):
        try:
            if os.getsid(process.pid) == session and process.info["status"] != "zombie":
                found.append(process)
        except (OSError, psutil.Error):
            continue
    return found


def test_ctrl_c_then_a_killed_command_then_resume(reference, tiny_file, external_cluster, tmp_path):
    """Ctrl-C of the command on its local cluster, then SIGKILL of the command while it runs on
    the external cluster, then --resume there: every run exactly once, the reference table."""
    out = tmp_path / "tiny"
    first = _start(campaign_command(tiny_file, out, "--jobs", "1"))
    try:
        _wait_for_rows(out, 1, first)
        os.killpg(first.pid, signal.SIGINT)  # a terminal's Ctrl-C reaches the whole group
        _, stderr = first.communicate(timeout=120)
    finally:
        stop(first)
    assert first.returncode == 130, stderr
    assert stderr.strip().count("\n") == 0 and "continue with --resume" in stderr
    deadline = time.monotonic() + 30
    while _session_processes(first.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _session_processes(first.pid)  # the local cluster's workers are gone too
    interrupted = _stored(out)
    assert 1 <= len(interrupted) < RUNS
    assert len(read_table(out / "results.parquet")) == len(interrupted)  # consistent tables
    assert not list((out / "rows").glob(".*"))

    on_cluster = ("--resume", "--scheduler", external_cluster.address)
    second = _start(campaign_command(tiny_file, out, *on_cluster))
    try:
        _wait_for_rows(out, len(interrupted) + 1, second)
        os.killpg(second.pid, signal.SIGKILL)
        second.wait(60)
    finally:
        stop(second)
    assert len(_stored(out)) < RUNS, "the command was killed after the campaign"

    third = subprocess.run(
        campaign_command(tiny_file, out, *on_cluster), env=worker_environment(),
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert third.returncode == 0, third.stderr
    assert f"{RUNS} runs: {RUNS} ok, 0 diverged, 0 failed" in third.stdout
    rows = read_table(out / "results.parquet")
    assert len(_stored(out)) == RUNS
    assert len({(r["sample"], r["controller"]) for r in rows}) == len(rows) == RUNS
    assert without_wall_time(rows) == without_wall_time(reference.rows)


@pytest.mark.parametrize(
    ("scheduler", "message"),
    [
        ("tcp://127.0.0.1:{port}", "cannot reach the Dask scheduler tcp://127.0.0.1:"),
        ("tcp://127.0.0.1:port", "not a scheduler address"),
        ("udp://127.0.0.1:{port}", "not a scheduler address"),
    ],
)
def test_an_unreachable_scheduler_is_one_line_and_writes_nothing(
    tiny_file, tmp_path, scheduler, message
):
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    out = tmp_path / "never"
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        with pytest.raises(CampaignError, match=message) as caught:
            run_campaign(tiny_file, out, scheduler=scheduler.format(port=port), progress=False)
    assert "\n" not in str(caught.value)
    assert not out.exists()


def test_jobs_with_a_scheduler_is_refused(tiny_file, tmp_path):
    with pytest.raises(CampaignError, match="--jobs 2 with --scheduler"):
        run_campaign(tiny_file, tmp_path / "never", jobs=2, scheduler="tcp://127.0.0.1:1")
    assert not (tmp_path / "never").exists()


SWEEP = """
name = "omega"
scenario = "paper_sine"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 2
seed = 4
[perturb]
"sensor.noise" = { uniform = [0.0, 0.05] }
[sweep]
"controllers.options.asmc_pid_fat.omega" = [0.1, 0.5]
"""


def test_a_grid_sweep_end_to_end(external_cluster, tmp_path):
    path = tmp_path / "omega.toml"
    path.write_text(SWEEP)
    out = tmp_path / "omega"
    result = run_campaign(
        path, out, scheduler=external_cluster.address, keep_records=True, progress=False
    )
    assert result.tally == (6, 0, 0, 0)  # per sample: asmc_pid_fat at 2 points, pid once
    rows = read_table(out / "results.parquet")
    records = sorted((out / "records").iterdir())
    assert [r.name for r in records] == sorted(p.stem for p in (out / "rows").glob("*.json"))
    assert load_run(records[0]).samples == 101  # 1 s at 10 ms
    key = "controllers.options.asmc_pid_fat.omega"
    assert [(r["controller"], r["sweep_point"], r[key]) for r in rows[:3]] == [
        ("asmc_pid_fat@sim", 0, 0.1), ("asmc_pid_fat@sim", 1, 0.5), ("pid", None, None),
    ]  # fmt: skip
    assert rows[0]["mate_neck"] != rows[1]["mate_neck"]  # omega changes the run
    statistics = json.loads((out / "statistics.json").read_text())
    kinds = {(c["kind"], c["a"], c["b"]) for c in statistics["comparisons"]}
    assert kinds == {
        ("controllers", "asmc_pid_fat@sim #0", "pid"),
        ("controllers", "asmc_pid_fat@sim #1", "pid"),
        ("sweep", "asmc_pid_fat@sim #0", "asmc_pid_fat@sim #1"),
    }
    figure = out / "figures" / f"paper_sine_asmc_pid_fat@sim_{key.replace('.', '_')}_sweep.png"
    assert figure.read_bytes()[:4] == b"\x89PNG"
    assert "## Sweep points" in (out / "report.md").read_text()


STUDY = """
name = "study"
scenario = "paper_step1"
duration = 1.0
controllers = ["asmc_pid_fat@sim", "pid"]
samples = 2
seed = 6
sweep_points = 3
[perturb]
"hydro.volume" = { relative = 0.3 }
"actuator.elbow.no_load_speed" = { relative = 0.2 }
"payload.mass" = { uniform = [0.0, 1.0] }
[sweep]
"controllers.options.asmc_pid_fat.omega" = { each = [0.1], lhs = [0.1, 0.4] }
"controllers.options.asmc_pid_fat.m" = { each = [3], lhs = [3, 5], integer = true }
[[claims]]
source = "Table 2"
scenario = "paper_step1"
metrics = ["overshoot", "steady_state_error"]
lower = "asmc_pid_fat@sim"
than = "pid"
paper = "table2"
"""


def test_one_at_a_time_and_latin_hypercube_with_claims_end_to_end(external_cluster, tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(STUDY)
    out = tmp_path / "study"
    result = run_campaign(path, out, scheduler=external_cluster.address, progress=False)
    # per sample: asmc_pid_fat at 6 points (nominal, 2 one at a time, 3 LHS), pid once
    assert result.tally.total == 14 and result.tally.failed == 0
    rows = read_table(out / "results.parquet")
    assert [r["sweep_point"] for r in rows[:7]] == [0, 1, 2, 3, 4, 5, None]
    m = "controllers.options.asmc_pid_fat.m"
    assert rows[0][m] is None and rows[2][m] == 3 and all(3 <= r[m] <= 5 for r in rows[3:6])
    assert {"hydro.neck_link.volume", "hydro.claw_link.volume", "payload.mass"} <= set(rows[0])
    statistics = json.loads((out / "statistics.json").read_text())
    sweep = [(c["a"], c["b"]) for c in statistics["comparisons"] if c["kind"] == "sweep"]
    assert set(sweep) == {("asmc_pid_fat@sim #1", "asmc_pid_fat@sim #0"),
                          ("asmc_pid_fat@sim #2", "asmc_pid_fat@sim #0")}  # fmt: skip
    correlations = statistics["correlations"]
    assert correlations and {c["key"] for c in correlations} <= {m, m.replace(".m", ".omega")}
    assert all(c["n"] == 6 for c in correlations)  # 3 LHS points x 2 samples
    (claim,) = statistics["claims"]
    # the swept controller's nominal point stands for it; n = 2 shows nothing
    assert [(r["verdict"], r["n"]) for r in claim["results"]] == [("not shown", 2)] * 8
    report = (out / "report.md").read_text()
    assert "## Claims of the paper" in report and "## Rank correlations" in report
    assert "| 1 | each | 0.1 | – |" in report  # the sweep table
    figures = {p.name for p in (out / "figures").iterdir()}
    slug = "paper_step1_asmc_pid_fat@sim_controllers_options_asmc_pid_fat"
    assert {f"{slug}_m_sweep.png", f"{slug}_m_lhs.png", f"{slug}_omega_lhs.png"} <= figures
