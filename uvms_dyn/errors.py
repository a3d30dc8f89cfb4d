"""The one exception hierarchy of uvms-dyn and uvms-control.

Every error a user can provoke with bad input is a :class:`UvmsError`. Each
message names what was wrong and where: the file, element, key, argument or
joint, and the value that was received.

    UvmsError
    ├── ModelError          an arm description (URDF + extension elements) is invalid
    ├── InputError          a function received an array of the wrong shape or a non-finite value
    ├── ScenarioError       a scenario file or override is invalid
    ├── ControllerError     unknown controller / option, or invalid controller parameters
    ├── SimulationStopped   a simulation ended early; its partial record is kept
    │   ├── SimulationDiverged     the closed loop left the physically meaningful region
    │   └── SimulationInterrupted  the user pressed Ctrl-C
    ├── RunRecordError      a run directory or record is missing, incomplete or would be overwritten
    ├── ViewerError         the meshcat viewer could not start or show something
    ├── OptionalDependencyError  an optional extra that a function needs is not installed
    └── CampaignError       a campaign file, its output folder or its Dask cluster is unusable
        └── CampaignInterrupted    the user pressed Ctrl-C; the finished runs are stored

Input that is accepted but doubtful (an arm description a careful user would still load, e.g.
an inertia that breaks the triangle inequality) gives a :class:`UvmsWarning` through Python's
:mod:`warnings`; ``load_arm(strict=True)`` and ``--strict`` turn every one into the error.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any


class UvmsError(Exception):
    """Base class of every error raised on purpose by uvms-dyn."""


class UvmsWarning(UserWarning):
    """Base class of every warning uvms-dyn gives on purpose (doubtful but accepted input)."""


class ModelError(UvmsError):
    """An arm description (URDF or its underwater extension elements) is invalid."""


class InputError(UvmsError, ValueError):
    """A function received an argument of the wrong shape, type or a non-finite value."""


class ScenarioError(UvmsError):
    """A scenario file or a ``--set`` override is invalid."""


class ControllerError(UvmsError):
    """An unknown controller or option name, or invalid controller parameters."""


class SimulationStopped(UvmsError):
    """A simulation ended before its duration; the partial record is kept.

    Attributes:
        record: The partial run record up to the stop (its ``status`` says why),
            or None when nothing had been recorded yet.
    """

    def __init__(self, message: str, record: Any = None):
        super().__init__(message)
        self.record = record


class SimulationDiverged(SimulationStopped):
    """The simulation diverged; the partial record is kept, marked diverged."""


class SimulationInterrupted(SimulationStopped):
    """The user interrupted the simulation (Ctrl-C); the partial record is kept."""


class RunRecordError(UvmsError):
    """A run directory or record is missing, incomplete, or would be overwritten."""


class ViewerError(UvmsError):
    """The meshcat viewer could not be started or could not show what was asked."""


class OptionalDependencyError(UvmsError, ImportError):
    """An optional package that a function needs is not installed (the message names its extra)."""


class CampaignError(UvmsError):
    """A campaign file, its output folder or its Dask cluster is invalid or unusable."""


class CalibrationError(UvmsError):
    """A calibration file, its output folder or its stored result is invalid."""


class CampaignInterrupted(CampaignError):
    """The user interrupted a campaign (Ctrl-C); every finished run is stored for ``--resume``."""


def did_you_mean(name: object, valid: Iterable[object]) -> str:
    """The hint ``" (did you mean 'x'?)"`` for the valid name closest to ``name``, else ``""``.

    Every "unknown name" message of the project appends it, so a typo names its fix.
    """
    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
