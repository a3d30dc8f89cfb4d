"""The calibration's door to the campaign engine: candidates in, stored rows out, one bar.

Every stage of a calibration hands its batch of candidates to :meth:`Runner.rows`, which
runs the ones the store does not hold as one :func:`~uvms_dyn.campaign.engine.run_tasks`
call on the Dask client (one engine, one store for campaigns and calibrations) and reads
every row back from the store. A candidate's key is its content hash, so a resumed
calibration, which asks for the same candidates in the same order, reads what is stored
and runs only the rest. The one progress bar counts the calibration's evaluations and
shows the stage and the best objective so far.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from distributed import Client
from tqdm import tqdm

from uvms_dyn.calibrate.evaluation import Candidate, evaluate
from uvms_dyn.campaign.engine import Evaluation, Task, run_tasks
from uvms_dyn.campaign.store import ResultStore


class Runner:
    """Runs candidates through the engine and keeps the counts.

    Args:
        client: The Dask client.
        store: The calibration's store.
        progress: Show the progress bar (default: when stderr is a terminal).
        evaluate: The evaluation function (a module-level ``evaluate(candidate) ->
            Evaluation``): the simulation by default, a toy in the tests.

    Attributes:
        evaluations: Candidates asked for so far (repeats included).
        simulated: Of those, the ones simulated by this process (not read from the store).
        seconds: Wall time spent in :meth:`rows` [s].
    """

    def __init__(
        self,
        client: Client,
        store: ResultStore,
        progress: bool | None = None,
        evaluate: Callable[[Candidate], Evaluation] = evaluate,
    ):
        self.client, self.store, self.evaluate = client, store, evaluate
        self.bar = tqdm(
            desc="calibrate", unit="run", disable=None if progress is None else not progress,
            dynamic_ncols=True,
        )  # fmt: skip
        self.evaluations = 0
        self.simulated = 0
        self.seconds = 0.0

    def rows(self, candidates: Sequence[Candidate], stage: str) -> list[dict[str, Any]]:
        """The stored row of every candidate (running those not stored), in order.

        Args:
            candidates: The batch.
            stage: A label kept in the rows of the candidates run now.
        """
        start = time.perf_counter()
        unique: dict[str, Candidate] = {}
        for candidate in candidates:
            unique.setdefault(candidate.key(), candidate)
        tasks = [Task(key, {"stage": stage}, c) for key, c in unique.items()]
        tally = run_tasks(self.client, tasks, self.evaluate, self.store, progress=False)
        self.simulated += tally.total - tally.skipped
        rows = {key: self.store.read(key) for key in unique}
        self.evaluations += len(candidates)
        self.seconds += time.perf_counter() - start
        self.bar.update(len(candidates))
        return [dict(rows[c.key()] or {"status": "failed"}) for c in candidates]

    def status(self, stage: str, best: float | None = None) -> None:
        """Show the stage (and the best objective so far) on the bar."""
        postfix = {"stage": stage}
        if best is not None:
            postfix["best"] = f"{best:.3f}"
        self.bar.set_postfix(postfix, refresh=True)

    def close(self) -> None:
        """Close the progress bar."""
        self.bar.close()
