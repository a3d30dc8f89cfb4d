"""The bound analysis on disk: ``bounds.json`` and its figures, in a new or an existing folder."""

from __future__ import annotations

import json
from pathlib import Path

from uvms_dyn.analysis.bounds import BoundsAnalysis
from uvms_dyn.analysis.figures import bounds_figures
from uvms_dyn.experiment.atomic import new_directory
from uvms_dyn.experiment.record import RunRecord, write_run


def write_bounds(
    analysis: BoundsAnalysis,
    out: str | Path,
    force: bool = False,
    record: RunRecord | None = None,
) -> Path:
    """Write ``bounds.json`` and the figures into a new directory (atomically).

    Args:
        analysis: The analysis.
        out: The new directory.
        force: Replace an existing directory.
        record: The analysed run, written as the run directory ``out/run`` (for a run
            simulated by ``uvms bounds``), or None.

    Returns:
        The directory.

    Raises:
        RunRecordError: ``out`` exists and ``force`` is false, or it cannot be written.
    """
    target = Path(out)
    with new_directory(target, force) as staging:
        write_bounds_files(analysis, staging)
        if record is not None:
            write_run(record, staging / "run")
    return target


def write_bounds_summary(analysis: BoundsAnalysis, folder: Path) -> str:
    """Write ``bounds.json`` (the analysis' summary) into an existing folder; return its name."""
    text = json.dumps(analysis.summary(), indent=2, allow_nan=False)
    (folder / "bounds.json").write_text(text + "\n")
    return "bounds.json"


def write_bounds_files(analysis: BoundsAnalysis, folder: Path) -> list[str]:
    """Write ``bounds.json`` and the figures into an existing folder; return the file names."""
    return [write_bounds_summary(analysis, folder), *bounds_figures(analysis, folder)]
