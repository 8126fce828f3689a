"""Crash-safe run records: atomic JSON, flushed JSONL, WAL index, locks and recovery."""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path

import pytest

from covillm.cell.records import (
    LOCK_NAME,
    RecordError,
    RunRecord,
    list_runs,
    read_jsonl,
    recover,
    write_json_atomic,
)


def test_json_is_replaced_whole_or_not_at_all(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                              ) -> None:
    path = tmp_path / "x.json"
    write_json_atomic(path, {"v": 1})

    def fail(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_json_atomic(path, {"v": 2, "pad": "x" * 100_000})
    assert json.loads(path.read_text()) == {"v": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]  # no temporary file left


def test_record_write_failure_is_a_typed_error(tmp_path: Path) -> None:
    run = RunRecord.create(tmp_path, kind="test")
    run.path("events.jsonl").mkdir()  # cannot be opened as a file
    with pytest.raises(RecordError, match=r"events\.jsonl"):
        run.event("scan", 0.1)


def test_index_runs_in_wal_mode_and_lists_runs(tmp_path: Path) -> None:
    run = RunRecord.create(tmp_path, kind="test", product="case 1 P1")
    mode = sqlite3.connect(tmp_path / "index.sqlite").execute("PRAGMA journal_mode").fetchone()
    assert mode == ("wal",)
    assert (run.folder / LOCK_NAME).exists()
    assert json.loads(run.path("run.json").read_text())["pid"] == os.getpid()
    run.finish("success", "done", 2, 2)
    assert not (run.folder / LOCK_NAME).exists() and run.closed
    [row] = list_runs(tmp_path)
    assert (row["status"], row["steps_done"], row["product"]) == ("success", 2, "case 1 P1")


def test_a_live_run_is_not_recovered(tmp_path: Path) -> None:
    run = RunRecord.create(tmp_path, kind="test")
    assert recover(tmp_path) == []  # this process holds the lock
    RunRecord.create(tmp_path, kind="test")  # a second run does not touch the first
    assert list_runs(tmp_path)[-1]["status"] == "running"
    run.finish("stopped")


def test_a_dead_run_is_interrupted_with_its_steps(tmp_path: Path) -> None:
    run = RunRecord.create(tmp_path, kind="test")
    run.write_json("plan.json", {"status": "ok", "steps": [{}, {}, {}]})
    run.append("steps.jsonl", {"step": 1})
    run.event("pick 2", 0.5)
    with run.path("steps.jsonl").open("a") as fh:
        fh.write('{"step": 2, "compo')  # killed mid-line
    assert run._lock is not None
    run._lock.close()  # what the kernel does when the process dies
    [row] = recover(tmp_path)
    assert (row["status"], row["steps_done"], row["steps_total"]) == ("interrupted", 1, 3)
    summary = json.loads(run.path("run.json").read_text())
    assert summary["status"] == "interrupted" and "pick 2" in summary["message"]
    assert list_runs(tmp_path)[0]["status"] == "interrupted"
    assert recover(tmp_path) == []  # once


def test_a_run_without_lock_from_a_dead_pid_is_interrupted(tmp_path: Path) -> None:
    run = RunRecord.create(tmp_path, kind="test")
    run.release()  # as an older version left it: no lock file
    summary = json.loads(run.path("run.json").read_text())
    run.write_json("run.json", {**summary, "pid": 2**22 + 12345})  # beyond pid_max: not alive
    assert [r["run_id"] for r in recover(tmp_path)] == [run.run_id]


def test_read_jsonl_skips_a_torn_last_line(tmp_path: Path) -> None:
    p = tmp_path / "a.jsonl"
    p.write_text('{"a": 1}\n{"b": 2}\n{"c"')
    assert read_jsonl(p) == [{"a": 1}, {"b": 2}]


def test_runs_command_lists_and_recovers(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                         ) -> None:
    from covillm.cli.runs import runs_cmd

    run = RunRecord.create(tmp_path, kind="demo")
    assert run._lock is not None
    run._lock.close()
    runs_cmd(runs=tmp_path, limit=5, as_json=True)
    [row] = [json.loads(x) for x in capsys.readouterr().out.splitlines()]
    assert row["run_id"] == run.run_id and row["status"] == "interrupted"
    runs_cmd(runs=tmp_path, limit=5, as_json=False)
    assert "interrupted" in capsys.readouterr().out


def test_a_corrupt_index_is_one_typed_error(tmp_path: Path) -> None:
    (tmp_path / "index.sqlite").write_bytes(b"not a database" * 100)
    with pytest.raises(RecordError, match="index"):
        list_runs(tmp_path)
    with pytest.raises(RecordError):
        RunRecord.create(tmp_path, kind="test")
