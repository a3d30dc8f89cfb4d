"""Argument checks at the public boundary, shared by the plant and the controllers.

Each check converts its input to a float array and raises :class:`InputError`
naming the argument, the expected shape and what was received, instead of
letting a shape or NaN problem surface deep inside numpy or Pinocchio.
"""

from __future__ import annotations

import math

import numpy as np

from uvms_dyn.errors import InputError


def vector(name: str, value: object, size: int) -> np.ndarray:
    """Return ``value`` as a finite float vector of shape (size,).

    Args:
        name: Argument name used in the error message, e.g. ``"q"``.
        value: Anything ``np.asarray`` accepts.
        size: Required length.

    Returns:
        A float64 array of shape (size,). A new array when a conversion was
        needed, else the input itself.

    Raises:
        InputError: Wrong shape, non-numeric entries, or a NaN/inf entry (the
            message gives the first offending index and value).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected {size} numbers, got {value!r} ({exc})") from None
    if array.shape != (size,):
        raise InputError(f"{name}: expected shape ({size},), got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        index = int(np.flatnonzero(~np.isfinite(array))[0])
        raise InputError(f"{name}: entry {index} is {array[index]}, expected a finite number")
    return array


def positive(name: str, value: object) -> float:
    """Return ``value`` as a float after checking it is finite and > 0.

    Raises:
        InputError: ``value`` is not a finite number > 0 (a string or bool is not one).
    """
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool | str) or not np.isfinite(number) or number <= 0.0:
        raise InputError(f"{name}: expected a finite number > 0, got {value!r}")
    return number
