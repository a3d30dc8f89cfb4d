"""Toy evaluations for the engine tests (every worker imports them: the worktree is on its path)."""

from __future__ import annotations

import os
import signal
from pathlib import Path

from uvms_dyn.campaign.engine import Evaluation


def square(x: float) -> Evaluation:
    return Evaluation({"status": "ok", "message": "", "y": x * x})


def fails_once(marker: str) -> Evaluation:
    """Raises on the first call (leaving ``marker``), succeeds on the next."""
    path = Path(marker)
    if not path.exists():
        path.write_text("attempted")
        raise RuntimeError("a transient failure")
    return Evaluation({"status": "ok", "message": "", "y": 1.0})


def always_raises(x: float) -> Evaluation:
    raise ValueError(f"cannot evaluate {x}")


def kills_its_worker(x: float) -> Evaluation:
    os.kill(os.getpid(), signal.SIGKILL)
    raise AssertionError("unreachable")


def bad_status(x: float) -> Evaluation:
    return Evaluation({"status": "great", "message": ""})
