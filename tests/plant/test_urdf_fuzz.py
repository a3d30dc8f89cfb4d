"""Mutated URDFs: the loader (and the plant built on what it accepts) raises only UvmsErrors.

Hypothesis draws, from a fixed seed, mutations of the shipped arm and of the mixed-joint
arm: an attribute's value replaced by a hostile one, an element's tag or a joint type
swapped, a line deleted or doubled, the file cut short, bytes that are not UTF-8. Every
input either loads (warnings allowed), with a plant that can be built and evaluated, or
raises a :class:`~uvms_dyn.errors.UvmsError`; anything else is a crash.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from uvms_dyn import load_arm
from uvms_dyn.assets import SHIPPED_ARM, shipped_arms
from uvms_dyn.errors import UvmsError, UvmsWarning
from uvms_dyn.plant.dynamics import Plant

SOURCES = {
    "uvms_arm": SHIPPED_ARM.read_text(),
    "mixed_arm": shipped_arms()["mixed_arm"].read_text(),
}
ATTRIBUTE = re.compile(r'(\w+)="([^"]*)"')
TAG = re.compile(r"<(/?)(\w+)")
HOSTILE_VALUES = (
    "", " ", "abc", "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "0", "-0", "-1",
    "0,0,0", "1 2", "1 2 3 4", "0 0 0", "1_0", "0x10", "١", "1e", ".", "+", "1 nan 2",
    "9" * 400, "-0.0 -0.0 -0.0", "package://nowhere/mesh.stl", "../../etc/passwd", "fixed",
    "continuous", "floating", "planar", "prismatic", "ball", "world", "base_link", "claw",
)  # fmt: skip
TAGS = (
    "link", "joint", "inertial", "inertia", "mass", "origin", "axis", "limit", "geometry", "box",
    "cylinder", "sphere", "mesh", "collision", "visual", "robot", "parent", "child",
    "hydrodynamics", "joint_extension", "actuator", "drag", "shape", "volume", "unknown",
)  # fmt: skip
CRASHES = (
    AssertionError, TypeError, ValueError, KeyError, IndexError, AttributeError, Warning,
    RuntimeError, OverflowError, ZeroDivisionError, OSError, UnicodeError, FloatingPointError,
)  # fmt: skip


def mutate(text: str, kind: str, where: float, choice: int) -> str | bytes:
    """One mutation of ``text``: ``kind`` at the relative position ``where`` (0..1)."""
    if kind == "attribute":
        matches = list(ATTRIBUTE.finditer(text))
        match = matches[int(where * len(matches)) % len(matches)]
        value = HOSTILE_VALUES[choice % len(HOSTILE_VALUES)]
        return text[: match.start(2)] + value + text[match.end(2) :]
    if kind == "tag":
        matches = list(TAG.finditer(text))
        match = matches[int(where * len(matches)) % len(matches)]
        return text[: match.start(2)] + TAGS[choice % len(TAGS)] + text[match.end(2) :]
    lines = text.splitlines(keepends=True)
    index = int(where * len(lines)) % len(lines)
    if kind == "delete":
        return "".join(lines[:index] + lines[index + 1 :])
    if kind == "double":
        return "".join(lines[: index + 1] + lines[index:])
    if kind == "truncate":
        return text[: int(where * len(text))]
    data = text.encode()
    position = int(where * len(data))
    return data[:position] + bytes([0xFF, 0xFE, choice % 256]) + data[position:]  # not UTF-8


def load_and_step(path: Path) -> None:
    """Load the URDF; if it loads, build its plant and evaluate one acceleration."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UvmsWarning)
        arm = load_arm(path)
    plant = Plant(arm)
    plant.forward_dynamics(np.zeros(arm.nv), np.zeros(arm.nv), np.zeros(arm.nv))


def outcome(path: Path) -> str:
    """``"loaded"``, ``"error"`` (a UvmsError), or the crash's type and message."""
    try:
        load_and_step(path)
    except UvmsError:
        return "error"
    except CRASHES as exc:
        return f"crash: {type(exc).__name__}: {exc}"
    return "loaded"


MUTATIONS = st.tuples(
    st.sampled_from(sorted(SOURCES)),
    st.sampled_from(["attribute", "attribute", "attribute", "tag", "delete", "double",
                     "truncate", "bytes"]),
    st.floats(0.0, 1.0, allow_nan=False),
    st.integers(0, 10_000),
)  # fmt: skip


@seed(20240615)
@settings(max_examples=320, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mutation=MUTATIONS)
def test_a_mutated_urdf_loads_or_raises_a_uvms_error(tmp_path, mutation):
    source, kind, where, choice = mutation
    mutated = mutate(SOURCES[source], kind, where, choice)
    path = tmp_path / "mutated.urdf"
    if isinstance(mutated, bytes):
        path.write_bytes(mutated)
    else:
        path.write_text(mutated)
    result = outcome(path)
    assert not result.startswith("crash"), f"{kind} mutation of {source}: {result}"


@pytest.mark.parametrize(
    ("kind", "where", "choice", "expected"),
    [
        ("truncate", 0.5, 0, "error"),  # half a file
        ("bytes", 0.5, 0, "error"),  # not UTF-8
        ("attribute", 0.5, 2, "error"),  # an inertia moment 'abc'
        ("double", 0.02, 0, "loaded"),  # a comment line twice
    ],
)
def test_the_mutations_give_both_outcomes(tmp_path, kind, where, choice, expected):
    """The fuzz is not vacuous: mutations that load and mutations that are errors."""
    mutated = mutate(SOURCES["mixed_arm"], kind, where, choice)
    path = tmp_path / "mutated.urdf"
    if isinstance(mutated, bytes):
        path.write_bytes(mutated)
    else:
        path.write_text(mutated)
    assert outcome(path) == expected
