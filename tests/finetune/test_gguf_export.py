"""A trained adapter written as a GGUF LoRA adapter: llama.cpp computes what torch computes, and
decodes grammar-valid replies."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from covillm.finetune import FinetuneError
from covillm.finetune.gguf_export import export_adapter, rope_permute

torch = pytest.importorskip("torch")
pytest.importorskip("peft")
pytest.importorskip("llama_cpp")

pytestmark = pytest.mark.slow


def test_rope_permute_interleaves_the_halves_of_each_head() -> None:
    # 2 heads of 4 rows: per head the halves (a0 a1 | b0 b1) become a0 b0 a1 b1
    w = np.arange(8).reshape(8, 1)
    assert rope_permute(w, 2)[:, 0].tolist() == [0, 2, 1, 3, 4, 6, 5, 7]
    with pytest.raises(FinetuneError):
        rope_permute(np.zeros((6, 2)), 2)


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two steps at a high learning rate: every A and B of the adapter non-zero, cheaply."""
    from covillm.finetune import lora

    from .conftest import short_rows

    out = tmp_path_factory.mktemp("lora") / "two-steps"
    cfg = lora.TrainConfig(steps=2, rank=4, alpha=8, lr=2e-2, warmup=0, dropout=0.0)
    lora.train(short_rows(2), out, cfg)
    return out


@pytest.fixture(scope="module")
def exported(trained: Path) -> tuple[Path, Path]:
    result = export_adapter(trained)
    assert result.path == trained / "adapter.gguf" and result.rank == 4
    assert result.n_tensors == 2 * 7 * 30  # A and B of 7 projections in 30 blocks
    return trained, result.path


@pytest.fixture(scope="module")
def state_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("llama-state")


@pytest.fixture(scope="module")
def backend(exported: tuple[Path, Path], state_dir: Path) -> Any:
    from covillm.planning.llm.gguf_ft import GgufFtBackend

    return GgufFtBackend(exported[1], n_threads=2, timeout_s=300, state_dir=state_dir)


@pytest.fixture(scope="module")
def request_messages() -> tuple[list[dict[str, str]], Any]:
    from covillm.catalog import load_catalog
    from covillm.planning.prompt import build_messages
    from covillm.synth.phrasing import request
    from covillm.synth.scenes import random_scene

    catalog = load_catalog()
    rng = random.Random(3)
    scene = random_scene(rng, 3, catalog)
    req = request(scene, rng)
    return build_messages(scene.detections, req.messages, catalog), scene


def _torch_logprobs(adapter: Path, messages: list[dict[str, str]]) -> tuple[Any, Any, Any]:
    """Next-token log-probabilities at the prompt's end, tuned and base, and the prompt ids."""
    import peft

    from covillm.finetune import lora

    model, tok = lora.load_base()
    model = peft.PeftModel.from_pretrained(model, str(adapter))
    model.eval()
    ids = tok(lora.prompt_text(tok, messages), add_special_tokens=False)["input_ids"]
    prefix = lora.PrefixCache(model, tok, messages[0]["content"])
    out = []
    for tuned in (True, False):
        past, rest = prefix.split(ids)
        assert past is not None
        ctx = model.disable_adapter() if not tuned else torch.no_grad()
        with torch.no_grad(), ctx:
            logits = model(input_ids=torch.tensor([rest]), past_key_values=past,
                           logits_to_keep=1).logits[0, -1]
        out.append(torch.log_softmax(logits.double(), -1).numpy())
    return out[0], out[1], ids


def test_gguf_logits_match_torch(exported: tuple[Path, Path], backend: Any,
                                 request_messages: tuple[list[dict[str, str]], Any]) -> None:
    messages, _ = request_messages
    tuned, base, hf_ids = _torch_logprobs(exported[0], messages)
    ids, n_system = backend.prompt_ids(messages)
    assert ids == hf_ids and n_system > 100  # same tokens as training, system prompt split
    got = backend.evaluate(ids, n_system)
    top = np.argsort(tuned)[::-1][:20]
    err = float(np.max(np.abs(got[top] - tuned[top])))
    effect = float(np.max(np.abs(base[top] - tuned[top])))
    backend.adapter_on(False)  # with the adapter off llama.cpp is the base model again
    backend.llm.n_tokens = 0
    backend.llm.eval(ids)
    plain = backend._last_logits()[0]
    plain = plain - np.log(np.sum(np.exp(plain - plain.max()))) - plain.max()
    # the base GGUF is quantized (Q4_1): its distance to the torch base is the floor that the
    # tuned comparison cannot go below; the exported adapter may add little to it
    floor = float(np.max(np.abs(plain[top] - base[top])))
    print(f"GGUF vs torch: tuned {err:.3f} nats, base (quantization floor) {floor:.3f}, "
          f"adapter effect {effect:.3f}")
    assert int(np.argmax(got)) == int(np.argmax(tuned))
    assert floor < 0.4, f"the base GGUF differs from torch by {floor:.3f} nats"
    assert err < floor + 0.15, f"GGUF vs torch log-probabilities differ by {err:.3f} nats"
    assert effect > 3 * err, f"the adapter moves log-probs by {effect:.3f}, error {err:.3f}"
    backend.llm.n_tokens = 0  # the next request evaluates the system prompt again


def test_gguf_reply_is_grammar_valid(backend: Any,
                                     request_messages: tuple[list[dict[str, str]], Any]) -> None:
    from covillm.catalog import load_catalog
    from covillm.planning.prompt import places_in, reply_schema, words_in
    from covillm.planning.validate import parse_reply

    messages, scene = request_messages
    ids = [d.id for d in scene.detections.detections]
    schema = reply_schema(ids, load_catalog())
    call = backend.complete(messages, schema, ids)
    reply = parse_reply(call.text)  # a finished reply always parses
    assert set(backend.openings) >= {"ask", "bare", "plan"}
    words, places = words_in(messages[1]["content"]), places_in(messages[1]["content"])
    body = call.parsed
    for part in body.get("parts", []):
        assert part["where"] in places[part["detection_id"]]
        assert part.get("said", "") in words
    for step in reply.steps:
        assert step.detection_id in ids
    for step in body["steps"]:
        assert step.get("said", "") in words
    again = backend.complete(messages, schema, ids)  # cached system prompt: same reply
    assert again.text == call.text


def test_the_system_prompt_is_saved_once_and_loaded_by_the_next_process(
        exported: tuple[Path, Path], tmp_path: Path,
        request_messages: tuple[list[dict[str, str]], Any]) -> None:
    from covillm.planning.llm.gguf_ft import GgufFtBackend

    messages, _ = request_messages
    first = GgufFtBackend(exported[1], n_threads=2, timeout_s=300, state_dir=tmp_path)
    ids, n_system = first.prompt_ids(messages)
    evaluated = first.evaluate(ids, n_system)
    assert first.system_from_disk is False
    assert [p.name for p in tmp_path.iterdir()] == [first.state_file(ids[:n_system]).name]
    first.close()
    second = GgufFtBackend(exported[1], n_threads=2, timeout_s=300, state_dir=tmp_path)
    loaded = second.evaluate(ids, n_system)
    assert second.system_from_disk is True
    assert float(np.max(np.abs(loaded - evaluated))) < 1e-3
    other = [{"role": "system", "content": messages[0]["content"] + " Be brief."}, messages[1]]
    o_ids, o_system = second.prompt_ids(other)
    second.evaluate(o_ids, o_system)  # another system prompt: its own file, evaluated
    assert second.system_from_disk is False and len(list(tmp_path.iterdir())) == 2
    second.close()
