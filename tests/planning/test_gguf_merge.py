"""The adapter merged into the F16 base computes what llama.cpp computes with the adapter
loaded, and the merged backend's system prompt is the base's."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from covillm.planning.llm.base import LLMUnavailableError

from .gguf_adapter import write_random_adapter

pytest.importorskip("llama_cpp")
pytest.importorskip("gguf")

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def adapter(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_random_adapter(tmp_path_factory.mktemp("adapter") / "adapter.gguf")


@pytest.fixture(scope="module")
def state_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("state")


@pytest.fixture(scope="module")
def messages() -> list[dict[str, str]]:
    from covillm.catalog import load_catalog
    from covillm.planning.prompt import build_messages
    from covillm.synth.phrasing import request
    from covillm.synth.scenes import random_scene

    catalog = load_catalog()
    rng = random.Random(5)
    scene = random_scene(rng, 4, catalog)
    return build_messages(scene.detections, request(scene, rng).messages, catalog)


def _top_err(a: Any, b: Any, k: int = 20) -> float:
    top = np.argsort(a)[::-1][:k]
    return float(np.max(np.abs(a[top] - b[top])))


def test_merged_weights_are_base_plus_scaled_product(adapter: Path, state_dir: Path) -> None:
    import gguf

    from covillm.planning.llm.embedded import default_model_path
    from covillm.planning.llm.gguf_ft import served_base
    from covillm.planning.llm.gguf_merge import lora_pairs, merged_model

    base = served_base(default_model_path(), "f16", state_dir)
    out = merged_model(base, adapter, state_dir)
    assert merged_model(base, adapter, state_dir) == out  # written once
    pairs, alpha = lora_pairs(adapter)
    assert alpha == 8.0 and len(pairs) == 7 * 30
    before = {t.name: t for t in gguf.GGUFReader(str(base)).tensors}
    after = {t.name: t for t in gguf.GGUFReader(str(out)).tensors}
    assert before.keys() == after.keys()
    for name in ("blk.0.attn_q.weight", "blk.29.ffn_down.weight"):
        a, b = pairs[name]
        want = before[name].data.astype(np.float32) + (alpha / a.shape[0]) * (b @ a)
        got = after[name].data.astype(np.float32)
        assert float(np.max(np.abs(got - want))) <= 2e-3 * float(np.max(np.abs(want)))
        assert float(np.max(np.abs(got - before[name].data))) > 1e-3  # it did change
    # an untouched tensor keeps its bytes
    assert np.array_equal(after["token_embd.weight"].data, before["token_embd.weight"].data)


def test_merged_backend_matches_the_loaded_adapter(adapter: Path, state_dir: Path,
                                                   messages: list[dict[str, str]]) -> None:
    from covillm.planning.llm.gguf_ft import GgufFtBackend

    loaded = GgufFtBackend(adapter, n_threads=2, timeout_s=300, state_dir=state_dir,
                           base_format="f16")
    ids, n_system = loaded.prompt_ids(messages)
    want = loaded.evaluate(ids, n_system)
    loaded.adapter_on(False)
    loaded.llm.n_tokens = n_system
    loaded.llm.eval(ids[n_system:])
    off = loaded._last_logits()[0]
    off = off - off.max() - np.log(np.sum(np.exp(off - off.max())))
    loaded.close()
    merged = GgufFtBackend(adapter, n_threads=2, timeout_s=300, state_dir=state_dir,
                           merged=True)
    assert merged.system_from_disk is None and "merged" in merged.model
    got = merged.evaluate(ids, n_system)
    assert merged.system_from_disk is True  # the base's keys/values, saved by `loaded`
    err, effect = _top_err(want, got), _top_err(want, off)
    print(f"merged vs loaded adapter: {err:.4f} nats (adapter effect {effect:.3f})")
    assert int(np.argmax(got)) == int(np.argmax(want))
    assert err < 0.05 and effect > 10 * err
    merged.close()


def test_merged_backend_evaluates_the_system_prompt_under_the_base(
        adapter: Path, tmp_path: Path, state_dir: Path,
        messages: list[dict[str, str]]) -> None:
    from covillm.planning.llm.gguf_ft import GgufFtBackend

    reference = GgufFtBackend(adapter, n_threads=2, timeout_s=300, state_dir=state_dir,
                              merged=True)
    ids, n_system = reference.prompt_ids(messages)
    want = reference.evaluate(ids, n_system)
    reference.close()
    fresh = GgufFtBackend(adapter, n_threads=2, timeout_s=300, state_dir=tmp_path,
                          merged=True)  # no saved state: the base model evaluates it
    got = fresh.evaluate(ids, n_system)
    assert fresh.system_from_disk is False
    assert fresh.state_file(ids[:n_system]).is_file()
    assert _top_err(want, got) < 1e-3
    fresh.close()


def test_a_merged_adapter_needs_the_f16_base(adapter: Path, state_dir: Path) -> None:
    from covillm.planning.llm.gguf_ft import GgufFtBackend

    with pytest.raises(LLMUnavailableError, match="F16"):
        GgufFtBackend(adapter, state_dir=state_dir, merged=True, base_format="q8_0")


def test_an_adapter_of_other_tensors_is_refused(tmp_path: Path, state_dir: Path) -> None:
    import gguf

    from covillm.planning.llm.embedded import default_model_path
    from covillm.planning.llm.gguf_ft import served_base
    from covillm.planning.llm.gguf_merge import merge_into

    bad = tmp_path / "adapter.gguf"
    writer = gguf.GGUFWriter(str(bad), "llama")
    writer.add_float32(gguf.Keys.Adapter.LORA_ALPHA, 8.0)
    writer.add_tensor("blk.99.attn_q.weight.lora_a", np.zeros((4, 576), np.float32))
    writer.add_tensor("blk.99.attn_q.weight.lora_b", np.zeros((576, 4), np.float32))
    writer.write_header_to_file()
    writer.write_kv_data_to_file()
    writer.write_tensors_to_file()
    writer.close()
    base = served_base(default_model_path(), "f16", state_dir)
    with pytest.raises(LLMUnavailableError, match="lacks"):
        merge_into(base, bad, tmp_path / "out.gguf")
    assert not (tmp_path / "out.gguf").exists()


def test_the_planner_serves_the_merged_adapter_with_the_configured_threads(
        adapter: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import shutil

    from covillm.catalog import load_catalog
    from covillm.config import PlannerSettings
    from covillm.planning.llm.gguf_ft import make_gguf_ft_planner

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    shutil.copy(adapter, tmp_path / "adapter.gguf")
    settings = PlannerSettings(finetuned_adapter=str(tmp_path), threads=1)
    planner = make_gguf_ft_planner(settings, load_catalog())
    backend = planner.backend
    assert backend.merged and backend.draft and backend.llm.n_threads == 1
    assert backend.served.parent == tmp_path / "cache" / "covillm" / "llama-state"
    backend.close()
