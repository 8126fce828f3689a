"""OpenAI fine-tuning requests, built and checked without a network."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from covillm.finetune import FinetuneError
from covillm.finetune import dataset as ds
from covillm.finetune import openai_jobs as oj


def test_job_kwargs_supervised_shape() -> None:
    hyper = oj.hyperparameters(n_epochs=3, batch_size=4, learning_rate_multiplier=0.5)
    kw = oj.job_kwargs(oj.DEFAULT_MODEL, "file-tr", "file-va", hyper, suffix="cell", seed=7)
    assert kw == {
        "model": "gpt-4.1-mini-2025-04-14",
        "training_file": "file-tr",
        "validation_file": "file-va",
        "method": {"type": "supervised", "supervised": {"hyperparameters": {
            "n_epochs": 3, "batch_size": 4, "learning_rate_multiplier": 0.5}}},
        "suffix": "cell",
        "seed": 7,
    }
    bare = oj.job_kwargs("gpt-4.1-mini-2025-04-14", "file-tr", suffix=None)
    assert bare == {"model": "gpt-4.1-mini-2025-04-14", "training_file": "file-tr",
                    "method": {"type": "supervised", "supervised": {"hyperparameters": {}}}}


def test_bad_hyperparameters() -> None:
    with pytest.raises(FinetuneError, match="epochs"):
        oj.hyperparameters(n_epochs=0)
    with pytest.raises(FinetuneError, match="lr-multiplier"):
        oj.hyperparameters(learning_rate_multiplier=0)
    with pytest.raises(FinetuneError, match="base model"):
        oj.job_kwargs(" ", "file-x")
    with pytest.raises(FinetuneError, match="64"):
        oj.job_kwargs("m", "f", suffix="x" * 65)


def test_upload_kwargs(tmp_path: Path) -> None:
    path = tmp_path / "t.jsonl"
    path.write_text("{}\n")
    assert oj.upload_kwargs(path) == {"file": path, "purpose": "fine-tune"}
    with pytest.raises(FinetuneError, match="not found"):
        oj.upload_kwargs(tmp_path / "missing.jsonl")


def test_missing_key_is_one_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPENAI_API_KEY", raising=False)
    with pytest.raises(FinetuneError, match="OPENAI_API_KEY"):
        oj.make_client()


class _Recorder:
    """Records the calls the job code makes on an OpenAI client (no network, no server)."""

    def __init__(self, statuses: list[str]) -> None:
        self.calls: list[tuple[str, dict[str, Any]]] = []
        self.statuses = statuses
        self.files = SimpleNamespace(create=self._file)
        self.fine_tuning = SimpleNamespace(jobs=SimpleNamespace(
            create=self._job, retrieve=self._retrieve, list_events=self._events))

    def _file(self, **kw: Any) -> Any:
        self.calls.append(("files.create", {"purpose": kw["purpose"], "name": kw["file"].name}))
        return SimpleNamespace(id=f"file-{len(self.calls)}")

    def _job(self, **kw: Any) -> Any:
        self.calls.append(("jobs.create", kw))
        return SimpleNamespace(id="ftjob-1", status="validating_files")

    def _retrieve(self, fine_tuning_job_id: str) -> Any:
        status = self.statuses.pop(0)
        return SimpleNamespace(id=fine_tuning_job_id, status=status,
                               fine_tuned_model="ft:gpt-4.1-mini:x::1" if status == "succeeded"
                               else None)

    def _events(self, fine_tuning_job_id: str, limit: int) -> Any:
        n = len(self.statuses)
        return SimpleNamespace(data=[SimpleNamespace(id=f"ev{n}", message=f"step {n}")])


def test_start_and_follow_job(tmp_path: Path) -> None:
    train, val = tmp_path / "train.jsonl", tmp_path / "train.val.jsonl"
    ds.write_jsonl(train, ds.build_dataset(10))
    ds.write_jsonl(val, ds.build_dataset(2, seed=10))
    client = _Recorder(["running", "running", "succeeded"])
    job = oj.start_job(client, train, val, oj.DEFAULT_MODEL, {"n_epochs": 2})
    assert job.id == "ftjob-1"
    assert client.calls[0] == ("files.create", {"purpose": "fine-tune", "name": str(train)})
    assert client.calls[1][1]["name"] == str(val)
    create = client.calls[2][1]
    assert create["training_file"] == "file-1" and create["validation_file"] == "file-2"
    assert create["method"]["supervised"]["hyperparameters"] == {"n_epochs": 2}
    seen: list[str] = []
    done = oj.follow(client, job.id, lambda j, ev: seen.extend(ev), poll_s=0)
    assert done.fine_tuned_model == "ft:gpt-4.1-mini:x::1"
    assert seen == ["step 2", "step 1", "step 0"]


def _covillm(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    code = "import sys; from covillm.cli import main; sys.argv = ['covillm', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=120, env=env)


def test_cli_without_key_exits_2(tmp_path: Path) -> None:
    import os

    train = tmp_path / "train.jsonl"
    ds.write_jsonl(train, ds.build_dataset(10))
    env = {k: v for k, v in os.environ.items() if k != "OPENAI_API_KEY"}
    r = _covillm("finetune", "openai", "--train", str(train), env=env)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "OPENAI_API_KEY" in r.stderr


def test_cli_dataset_write_and_check(tmp_path: Path) -> None:
    out = tmp_path / "train.jsonl"
    r = _covillm("dataset", "--n", "12", "--out", str(out), "--split", "0.25", "--seed", "40")
    assert r.returncode == 0, r.stderr
    assert len(ds.read_jsonl(out)) == 12 and len(ds.read_jsonl(ds.val_path(out))) == 3
    assert ds.leaks_between(ds.read_jsonl(out), ds.read_jsonl(ds.val_path(out))) == 0
    r = _covillm("dataset", "--check", str(out))
    assert r.returncode == 0, r.stderr
    assert "12 examples" in r.stdout and "0 leaked" in r.stdout
    leaky = tmp_path / "leaky.jsonl"
    ds.write_jsonl(leaky, [*ds.read_jsonl(out), ds.test_example(0).to_json()])
    r = _covillm("dataset", "--check", str(leaky))
    assert r.returncode == 2
    assert "1 problems" in r.stderr
