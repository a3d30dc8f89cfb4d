"""The result store: atomic rows, statuses, tables, and the folder rules of resume."""

from __future__ import annotations

import math

import numpy as np
import pyarrow.csv
import pytest

from uvms_dyn.campaign.store import ResultStore, read_table
from uvms_dyn.errors import CampaignError, InputError


def test_rows_are_stored_read_and_tabled_in_the_given_order(tmp_path):
    store = ResultStore.open(tmp_path / "study", {"hash": "h1", "what": "test"})
    store.write("b", {"status": "ok", "x": np.float64(2.5), "n": np.int64(3), "flag": True})
    store.write("a", {"status": "failed", "x": math.nan, "message": "boom"})
    assert store.statuses() == {"a": "failed", "b": "ok"}
    assert store.read("a") == {"status": "failed", "x": None, "message": "boom"}  # NaN → null
    assert store.read("missing") is None
    rows = store.rows(["b", "missing", "a"])
    assert [row["status"] for row in rows] == ["ok", "failed"]
    parquet, csv = store.write_table(rows, ["status", "x", "n", "flag", "message"])
    assert read_table(parquet) == [
        {"status": "ok", "x": 2.5, "n": 3, "flag": True, "message": None},
        {"status": "failed", "x": None, "n": None, "flag": None, "message": "boom"},
    ]
    assert pyarrow.csv.read_csv(csv).column_names == ["status", "x", "n", "flag", "message"]
    assert sorted(p.name for p in (tmp_path / "study").iterdir()) == [
        "manifest.json", "results.csv", "results.parquet", "rows",
    ]  # fmt: skip


def test_rewriting_a_row_replaces_it(tmp_path):
    store = ResultStore.open(tmp_path / "study", {"hash": "h1"})
    store.write("a", {"status": "failed"})
    store.write("a", {"status": "ok"})
    assert store.statuses() == {"a": "ok"}
    assert [p.name for p in store.rows_dir.iterdir()] == ["a.json"]


def test_values_a_table_cannot_hold_are_refused(tmp_path):
    store = ResultStore.open(tmp_path / "study", {"hash": "h1"})
    with pytest.raises(InputError, match="column 'v' holds a list"):
        store.write("a", {"status": "ok", "v": [1, 2]})
    with pytest.raises(InputError, match="task key"):
        store.write("../escape", {"status": "ok"})
    assert store.statuses() == {}


def test_an_existing_folder_needs_resume_and_the_same_study(tmp_path):
    folder = tmp_path / "study"
    store = ResultStore.open(folder, {"hash": "h1", "samples": 4})
    store.write("a", {"status": "ok"})
    (store.rows_dir / ".b.1234.tmp").write_text("half a row")  # a writer killed mid-write
    with pytest.raises(CampaignError, match="already exists; pass --resume"):
        ResultStore.open(folder, {"hash": "h1"})
    with pytest.raises(CampaignError, match="holds another study"):
        ResultStore.open(folder, {"hash": "h2"}, resume=True)
    again = ResultStore.open(folder, {"hash": "h1", "samples": 8}, resume=True)
    assert again.statuses() == {"a": "ok"}
    assert not list(again.rows_dir.glob(".*"))  # the stale temporary file is gone
    assert '"samples": 8' in (folder / "manifest.json").read_text()


def test_a_folder_that_is_not_a_store_is_refused(tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(CampaignError, match="not a result store"):
        ResultStore.open(tmp_path / "other", {"hash": "h1"}, resume=True)
    assert sorted(p.name for p in (tmp_path / "other").iterdir()) == ["notes.txt"]
