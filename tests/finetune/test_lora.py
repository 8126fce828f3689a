"""LoRA training of SmolLM2 on the CPU: labels on the reply only, and a short run that learns."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from covillm.finetune import FinetuneError

torch = pytest.importorskip("torch")
pytest.importorskip("peft")
pytest.importorskip("transformers")

from covillm.finetune import lora  # noqa: E402

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def tok() -> Any:
    return lora.load_base()[1]


def test_labels_cover_the_reply_only(tok: Any) -> None:
    from covillm.finetune.dataset import example

    msgs = example(3).messages
    ids, labels = lora.encode_example(tok, msgs)
    kept = [i for i, lab in zip(ids, labels, strict=True) if lab != -100]
    assert tok.decode(kept) == msgs[-1]["content"] + lora.END_OF_TURN
    n_prompt = labels.index(next(x for x in labels if x != -100))
    assert tok.decode(ids[:n_prompt]).endswith("<|im_start|>assistant\n")
    with pytest.raises(FinetuneError, match="ends with the assistant"):
        lora.encode_example(tok, msgs[:2])


def test_short_run_lowers_the_loss(tiny_adapter: tuple[Path, Any]) -> None:
    out, result = tiny_adapter
    assert len(result.losses) == 8
    assert result.val_loss is not None and result.val_loss_before is not None
    assert result.val_loss < 0.8 * result.val_loss_before
    assert (out / "adapter_config.json").is_file()
    assert (out / "adapter_model.safetensors").is_file()
    log = json.loads((out / lora.LOG_NAME).read_text())
    assert log["losses"] == result.losses and log["config"]["rank"] == 4


def test_loss_plot(tiny_adapter: tuple[Path, Any], tmp_path: Path) -> None:
    _, result = tiny_adapter
    png = lora.plot_loss(result, tmp_path / "loss.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_config() -> None:
    with pytest.raises(FinetuneError, match="steps"):
        lora.train([{"messages": []}], Path("/nonexistent"), lora.TrainConfig(steps=0))
