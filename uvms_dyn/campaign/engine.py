"""The evaluation engine: many independent tasks on Dask distributed, results stored as they finish.

An evaluation is any picklable module-level function ``evaluate(payload) -> Evaluation``;
a :class:`Task` names one call by a content key. :func:`run_tasks` submits every task
the store does not hold yet (one Dask task per key, ``retries`` for an exception), and
writes each result to the :class:`~uvms_dyn.campaign.store.ResultStore` the moment it
completes, with a progress bar (ETA; ok / diverged / failed counts). A task that still
raises after its retries, and a task whose workers kept dying (Dask's ``KilledWorker``),
becomes a ``failed`` row with the message; the other tasks go on. A worker that dies
costs at most the task it was running: Dask reschedules it. Ctrl-C cancels what is
left and re-raises ``KeyboardInterrupt``; every row written so far is whole.

:func:`dask_client` gives the cluster: by default a ``LocalCluster`` of single-threaded
worker processes bound to 127.0.0.1 (its HTTP endpoint on a free port of 127.0.0.1),
or an existing scheduler's address. The local workers ignore Ctrl-C, which the client
handles. A resumed study re-runs its ``failed`` rows and
skips the ``ok`` and ``diverged`` ones.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import time
from collections import Counter
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import dask
from distributed import Client, LocalCluster, as_completed
from distributed.comm.addressing import get_address_host_port
from tqdm import tqdm

from uvms_dyn.campaign.store import ResultStore
from uvms_dyn.errors import CampaignError, InputError

STATUSES = ("ok", "diverged", "failed")
"""A row's status: the evaluation completed, the simulated system diverged, or it failed."""
FINAL = ("ok", "diverged")
"""Statuses a resumed study keeps (a ``failed`` task is run again)."""
WALL_TIME = "wall_time_s"
"""The column of a task's wall time [s] in its worker (null for a failed task)."""


@dataclass(frozen=True)
class Task:
    """One evaluation: a content key, the columns that name it, and the evaluation's argument.

    Attributes:
        key: Unique key (a file name): the Dask key and the store's row name.
        identity: Columns every row of this task carries, a failed one too.
        payload: The picklable argument handed to the evaluation function.
    """

    key: str
    identity: Mapping[str, Any]
    payload: Any


@dataclass(frozen=True)
class Evaluation:
    """What an evaluation returns.

    Attributes:
        row: Flat result columns, with ``status`` (one of :data:`STATUSES`) and ``message``.
        artifact: Anything the client should receive besides the row (e.g. a run record
            to keep), or None.
    """

    row: Mapping[str, Any]
    artifact: Any = field(default=None, compare=False)


class Tally(NamedTuple):
    """Row counts of one :func:`run_tasks` call (stored before it included)."""

    ok: int
    diverged: int
    failed: int
    skipped: int

    @property
    def total(self) -> int:
        """Tasks with a row."""
        return self.ok + self.diverged + self.failed


@contextlib.contextmanager
def dask_client(jobs: int | None = None, scheduler: str | None = None) -> Iterator[Client]:
    """A Dask client: on a new local cluster, or connected to a running scheduler.

    Args:
        jobs: Worker processes of the local cluster (default: one per CPU core), each
            single-threaded. Not allowed with ``scheduler``.
        scheduler: Address of a running scheduler (``tcp://host:port``); its workers
            must have this project importable.

    Raises:
        InputError: ``jobs`` is not an integer >= 1.
        CampaignError: ``jobs`` with ``scheduler``, or the scheduler cannot be reached
            within Dask's connect timeout (``distributed.comm.timeouts.connect``).
    """
    if scheduler is not None:
        if jobs is not None:
            raise CampaignError(
                f"--jobs {jobs} with --scheduler {scheduler}: the cluster's own workers run "
                "the tasks; start more workers there instead"
            )
        try:
            get_address_host_port(scheduler)
        except (ValueError, TypeError) as exc:
            raise CampaignError(
                f"--scheduler {scheduler}: not a scheduler address such as "
                f"tcp://127.0.0.1:8786 ({exc})"
            ) from None
        timeout = dask.config.get("distributed.comm.timeouts.connect")
        try:
            client = Client(scheduler, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            message = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise CampaignError(f"cannot reach the Dask scheduler {scheduler}: {message}") from None
        with client:
            yield client
        return
    workers = (os.cpu_count() or 1) if jobs is None else jobs
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"jobs: expected an integer >= 1 (worker processes), got {jobs!r}")
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.ERROR,
            preload=[__name__],
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        yield client


def dask_setup(worker: Any) -> None:
    """Dask preload hook of the local cluster's workers: leave Ctrl-C to the client.

    A terminal's Ctrl-C reaches every process of the command; the client cancels the
    tasks and closes the cluster, so the workers ignore it instead of dying mid-task.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _timed(evaluate: Callable[[Any], Evaluation], payload: Any) -> tuple[Evaluation, float]:
    """Run one evaluation in a worker; return it with its wall time [s]."""
    start = time.perf_counter()
    evaluation = evaluate(payload)
    return evaluation, time.perf_counter() - start


def run_tasks(
    client: Client,
    tasks: Sequence[Task],
    evaluate: Callable[[Any], Evaluation],
    store: ResultStore,
    *,
    retries: int = 1,
    progress: bool | None = None,
    keep: Callable[[str, Any], None] | None = None,
    description: str = "runs",
) -> Tally:
    """Evaluate every task the store does not hold as ok or diverged; store each row.

    A row is ``{**task.identity, **evaluation.row, "wall_time_s": seconds}``; a task
    that failed is ``{**task.identity, "status": "failed", "message": ..., "wall_time_s":
    None}``.

    Args:
        client: The Dask client (:func:`dask_client`).
        tasks: The tasks, unique keys.
        evaluate: Picklable module-level function ``evaluate(task.payload) -> Evaluation``,
            run in a worker. Exceptions are retried, then stored as failed rows.
        store: Where rows go (written by this process, as each task completes).
        retries: Extra attempts of a task that raised.
        progress: Show a progress bar on stderr (default: when stderr is a terminal).
        keep: ``keep(key, artifact)``, called here for each evaluation with an artifact.
        description: The progress bar's label.

    Returns:
        Counts of the tasks' rows by status, and how many were stored already.

    Raises:
        InputError: two tasks share a key, or an evaluation returned no valid status.
        KeyboardInterrupt: Ctrl-C (what is left is cancelled; stored rows are whole).
    """
    keys = [task.key for task in tasks]
    if len(set(keys)) != len(keys):
        repeated = sorted({key for key in keys if keys.count(key) > 1})
        raise InputError(f"tasks: repeated keys {repeated[:3]}")
    stored = store.statuses()
    counts = Counter(stored[key] for key in keys if stored.get(key) in FINAL)
    pending = [task for task in tasks if stored.get(task.key) not in FINAL]
    skipped = len(tasks) - len(pending)
    bar = tqdm(
        total=len(tasks), initial=skipped, desc=description, unit="run",
        disable=None if progress is None else not progress, dynamic_ncols=True,
    )  # fmt: skip
    futures = {
        client.submit(
            _timed, evaluate, task.payload, key=task.key, retries=retries, pure=False
        ): task
        for task in pending
    }
    try:
        for future in as_completed(list(futures), loop=client.loop):
            task = futures.pop(future)
            row, artifact = _outcome(task, future)
            store.write(task.key, row)
            if keep is not None and artifact is not None:
                keep(task.key, artifact)
            counts[row["status"]] += 1
            future.release()
            bar.set_postfix({status: counts[status] for status in STATUSES}, refresh=False)
            bar.update(1)
    except BaseException:  # Ctrl-C, or an evaluation that broke its contract
        client.cancel(list(futures))
        raise
    finally:
        bar.close()
    return Tally(counts["ok"], counts["diverged"], counts["failed"], skipped)


def _outcome(task: Task, future: Any) -> tuple[dict[str, Any], Any]:
    """The row (and artifact) of a completed future: its evaluation, or a failed row."""
    if future.status == "finished":
        evaluation, seconds = future.result()
        row = {**task.identity, **evaluation.row, WALL_TIME: seconds}
        if row.get("status") not in STATUSES:
            raise InputError(
                f"task {task.key!r}: the evaluation returned status {row.get('status')!r}, "
                f"expected one of {STATUSES}"
            )
        return row, evaluation.artifact
    error = future.exception() if future.status == "error" else None
    message = f"{type(error).__name__}: {error}" if error is not None else future.status
    return {**task.identity, "status": "failed", "message": message, WALL_TIME: None}, None
