"""A GGUF LoRA adapter merged into its base's weights (planner ``local-ft-gguf``, served merged).

llama.cpp applies an adapter at run time as two extra products per weight,
``y = W·x + s·B·(A·x)`` with ``s = α/r`` (``adapter.lora.alpha``, ``r`` the rank), which for a
135M model doubles the matrix products of every layer (each small, but each one more graph node
whose threads meet at a barrier). Merged, the weight is ``W' = W + s·B·A`` and a token costs one
product per weight, as for the base model.

The merge is written into a copy of the base *re-encoded as F16* (``served_base(…, "f16")``:
the Q4_1 weights the adapter was trained on, de-quantized; F16 keeps them to within 2⁻¹¹ of
each value). ``W'`` is rounded to F16 once; with ``|s·B·A|`` small next to ``|W|`` that adds an
error of the same 2⁻¹¹ relative size. Every tensor keeps its type, shape and byte offset, so
the copy is the base file with the merged tensors' bytes overwritten in place (no metadata is
rewritten). The adapter's ``A`` and ``B`` already are in GGUF row order (``q``/``k`` rows
permuted for the rotary embedding when exported), so ``B·A`` is too.

The merged file is written once per (base, adapter) pair, named by both files' size and mtime.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

from covillm.planning.llm.base import LLMUnavailableError

ALPHA_KEY = "adapter.lora.alpha"


def lora_pairs(adapter: Path) -> tuple[dict[str, tuple[Any, Any]], float]:
    """``({weight name: (A, B)}, α)`` of a GGUF LoRA adapter (``A ∈ R^{r×k}``, ``B ∈ R^{d×r}``,
    float32)."""
    import gguf
    import numpy as np

    try:
        reader = gguf.GGUFReader(str(adapter))
    except (OSError, ValueError) as exc:
        raise LLMUnavailableError(f"cannot read the GGUF adapter {adapter}: {exc}") from exc
    field = reader.fields.get(ALPHA_KEY)
    if field is None:
        raise LLMUnavailableError(f"{adapter}: no {ALPHA_KEY}")
    parts: dict[str, dict[str, Any]] = {}
    for t in reader.tensors:
        name, _, kind = t.name.rpartition(".lora_")
        if kind not in ("a", "b") or t.tensor_type.name != "F32":
            raise LLMUnavailableError(f"{adapter}: unexpected tensor {t.name} "
                                      f"({t.tensor_type.name})")
        parts.setdefault(name, {})[kind] = np.asarray(t.data, dtype=np.float32)
    out = {}
    for name, ab in parts.items():
        if set(ab) != {"a", "b"}:
            raise LLMUnavailableError(f"{adapter}: {name} lacks lora_a or lora_b")
        out[name] = (ab["a"], ab["b"])
    return out, float(field.contents())


def merge_into(base_f16: Path, adapter: Path, out: Path) -> int:
    """Write ``base_f16`` with every adapted weight ``W`` replaced by ``W + (α/r)·B·A`` to
    ``out``; returns the number of merged tensors."""
    import gguf
    import numpy as np

    pairs, alpha = lora_pairs(adapter)
    reader = gguf.GGUFReader(str(base_f16))
    tensors = {t.name: t for t in reader.tensors}
    missing = sorted(set(pairs) - set(tensors))
    if missing:
        raise LLMUnavailableError(f"{adapter} adapts {missing[0]}, which {base_f16} lacks")
    tmp = out.with_suffix(f".{os.getpid()}.tmp")
    try:
        shutil.copyfile(base_f16, tmp)
        data = np.memmap(tmp, dtype=np.uint8, mode="r+")
        for name, (a, b) in pairs.items():
            t = tensors[name]
            if t.tensor_type.name != "F16":
                raise LLMUnavailableError(f"{base_f16}: {name} is {t.tensor_type.name}, not F16")
            rows, cols = t.data.shape
            if b.shape != (rows, a.shape[0]) or a.shape[1] != cols:
                raise LLMUnavailableError(f"{adapter}: {name} has A {a.shape}, B {b.shape} "
                                          f"for a {rows}x{cols} weight")
            w = data[t.data_offset: t.data_offset + t.n_bytes].view(np.float16).reshape(rows, cols)
            merged = w.astype(np.float32) + (alpha / a.shape[0]) * (b @ a)
            w[...] = merged.astype(np.float16)
        data.flush()
        del data
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return len(pairs)


def merged_model(base_f16: Path, adapter: Path, cache: Path) -> Path:
    """The merged GGUF of ``adapter`` on ``base_f16`` in ``cache``, written on first use."""
    a, b = adapter.stat(), base_f16.stat()
    out = cache / (f"{base_f16.stem}.{b.st_size}.{b.st_mtime_ns}+{adapter.parent.name}."
                   f"{a.st_size}.{a.st_mtime_ns}.merged.gguf")
    if not out.is_file():
        cache.mkdir(parents=True, exist_ok=True)
        merge_into(base_f16, adapter, out)
    return out
