"""A random GGUF LoRA adapter for the base SmolLM2 GGUF (tests of the llama.cpp serving path;
no training: the merge and the decoder only need some adapter that moves the logits)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

SHAPES = {"attn_q": (576, 576), "attn_k": (192, 576), "attn_v": (192, 576),
          "attn_output": (576, 576), "ffn_gate": (1536, 576), "ffn_up": (1536, 576),
          "ffn_down": (576, 1536)}  # (rows d, columns k) of SmolLM2-135M's weights


def write_random_adapter(out: Path, rank: int = 4, alpha: float = 8.0, scale: float = 0.05,
                         blocks: int = 30, seed: int = 0) -> Path:
    """``A ~ N(0, scale²)`` and ``B ~ N(0, scale²)`` for every projection of every block."""
    import gguf

    rng = np.random.default_rng(seed)
    writer = gguf.GGUFWriter(str(out), "llama")
    writer.add_type(gguf.GGUFType.ADAPTER)
    writer.add_string(gguf.Keys.Adapter.TYPE, "lora")
    writer.add_float32(gguf.Keys.Adapter.LORA_ALPHA, alpha)
    for i in range(blocks):
        for name, (d, k) in SHAPES.items():
            w = f"blk.{i}.{name}.weight"
            writer.add_tensor(w + ".lora_a", (rng.standard_normal((rank, k)) * scale)
                              .astype(np.float32))
            writer.add_tensor(w + ".lora_b", (rng.standard_normal((d, rank)) * scale)
                              .astype(np.float32))
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        writer.write_header_to_file()
        writer.write_kv_data_to_file()
        writer.write_tensors_to_file()
    finally:
        writer.close()
    return out
