"""Supervised fine-tuning on OpenAI: upload the JSONL files, start a job, follow it.

The request builders are pure functions (keyword arguments for the official ``openai`` client),
so they are tested without a network:

- :func:`upload_kwargs` → ``client.files.create(file=..., purpose="fine-tune")``;
- :func:`job_kwargs` → ``client.fine_tuning.jobs.create(model=..., training_file=...,
  validation_file=..., suffix=..., seed=..., method={"type": "supervised", "supervised":
  {"hyperparameters": {...}}})``.

The job's ``fine_tuned_model`` (``ft:gpt-4.1-mini-2025-04-14:org::id``) is what planner
``openai`` then uses as its model (``planner.openai_model`` in the cell TOML).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from covillm.finetune import FinetuneError

DEFAULT_MODEL = "gpt-4.1-mini-2025-04-14"
TERMINAL = ("succeeded", "failed", "cancelled")


def upload_kwargs(path: Path) -> dict[str, Any]:
    """Keyword arguments of ``client.files.create`` for a training or validation file."""
    if not path.is_file():
        raise FinetuneError(f"dataset file not found: {path}")
    return {"file": path, "purpose": "fine-tune"}


def hyperparameters(
    n_epochs: int | None = None,
    batch_size: int | None = None,
    learning_rate_multiplier: float | None = None,
) -> dict[str, Any]:
    """The supervised hyperparameters given (OpenAI picks ``auto`` for the rest)."""
    out: dict[str, Any] = {}
    if n_epochs is not None:
        if n_epochs < 1:
            raise FinetuneError(f"--epochs must be >= 1, got {n_epochs}")
        out["n_epochs"] = n_epochs
    if batch_size is not None:
        if batch_size < 1:
            raise FinetuneError(f"--batch-size must be >= 1, got {batch_size}")
        out["batch_size"] = batch_size
    if learning_rate_multiplier is not None:
        if learning_rate_multiplier <= 0:
            raise FinetuneError("--lr-multiplier must be > 0")
        out["learning_rate_multiplier"] = learning_rate_multiplier
    return out


def job_kwargs(
    model: str,
    training_file: str,
    validation_file: str | None = None,
    hyper: dict[str, Any] | None = None,
    suffix: str | None = "covillm",
    seed: int | None = None,
) -> dict[str, Any]:
    """Keyword arguments of ``client.fine_tuning.jobs.create`` for a supervised job."""
    if not model.strip():
        raise FinetuneError("a base model is needed, e.g. gpt-4.1-mini-2025-04-14")
    kwargs: dict[str, Any] = {
        "model": model,
        "training_file": training_file,
        "method": {"type": "supervised", "supervised": {"hyperparameters": dict(hyper or {})}},
    }
    if validation_file is not None:
        kwargs["validation_file"] = validation_file
    if suffix:
        if len(suffix) > 64:
            raise FinetuneError("--suffix is at most 64 characters")
        kwargs["suffix"] = suffix
    if seed is not None:
        kwargs["seed"] = seed
    return kwargs


def make_client(api_key: str | None = None, base_url: str | None = None) -> Any:
    """The OpenAI client; without a key, a :class:`FinetuneError` saying so."""
    key = api_key or os.environ.get("OPENAI_API_KEY")
    if not key:
        raise FinetuneError("OpenAI fine-tuning needs an API key: set OPENAI_API_KEY")
    import openai

    return openai.OpenAI(api_key=key, base_url=base_url, max_retries=2)


def _call(what: str, fn: Callable[..., Any], **kwargs: Any) -> Any:
    import openai

    try:
        return fn(**kwargs)
    except openai.AuthenticationError as exc:
        raise FinetuneError(f"OpenAI refused the API key while trying to {what}") from exc
    except openai.APIConnectionError as exc:
        raise FinetuneError(f"cannot reach the OpenAI API to {what}: {exc}") from exc
    except openai.APIStatusError as exc:
        msg = " ".join(str(exc).split())[:200]
        raise FinetuneError(f"OpenAI could not {what}: {msg}") from exc


def upload(client: Any, path: Path) -> str:
    """Upload one JSONL file; returns its file id."""
    kwargs = upload_kwargs(path)
    with path.open("rb") as f:
        kwargs["file"] = f
        return str(_call(f"upload {path}", client.files.create, **kwargs).id)


def start_job(client: Any, train: Path, val: Path | None, model: str,
              hyper: dict[str, Any] | None = None, suffix: str | None = "covillm",
              seed: int | None = None) -> Any:
    """Upload the files and create the supervised job; returns the job object."""
    train_id = upload(client, train)
    val_id = upload(client, val) if val is not None else None
    kwargs = job_kwargs(model, train_id, val_id, hyper, suffix, seed)
    return _call("create the fine-tuning job", client.fine_tuning.jobs.create, **kwargs)


def follow(client: Any, job_id: str, on_update: Callable[[Any, list[str]], None],
           poll_s: float = 15.0, timeout_s: float = 4 * 3600) -> Any:
    """Poll the job until it ends; ``on_update(job, new_event_messages)`` after every poll."""
    t0 = time.monotonic()
    seen: set[str] = set()
    while True:
        job = _call("read the job", client.fine_tuning.jobs.retrieve, fine_tuning_job_id=job_id)
        events = _call("read the job's events", client.fine_tuning.jobs.list_events,
                       fine_tuning_job_id=job_id, limit=50)
        new = [e for e in reversed(list(getattr(events, "data", []) or [])) if e.id not in seen]
        seen.update(e.id for e in new)
        on_update(job, [str(e.message) for e in new])
        if job.status in TERMINAL:
            return job
        if time.monotonic() - t0 > timeout_s:
            raise FinetuneError(f"job {job_id} still {job.status} after {timeout_s:.0f} s")
        time.sleep(poll_s)
