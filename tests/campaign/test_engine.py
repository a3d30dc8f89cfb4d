"""The evaluation engine with any picklable evaluation (what calibration uses), on the external
cluster: results stored as they complete, retries, failed rows, repeated worker deaths, resume."""

from __future__ import annotations

import pytest

from tests.campaign import toy
from uvms_dyn.campaign.engine import Task, run_tasks
from uvms_dyn.campaign.store import ResultStore
from uvms_dyn.errors import InputError


def _tasks(prefix: str, values) -> list[Task]:
    return [
        Task(f"{prefix}-{i}", {"index": i, "x": float(x)}, float(x)) for i, x in enumerate(values)
    ]


def test_any_evaluation_runs_stores_and_resumes(external_cluster, tmp_path):
    client = external_cluster.client
    store = ResultStore.open(tmp_path / "study", {"hash": "toy-1"})
    first = run_tasks(client, _tasks("toy1", [1, 2, 3]), toy.square, store, progress=False)
    assert first == (3, 0, 0, 0)
    assert [row["y"] for row in store.rows(["toy1-0", "toy1-1", "toy1-2"])] == [1.0, 4.0, 9.0]
    row = store.read("toy1-2")
    assert row["index"] == 2 and row["x"] == 3.0 and row["status"] == "ok"
    assert row["wall_time_s"] >= 0.0

    # A later batch (a new optimizer generation) runs only the new keys.
    second = run_tasks(client, _tasks("toy1", [1, 2, 3, 4, 5]), toy.square, store, progress=False)
    assert second == (5, 0, 0, 3)
    assert store.read("toy1-4")["y"] == 25.0


def test_a_raising_evaluation_is_retried_then_stored_as_failed(external_cluster, tmp_path):
    client = external_cluster.client
    store = ResultStore.open(tmp_path / "study", {"hash": "toy-2"})
    marker = tmp_path / "attempted"
    tasks = [
        Task("toy2-flaky", {"name": "flaky"}, str(marker)),
        Task("toy2-bad", {"name": "bad"}, 3.0),
    ]
    flaky = run_tasks(client, tasks[:1], toy.fails_once, store, retries=1, progress=False)
    assert flaky == (1, 0, 0, 0) and marker.exists()
    bad = run_tasks(client, tasks[1:], toy.always_raises, store, retries=1, progress=False)
    assert bad == (0, 0, 1, 0)
    row = store.read("toy2-bad")
    assert row == {
        "name": "bad", "status": "failed", "message": "ValueError: cannot evaluate 3.0",
        "wall_time_s": None,
    }  # fmt: skip
    # A resumed study runs its failed task again, not its finished one.
    again = run_tasks(client, tasks, toy.always_raises, store, retries=0, progress=False)
    assert again == (1, 0, 1, 1)


def test_repeated_worker_deaths_become_a_failed_row(external_cluster, tmp_path):
    client = external_cluster.client
    store = ResultStore.open(tmp_path / "study", {"hash": "toy-3"})
    tally = run_tasks(
        client, [Task("toy3-0", {}, 0.0)], toy.kills_its_worker, store, progress=False
    )
    assert tally == (0, 0, 1, 0)
    assert store.read("toy3-0")["message"].startswith("KilledWorker")
    client.wait_for_workers(2, timeout=120)  # the nannies restart the killed workers
    assert run_tasks(client, _tasks("toy3b", [2]), toy.square, store, progress=False) == (
        1,
        0,
        0,
        0,
    )


def test_repeated_keys_and_invalid_statuses_are_refused(external_cluster, tmp_path):
    client = external_cluster.client
    store = ResultStore.open(tmp_path / "study", {"hash": "toy-4"})
    twice = [Task("toy4-same", {}, 1.0), Task("toy4-same", {}, 2.0)]
    with pytest.raises(InputError, match="repeated keys"):
        run_tasks(client, twice, toy.square, store, progress=False)
    with pytest.raises(InputError, match="status 'great'"):
        run_tasks(client, [Task("toy4-status", {}, 1.0)], toy.bad_status, store, progress=False)
    assert store.statuses() == {}
