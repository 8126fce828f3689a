"""A tiny LoRA run shared by the slow fine-tuning tests (8 short examples, rank 4)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from covillm.finetune import dataset as ds


def short_rows(n: int = 8) -> list[dict[str, Any]]:
    """Real gold replies with only the operator's words as user message (cheap to train on)."""
    rows = []
    for ex in ds.build_dataset(n, seed=500, n_parts=2, impossible_rate=0.0):
        words = ex.messages[1]["content"].split("\n\n")[-1]
        rows.append({"messages": [ex.messages[0], {"role": "user", "content": words},
                                  ex.messages[2]]})
    return rows


@pytest.fixture(scope="session")
def tiny_adapter(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    pytest.importorskip("torch")
    pytest.importorskip("peft")
    from covillm.finetune import lora

    rows = short_rows()
    out = tmp_path_factory.mktemp("lora") / "tiny"
    cfg = lora.TrainConfig(steps=8, rank=4, alpha=8, lr=3e-3, warmup=0, dropout=0.0)
    result = lora.train(rows, out, cfg, val_rows=rows[:3])
    return out, result
