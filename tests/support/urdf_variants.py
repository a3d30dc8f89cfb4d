"""Variants of the shipped URDF for the reader's tests: one text replaced, and line lookup."""

from __future__ import annotations

from pathlib import Path

from uvms_dyn.assets import SHIPPED_ARM

SHIPPED_TEXT = SHIPPED_ARM.read_text()


def variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    """Write the shipped URDF with ``old`` replaced by ``new`` (which must occur)."""
    assert SHIPPED_TEXT.count(old) >= count, f"fixture text not found: {old!r}"
    path = tmp_path / "variant.urdf"
    path.write_text(SHIPPED_TEXT.replace(old, new, count))
    return path


def line_of(path: Path, needle: str) -> int:
    """The first line number (1-based) of ``path`` that contains ``needle``."""
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)
