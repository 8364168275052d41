"""Results appended as cases finish, read back to resume; a folder's study is never overwritten by accident."""

from __future__ import annotations

import csv
import json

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


def test_a_csv_without_its_study_json_is_still_a_study_and_study_json_alone_has_no_cases(tmp_path):
    (tmp_path / "a").mkdir()
    ResultStore(tmp_path / "a", "sweep", {}, COLUMNS).close()
    (tmp_path / "a" / "study.json").unlink()  # the CSV alone is a study too
    with pytest.raises(StudyError, match=r"holds a study \(0 cases done\)"):
        ResultStore(tmp_path / "a", "sweep", {}, COLUMNS)
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "study.json").write_text("{}")
    with pytest.raises(StudyError, match=r"holds a study \(0 cases done\)"):
        ResultStore(tmp_path / "b", "sweep", {}, COLUMNS)


def test_study_json_is_the_description_indented_for_people(tmp_path):
    ResultStore(tmp_path, "sweep", {"seed": 1}, COLUMNS).close()
    text = (tmp_path / "study.json").read_text()
    assert text == json.dumps({"kind": "sweep", "columns": COLUMNS, "seed": 1}, indent=2) + "\n"


def test_resuming_a_whole_file_adds_no_line_and_a_cut_one_gets_its_own(tmp_path):
    store = ResultStore(tmp_path, "sweep", {}, COLUMNS)
    store.append({"case": 0, "status": "completed"})
    store.close()
    before = (tmp_path / "sweep.csv").read_bytes()
    again = ResultStore(tmp_path, "sweep", {}, COLUMNS, resume=True)
    again.append({"case": 1, "status": "completed"})
    again.close()
    lines = (tmp_path / "sweep.csv").read_bytes().splitlines()
    assert lines[: before.count(b"\n")] == before.splitlines() and len(lines) == 3 and all(lines)
    with open(tmp_path / "sweep.csv", "ab") as fh:
        fh.write(b"2,0.05,compl")  # cut short by a crash
    third = ResultStore(tmp_path, "sweep", {}, COLUMNS, resume=True)
    third.append({"case": 2, "status": "completed"})
    third.close()
    lines = (tmp_path / "sweep.csv").read_bytes().splitlines()
    assert lines[-2] == b"2,0.05,compl" and lines[-1].startswith(b"2,,completed") and all(lines)
    assert set(third.done) == {0, 1, 2}


def test_a_bad_row_is_skipped_and_the_rows_after_it_are_kept(tmp_path):
    ResultStore(tmp_path, "sweep", {}, COLUMNS).close()
    with open(tmp_path / "sweep.csv", "a") as fh:
        fh.write("x,1,2,3,4,5,6\n")  # a whole row whose case is no index
        fh.write("0,0.03,compl\n")  # a row cut short
        fh.write("1,0.04,completed,1.5,true,,\n")
    assert set(ResultStore(tmp_path, "sweep", {}, COLUMNS, resume=True).done) == {1}


def test_cells_read_back_as_the_types_they_were_written_in(tmp_path):
    store = ResultStore(tmp_path, "sweep", {}, COLUMNS)
    store.append({"case": 0, "radius": 1.0, "period_s": 3, "status": "[not json", "qd_max": "1e3", "message": "1.5"})
    (row,) = store.rows()
    assert type(row["case"]) is int and type(row["period_s"]) is int
    assert type(row["radius"]) is float and row["radius"] == 1.0  # "1.0" stays a float
    assert row["qd_max"] == 1000.0 and type(row["qd_max"]) is float
    assert row["status"] == "[not json" and row["message"] == 1.5
    store.close()


def test_without_pyarrow_close_writes_no_parquet(tmp_path, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now raises ImportError
    store = ResultStore(tmp_path, "sweep", {}, COLUMNS)
    store.append({"case": 0, "status": "completed"})
    assert store.close() is None and not (tmp_path / "sweep.parquet").exists()
    assert set(store.done) == {0}


@pytest.mark.parametrize("size, shown", [(60, None), (61, 57)])
def test_a_long_differing_value_is_shortened_in_the_message(tmp_path, size, shown):
    ResultStore(tmp_path, "sweep", {"note": "a" * (size - 2)}, COLUMNS).close()  # its JSON: `size` characters
    with pytest.raises(StudyError) as err:
        ResultStore(tmp_path, "sweep", {"note": "b"}, COLUMNS, resume=True)
    there = str(err.value).split("(", 1)[1].split(" there", 1)[0]
    assert there == (json.dumps("a" * (size - 2)) if shown is None else json.dumps("a" * (size - 2))[:shown] + "...")
