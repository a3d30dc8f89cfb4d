"""The loop's log and what a run keeps of it: every sample, or every K-th and the metric signals.

The compiled loop writes sample k into row ``k % rows`` of a
:class:`~uvms_dyn.experiment.run_arrays.RunLog`. With ``record_every = 1`` the log has a row
per sample of the run and *is* the record: nothing is copied. With ``record_every = K > 1``
the log is a ring of :data:`RING_SAMPLES` rows, and :meth:`Recorder.collect` (called before
the ring wraps) keeps every K-th sample of every field (the stored record) and every sample of
:data:`METRIC_FIELDS`, the signals the paper metrics read, so that the metrics of a decimated
record are those of the full-rate run. A run of N samples then holds N/K record rows and N
rows of 1 + 6n numbers instead of N rows of the whole log.
"""

from __future__ import annotations

import numpy as np

from uvms_dyn.experiment.run_arrays import RunSizes, allocate_log

RING_SAMPLES = 4096
"""Rows of the log's ring when the record is decimated."""
METRIC_FIELDS = ("t", "eta", "eta_measured", "eta_des", "U", "H_hat", "eta_ddot")
"""The log's fields :func:`uvms_dyn.metrics.run_metrics` reads, kept at the full rate."""
VEHICLE_METRIC_FIELDS = ("q", "vehicle_pose")
"""What a floating base's metrics read besides (the joints and the vehicle's pose, for the
tool's position error)."""
THRUSTER_METRIC_FIELDS = ("thrust", "dp_setpoint")
"""What a vehicle in DP adds (the thrusts, and the set-point the vehicle's errors are from)."""


def metric_fields(floating: bool, thrusters: int) -> tuple[str, ...]:
    """The log's fields the metrics of a run read, kept at the full rate.

    :data:`METRIC_FIELDS`; on a floating base :data:`VEHICLE_METRIC_FIELDS` too, and with
    ``thrusters`` at work (a vehicle in DP) :data:`THRUSTER_METRIC_FIELDS`.
    """
    return (
        METRIC_FIELDS
        + (VEHICLE_METRIC_FIELDS if floating else ())
        + (THRUSTER_METRIC_FIELDS if thrusters else ())
    )


class Recorder:
    """The log of a run of ``samples`` controller samples, and what is kept of it.

    Args:
        samples: Controller samples N of the run.
        nv: Plant joints.
        n: Controlled joints.
        record_every: Keep every ``record_every``-th sample (t = 0, K·T_s, 2K·T_s, ...).
        floating: Whether the arm rides a vehicle (the vehicle's pose, twist and
            acceleration are logged; zero-width arrays otherwise).
        thrusters: The number of thrusters at work (a vehicle in DP: the thrusts, the DP's
            wrench and set-point are logged; zero-width arrays without).

    Raises:
        MemoryError: the arrays do not fit in memory.
    """

    def __init__(
        self,
        samples: int,
        nv: int,
        n: int,
        record_every: int = 1,
        floating: bool = False,
        thrusters: int = 0,
    ):
        self.record_every = record_every
        self.metric_fields = metric_fields(floating, thrusters)
        rows = samples if record_every == 1 else min(samples, RING_SAMPLES)
        self.log = allocate_log(RunSizes(rows, nv, n, floating, thrusters))
        self.rows = rows
        self.collected = 0
        self._kept: dict[str, np.ndarray] = {}
        self._full: dict[str, np.ndarray] = {}
        if record_every > 1:
            stored = -(-samples // record_every)
            self._kept = {
                name: np.empty((stored, *value.shape[1:]))
                for name, value in self.log._asdict().items()
            }
            self._full = {
                name: np.empty((samples, *getattr(self.log, name).shape[1:]))
                for name in self.metric_fields
            }

    @property
    def pending_limit(self) -> int:
        """Most samples that may be logged between two :meth:`collect` calls."""
        return self.rows if self.record_every == 1 else max(self.rows // 2, 1)

    def row(self, k: int) -> int:
        """The log row of sample k."""
        return k % self.rows

    def collect(self, count: int) -> None:
        """Keep what the record and the metrics need of samples ``collected`` … count − 1."""
        if self.record_every == 1 or count <= self.collected:
            self.collected = max(count, self.collected)
            return
        samples = np.arange(self.collected, count)
        rows = samples % self.rows
        for name in self.metric_fields:
            self._full[name][samples] = getattr(self.log, name)[rows]
        kept = samples[samples % self.record_every == 0]
        for name, value in self.log._asdict().items():
            self._kept[name][kept // self.record_every] = value[kept % self.rows]
        self.collected = count

    def record_arrays(self, count: int) -> dict[str, np.ndarray]:
        """The stored record's arrays of the first ``count`` samples (views, not copies)."""
        self.collect(count)
        if self.record_every == 1:
            return {name: value[:count] for name, value in self.log._asdict().items()}
        stored = -(-count // self.record_every)
        return {name: value[:stored] for name, value in self._kept.items()}

    def metric_arrays(self, count: int) -> dict[str, np.ndarray]:
        """The metric fields of the first ``count`` samples at the full rate (views).

        :data:`METRIC_FIELDS`, and :data:`VEHICLE_METRIC_FIELDS` on a floating base.
        """
        self.collect(count)
        if self.record_every == 1:
            return {name: getattr(self.log, name)[:count] for name in self.metric_fields}
        return {name: value[:count] for name, value in self._full.items()}
