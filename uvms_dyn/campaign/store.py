"""The resumable result store: one small file per finished task, consolidated into a table.

A store is a folder::

    DIR/manifest.json        what the folder holds: kind, content hash, description
    DIR/rows/<key>.json      one finished task (a flat row), written atomically
    DIR/results.parquet      the consolidated table (pyarrow), and the same as
    DIR/results.csv          CSV: one row per task, in the caller's task order

Each row file is written to a hidden temporary file and renamed into place, so a
killed writer leaves either the whole row or none of it, and a task key names at most
one file: nothing is duplicated, and a task whose file exists is done. The tables are
rebuilt from the row files (also atomically), so they can always be regenerated.
Reopening a folder (``resume``) requires the same manifest hash: a folder never mixes
two studies. The store knows rows, not campaigns, so any evaluation engine (campaigns,
calibration) can keep its results here.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.csv
import pyarrow.parquet

from uvms_dyn.errors import CampaignError, InputError

MANIFEST = "manifest.json"
ROWS = "rows"
TABLE = "results"


class ResultStore:
    """Rows of finished tasks under a folder (see the module docstring for the layout).

    Open one with :meth:`open`; the constructor only names the folder.

    Args:
        directory: The store's folder.
    """

    def __init__(self, directory: str | Path):
        self.directory = Path(directory)
        self.rows_dir = self.directory / ROWS

    @classmethod
    def open(
        cls, directory: str | Path, manifest: Mapping[str, Any], resume: bool = False
    ) -> ResultStore:
        """Create a store, or reopen one holding the same study.

        Args:
            directory: The folder (created with its parents when missing).
            manifest: JSON-ready data naming the study; its ``"hash"`` must equal the
                stored manifest's to reopen (the rest is rewritten, e.g. a new sample count).
            resume: Reopen an existing folder (otherwise an existing folder is refused).

        Raises:
            CampaignError: the folder exists without ``resume``, holds another study (a
                different hash), is not a store, or cannot be written.
        """
        store = cls(directory)
        path = store.directory / MANIFEST
        if store.directory.exists():
            if not resume:
                raise CampaignError(
                    f"{store.directory}: already exists; pass --resume to continue it, "
                    "or choose another --out"
                )
            if path.is_file():
                stored = json.loads(path.read_text(encoding="utf-8"))
                if stored.get("hash") != manifest.get("hash"):
                    raise CampaignError(
                        f"{store.directory}: holds another study (hash {stored.get('hash')}, "
                        f"this one {manifest.get('hash')}); choose another --out"
                    )
            elif store.directory.is_dir() and any(store.directory.iterdir()):
                raise CampaignError(f"{store.directory}: not a result store (no {MANIFEST})")
        try:
            store.rows_dir.mkdir(parents=True, exist_ok=True)
            for stale in store.rows_dir.glob(".*.tmp"):
                stale.unlink()
            _write_atomic(path, json.dumps(_plain(manifest), indent=2) + "\n")
        except OSError as exc:
            raise CampaignError(f"{store.directory}: cannot write the store: {exc}") from None
        return store

    def _row_path(self, key: str) -> Path:
        if not key or "/" in key or key.startswith("."):
            raise InputError(f"task key {key!r}: expected a non-empty file name not starting '.'")
        return self.rows_dir / f"{key}.json"

    def write(self, key: str, row: Mapping[str, Any]) -> None:
        """Store the row of task ``key`` (replacing an earlier one), atomically.

        Args:
            key: The task key (a file name).
            row: Flat mapping column → None, bool, int, float (NaN/inf stored as null) or str.

        Raises:
            InputError: a value of another type (the message names the column).
        """
        for column, value in row.items():
            if not isinstance(value, None | bool | int | float | str | np.generic):
                raise InputError(
                    f"row {key!r}: column {column!r} holds a {type(value).__name__}; "
                    "expected None, bool, int, float or str"
                )
        _write_atomic(self._row_path(key), json.dumps(_plain(row), allow_nan=False) + "\n")

    def read(self, key: str) -> dict[str, Any] | None:
        """The stored row of task ``key``, or None."""
        path = self._row_path(key)
        return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None

    def statuses(self) -> dict[str, str]:
        """Every stored task key → the ``status`` column of its row."""
        out = {}
        for path in sorted(self.rows_dir.glob("*.json")):
            if not path.name.startswith("."):
                out[path.stem] = str(json.loads(path.read_text(encoding="utf-8")).get("status"))
        return out

    def rows(self, keys: Iterable[str]) -> list[dict[str, Any]]:
        """The stored rows of ``keys`` (in that order), skipping keys not stored."""
        found = (self.read(key) for key in keys)
        return [row for row in found if row is not None]

    def write_table(
        self, rows: Sequence[Mapping[str, Any]], columns: Sequence[str], name: str = TABLE
    ) -> tuple[Path, Path]:
        """Write ``DIR/<name>.parquet`` and ``DIR/<name>.csv`` (atomically), one line per row.

        Args:
            rows: The rows, in table order.
            columns: Column order; a row lacking a column gets null there.
            name: File name of both tables, without suffix.

        Returns:
            The Parquet and CSV paths.
        """
        table = pa.table(
            {column: pa.array([row.get(column) for row in rows]) for column in columns}
        )
        paths = (self.directory / f"{name}.parquet", self.directory / f"{name}.csv")
        writers = (pyarrow.parquet.write_table, pyarrow.csv.write_csv)
        for path, writer in zip(paths, writers, strict=True):
            staging = path.with_name(f".{path.name}.tmp")
            writer(table, str(staging))
            os.replace(staging, path)
        return paths


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a Parquet table written by :meth:`ResultStore.write_table`."""
    return pyarrow.parquet.read_table(str(path)).to_pylist()


def _plain(value: Any) -> Any:
    """JSON-ready data: numpy scalars become Python's, NaN and inf become None."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a hidden temporary file renamed into place."""
    descriptor, staging = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(descriptor, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise
