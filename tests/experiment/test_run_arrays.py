"""One declaration of a run's arrays: the compiled log, the record, the file and the docs agree.

``tests/data/records/`` holds a run of 0.05 s (6 samples, pid) in each format, written by the
``write_run`` of the commit of its time from the arrays of a run of this code (``arm_urdf``
and the scenario's paths then made relative to the repository):

* ``format1``: ``paper_step1``, by 1343a9d (before the measured angles);
* ``format2``: ``paper_step1``, by 1eb1c78 (the measured angles and ``record_every``);
* ``format3_floating``: ``passive_vehicle_sine``, by 847d569 (the vehicle's arrays);
* ``format3_dp``: ``dp_station``, by 49c2d67 (the DP's arrays; the last writer before the
  declaration).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from uvms_dyn import load_scenario, numba_cache, simulate
from uvms_dyn.errors import RunRecordError
from uvms_dyn.experiment import limits, run_arrays
from uvms_dyn.experiment.build import build_plant
from uvms_dyn.experiment.record import ARRAY_FIELDS, RunRecord, load_run, write_run
from uvms_dyn.experiment.recorder import Recorder
from uvms_dyn.experiment.run_arrays import (
    DP,
    FLOATING,
    LOGGED,
    RUN_ARRAYS,
    RunLog,
    RunSizes,
    names,
)
from uvms_dyn.experiment.scenario import with_duration

REPOSITORY = Path(__file__).parents[2]
RECORDS = REPOSITORY / "tests" / "data" / "records"
BASES = {"fixed": "paper_step1", "floating": "passive_vehicle_sine", "dp": "dp_station"}
NUMERIC = tuple(a.name for a in RUN_ARRAYS.values() if a.per_sample)


@pytest.fixture(scope="module", params=sorted(BASES))
def base_run(request):
    """(scenario, its sizes for the run's samples, the record of a 0.05 s run) of each base."""
    scenario = with_duration(load_scenario(BASES[request.param]), 0.05)
    plant = build_plant(scenario)
    record = simulate(scenario, "pid", progress=False)
    sizes = RunSizes(record.samples, scenario.arm.model.nv, scenario.n, plant.plant.floating,
                     int(plant.sizes[3]))  # fmt: skip
    assert (sizes.floating, sizes.thrusters > 0) == {
        "fixed": (False, False), "floating": (True, False), "dp": (True, True)
    }[request.param]  # fmt: skip
    return scenario, sizes, record


def test_the_compiled_log_is_the_declarations_logged_arrays(base_run):
    _, sizes, record = base_run
    assert RunLog._fields == names(source=LOGGED)
    log = Recorder(record.samples, sizes.nv, sizes.n, 1, sizes.floating, sizes.thrusters).log
    assert isinstance(log, RunLog)
    for name, value in log._asdict().items():
        assert value.shape == RUN_ARRAYS[name].shape_of(sizes), name
        assert value.dtype == np.float64 and value.flags.c_contiguous, name


def test_the_record_holds_the_declared_arrays_with_their_shapes(base_run):
    _, sizes, record = base_run
    fields = [f.name for f in dataclasses.fields(RunRecord)]
    assert fields[: len(RUN_ARRAYS)] == list(RUN_ARRAYS)
    for name, array in RUN_ARRAYS.items():
        value = getattr(record, name)
        if not array.present(sizes):
            assert value is None, name
        elif array.shape == ():
            assert isinstance(value, bool if array.kind == "b" else str), name
        else:
            assert np.shape(value) == array.shape_of(sizes), name
            assert np.asarray(value).dtype.kind == array.kind, name
    present = [name for name, a in RUN_ARRAYS.items() if a.present(sizes)]
    assert list(record.arrays()) == present
    np.testing.assert_array_equal(record.H_true, record.U - record.eta_ddot)


def test_the_memory_estimate_is_the_size_of_the_record(base_run):
    scenario, _, record = base_run
    stored = [getattr(record, name) for name in NUMERIC if getattr(record, name) is not None]
    assert limits.estimate(scenario).record_bytes == sum(a.nbytes for a in stored)


def test_the_docs_table_is_the_declaration():
    page = (REPOSITORY / "docs" / "records.md").read_text()
    start = page.index("-->\n", page.index("<!-- run-arrays table")) + len("-->\n")
    table = page[start : page.index("<!-- end of the run-arrays table -->")]
    assert table == run_arrays.markdown_table(), "docs/records.md: paste markdown_table()"


def test_the_declaration_is_consistent():
    assert names() == tuple(RUN_ARRAYS)
    assert ARRAY_FIELDS == names(runs=run_arrays.ALWAYS)
    assert set(run_arrays.derived_arrays({"U": np.ones(1), "eta_ddot": np.zeros(1)})) == set(
        names(source=run_arrays.DERIVED)
    )
    for array in RUN_ARRAYS.values():
        assert array.runs in (run_arrays.ALWAYS, FLOATING, DP), array.name
        assert array.kind in "fUb" and 1 <= array.since <= 3, array.name
        assert all(isinstance(d, int) or d in ("N", "nv", "n", "nt") for d in array.shape)


def test_the_declaration_is_a_compiled_source_of_the_numba_cache(tmp_path):
    """The kernels are compiled against RunLog's fields: a change here must name a new cache."""
    copy = tmp_path / "uvms_dyn" / "experiment" / "run_arrays.py"
    copy.parent.mkdir(parents=True)
    shutil.copy(run_arrays.__file__, copy)
    before = numba_cache.source_version([tmp_path / "uvms_dyn"])
    copy.write_text(copy.read_text() + "# changed\n")
    assert numba_cache.source_version([tmp_path / "uvms_dyn"]) != before


# -------------------------------------------------------------------- the records of each format


def test_a_format_1_record_reads_with_the_true_angles_as_measured():
    record = load_run(RECORDS / "format1")
    assert "format_version" not in json.loads((RECORDS / "format1" / "run.json").read_text())
    np.testing.assert_array_equal(record.eta_measured, record.eta)
    np.testing.assert_array_equal(record.eta_dot_measured, record.eta_dot)
    assert record.samples == 6 and record.record_every == 1 and not record.floating


@pytest.mark.parametrize("name", ["format1", "format2", "format3_floating", "format3_dp"])
def test_every_format_reads_with_the_declared_shapes(name):
    record = load_run(RECORDS / name)
    nt = 0 if record.thrust is None else record.thrust.shape[1]
    sizes = RunSizes(6, record.joint_names.size, record.controlled_joints.size,
                     record.floating, nt)  # fmt: skip
    kinds = {"format3_floating": (True, False), "format3_dp": (True, True)}
    assert (sizes.floating, nt > 0) == kinds.get(name, (False, False))
    for key, array in RUN_ARRAYS.items():
        value = getattr(record, key)
        assert (value is None) == (not array.present(sizes)), key
        if value is not None and array.shape != ():
            assert np.shape(value) == array.shape_of(sizes), key
    np.testing.assert_array_equal(record.H_true, record.U - record.eta_ddot)
    assert record.status == "completed" and record.diverged is False


@pytest.mark.parametrize("name", ["format2", "format3_floating", "format3_dp"])
def test_an_old_record_is_written_again_array_for_array(tmp_path, name):
    """The writer of today stores what the writers before it stored, key for key, in order."""
    written = write_run(load_run(RECORDS / name), tmp_path / "run").path
    with np.load(RECORDS / name / "trajectory.npz") as old, np.load(
        written / "trajectory.npz"
    ) as new:
        assert new.files == old.files
        for key in old.files:
            assert new[key].dtype == old[key].dtype, key
            np.testing.assert_array_equal(new[key], old[key], err_msg=key)


def _copy_with(tmp_path, name, change):
    target = tmp_path / name
    shutil.copytree(RECORDS / name, target)
    with np.load(target / "trajectory.npz") as stored:
        arrays = {key: stored[key] for key in stored.files}
    change(arrays)
    np.savez(target / "trajectory.npz", **arrays)
    return target


@pytest.mark.parametrize(
    ("name", "change", "message"),
    [
        ("format3_dp", lambda a: a.pop("dp_wrench"), r"missing arrays \['dp_wrench'\]"),
        ("format3_floating", lambda a: a.pop("vehicle_twist"),
         r"missing arrays \['vehicle_twist'\]"),
        ("format3_dp", lambda a: a.update(thrust=np.zeros(6)),
         r"'thrust' has shape \(6,\), expected \(6, nt\) \(N = 6, nv = 5, n = 4\)"),
        ("format3_dp", lambda a: a.update(dp_setpoint=np.zeros((6, 6))),
         r"'dp_setpoint' has shape \(6, 6\), expected \(6, 7\) \(N = 6, nv = 5, n = 4, nt = 8\)"),
        ("format2", lambda a: a.update(joint_names=np.array("neck")),
         r"'joint_names' has shape \(\), expected \(nv,\)"),
        ("format2", lambda a: a.update(q=np.full((6, 5), "x")), r"'q' holds <U1 values"),
    ],
)  # fmt: skip
def test_a_damaged_record_is_refused_naming_the_array(tmp_path, name, change, message):
    with pytest.raises(RunRecordError, match=message):
        load_run(_copy_with(tmp_path, name, change))
