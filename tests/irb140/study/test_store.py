"""Results appended as cases finish, read back to resume; a folder's study is never overwritten by accident."""

from __future__ import annotations

import csv

import pytest

from irb140.errors import StudyError
from irb140.study.store import ResultStore

COLUMNS = ["case", "radius", "status", "period_s", "completed", "qd_max", "message"]


def test_rows_survive_a_crash_and_resume_reads_them(tmp_path):
    store = ResultStore(tmp_path, "sweep", {"parameters": [1]}, COLUMNS)
    store.append(
        {"case": 2, "radius": 0.04, "status": "completed", "period_s": 1.25, "completed": True, "qd_max": [3, 3, 4]}
    )
    store.append({"case": 0, "radius": 0.03, "status": "error", "completed": False, "message": "boom"})
    # No close: the process died. The rows are on disk already.
    with open(tmp_path / "sweep.csv", newline="") as fh:
        assert [r["case"] for r in csv.DictReader(fh)] == ["2", "0"]
    with open(tmp_path / "sweep.csv", "a") as fh:
        fh.write("3,0.05,compl")  # a row cut short by the crash
    again = ResultStore(tmp_path, "sweep", {"parameters": [1]}, COLUMNS, resume=True)
    assert set(again.done) == {0, 2}  # case 3 runs again
    again.append({"case": 3, "radius": 0.05, "status": "completed", "completed": True})
    assert set(ResultStore(tmp_path, "sweep", {"parameters": [1]}, COLUMNS, resume=True).done) == {0, 2, 3}
    rows = again.rows()
    assert rows[0]["case"] == 0 and rows[0]["message"] == "boom" and rows[0]["period_s"] is None
    by_case = {r["case"]: r for r in rows}
    assert by_case[2]["period_s"] == 1.25 and by_case[2]["completed"] is True and by_case[2]["qd_max"] == [3, 3, 4]
    again.close()


def test_a_cut_row_is_run_again(tmp_path):
    ResultStore(tmp_path, "sweep", {}, COLUMNS).close()
    with open(tmp_path / "sweep.csv", "a") as fh:
        fh.write("x,0.05\n")
    assert ResultStore(tmp_path, "sweep", {}, COLUMNS, resume=True).done == {}


def test_a_folder_with_a_study_needs_resume_or_restart(tmp_path):
    store = ResultStore(tmp_path, "sweep", {"seed": 1}, COLUMNS)
    store.append({"case": 0, "status": "completed"})
    store.close()
    with pytest.raises(StudyError, match=r"holds a study \(1 cases done\); give --resume .* or --restart"):
        ResultStore(tmp_path, "sweep", {"seed": 1}, COLUMNS)
    with pytest.raises(StudyError, match=r"--resume: the study in .* differs in 'seed' \(1 there, 2 now\)"):
        ResultStore(tmp_path, "sweep", {"seed": 2}, COLUMNS, resume=True)
    fresh = ResultStore(tmp_path, "sweep", {"seed": 2}, COLUMNS, restart=True)
    assert fresh.done == {} and (tmp_path / "sweep.csv").read_text().count("\n") == 1
    fresh.close()
    with pytest.raises(StudyError, match="holds no study"):
        ResultStore(tmp_path / "empty", "sweep", {}, COLUMNS, resume=True)


def test_parquet_holds_the_same_rows(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    store = ResultStore(tmp_path, "robustness", {}, COLUMNS)
    store.append({"case": 1, "radius": 0.04, "status": "completed", "period_s": 1.5, "completed": True})
    store.append({"case": 0, "radius": 0.03, "status": "not_reached", "completed": False, "message": "slow"})
    path = store.close()
    table = pq.read_table(path).to_pydict()
    assert table["case"] == [0.0, 1.0] and table["completed"] == [False, True]
    assert table["period_s"] == [None, 1.5] and table["message"] == ["slow", None]


def test_ctrl_c_between_writing_a_row_and_recording_it_still_counts_the_row(tmp_path, monkeypatch):
    """Ctrl-C can land after a row is on disk and before the store has recorded it (the sweep's
    Ctrl-C test once caught it there: "1 of 20 cases finished and kept" beside two rows): once
    closed, the store holds what the file holds."""
    import os

    store = ResultStore(tmp_path, "sweep", {"parameters": [1]}, COLUMNS)
    store.append({"case": 0, "radius": 0.03, "status": "completed", "completed": True})
    real_fsync = os.fsync

    def fsync_then_interrupt(fd):
        real_fsync(fd)
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", fsync_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        store.append({"case": 1, "radius": 0.033, "status": "completed", "completed": True})
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert set(store.done) == {0}  # what the interrupt left recorded
    store.close()
    assert set(store.done) == {0, 1} and [r["case"] for r in store.rows()] == [0, 1]
