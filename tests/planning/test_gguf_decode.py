"""Drafting the grammar's forced text: the reply is exactly the greedy reply under the grammar,
in fewer forward passes."""

from __future__ import annotations

import random
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from covillm.planning.llm.gguf_decode import decode, forced

from .gguf_adapter import write_random_adapter

PIECES = [b"", b'{"k": "', b"{", b'"k', b'": "', b"red", b"blue", b'"}', b'"', b"}", b': "']
EOS = 0
LANGUAGE = {'{"k": "red"}', '{"k": "blue"}'}


class FakeGrammar:
    """Tokens whose text keeps the reply a prefix of a word of ``LANGUAGE``; EOS at a word."""

    def __init__(self, text: str = "") -> None:
        self.text = text

    def allowed(self) -> Any:
        ok = [t for t, p in enumerate(PIECES) if t != EOS and p and any(
            w.startswith(self.text + p.decode()) for w in LANGUAGE)]
        return np.array(sorted(ok + ([EOS] if self.text in LANGUAGE else [])), dtype=np.intc)

    def accept(self, token: int) -> None:
        self.text += PIECES[token].decode()

    def clone(self) -> FakeGrammar:
        return FakeGrammar(self.text)

    def free(self) -> None:
        pass


def prefers(context: list[int]) -> Any:
    """A fake model's logits after ``context``: it splits '": "' into '"' and ': "', likes blue,
    and ranks every token otherwise by id."""
    row = -np.arange(len(PIECES), dtype=np.float64)
    last = context[-1]
    if last == 3:
        row[8] = 5.0  # '"' rather than the drafted '": "'
    if last == 10:
        row[6] = 5.0
    return row


class FakeLlm:
    """The parts of ``llama_cpp.Llama`` the decoder touches; counts forward passes."""

    def __init__(self, prompt: list[int]) -> None:
        self.input_ids = np.zeros(64, dtype=np.intc)
        self.input_ids[: len(prompt)] = prompt
        self.n_tokens = len(prompt)
        self.passes = 0
        llm = self

        class Batch:
            def set_batch(self, batch: list[int], n_past: int, logits_all: bool) -> None:
                assert logits_all and n_past == llm.n_tokens
                llm.pending = list(batch)

        class Ctx:
            def decode(self, _batch: Any) -> None:
                llm.passes += 1

            def kv_cache_seq_rm(self, seq: int, start: int, end: int) -> None:
                assert start == llm.n_tokens

        self._batch, self._ctx = Batch(), Ctx()

    def rows(self, n: int) -> Any:
        ctx = [int(t) for t in self.input_ids[: self.n_tokens]]
        return np.stack([prefers(ctx[: len(ctx) - n + j + 1]) for j in range(n)])


def greedy(prompt: list[int], head: list[int]) -> list[int]:
    """One token per pass, the argmax of the allowed set: the reference."""
    g, ctx, out = FakeGrammar(), prompt + head, []
    for t in head:
        g.accept(t)
    while True:
        allowed = g.allowed()
        tok = int(allowed[int(np.argmax(prefers(ctx)[allowed]))])
        if tok == EOS:
            return out
        g.accept(tok)
        out.append(tok)
        ctx.append(tok)


def test_forced_is_the_longest_token_when_all_others_begin_it() -> None:
    assert forced(np.array([2, 1]), PIECES) == 1  # '{' begins '{"k": "'
    assert forced(np.array([8, 4]), PIECES) == 4
    assert forced(np.array([5, 6]), PIECES) is None  # a real choice
    assert forced(np.array([], dtype=np.intc), PIECES) is None


def test_a_rejected_draft_gives_the_greedy_reply() -> None:
    prompt, head = [9, 9], [2]  # head '{'
    llm = FakeLlm(prompt)
    grammar = FakeGrammar()
    grammar.accept(2)
    out, stats = decode(llm, grammar, PIECES, head, EOS, 50, time.perf_counter() + 10,
                        logits=llm.rows)
    want = greedy(prompt, head)
    assert out == want == [3, 8, 10, 6, 7]  # '"k', '"', ': "', 'blue', '"}'
    assert stats.drafted > stats.kept  # '": "' was drafted after '"k' and refused
    assert llm.n_tokens == len(prompt) + len(head) + len(out)  # the refused rows were cut
    assert llm.passes == stats.passes < 1 + len(out)


def test_max_tokens_bounds_the_reply() -> None:
    llm = FakeLlm([9])
    grammar = FakeGrammar()
    grammar.accept(2)
    out, _ = decode(llm, grammar, PIECES, [2], EOS, 2, time.perf_counter() + 10,
                    logits=llm.rows)
    assert out == [3, 8]


@pytest.mark.slow
def test_drafted_decoding_equals_token_by_token_decoding(tmp_path: Path) -> None:
    pytest.importorskip("llama_cpp")
    from covillm.catalog import load_catalog
    from covillm.planning.llm.gguf_decode import GrammarState
    from covillm.planning.llm.gguf_ft import GgufFtBackend, _import_llama, compile_grammar
    from covillm.planning.llm.reply_gbnf import OPENINGS, reply_gbnf
    from covillm.planning.prompt import build_messages, places_in, reply_schema, words_in
    from covillm.synth.phrasing import request
    from covillm.synth.scenes import random_scene

    catalog = load_catalog()
    rng = random.Random(7)
    scene = random_scene(rng, 4, catalog)
    messages = build_messages(scene.detections, request(scene, rng).messages, catalog)
    adapter = write_random_adapter(tmp_path / "adapter.gguf", scale=0.02)
    backend = GgufFtBackend(adapter, n_threads=2, timeout_s=300, state_dir=tmp_path,
                            merged=True)
    ids, n_system = backend.prompt_ids(messages)
    user = messages[1]["content"]
    schema = reply_schema([d.id for d in scene.detections.detections], catalog)
    for opening in ("plan", "bare"):  # every reply is forced to open this way
        head = backend.tokens(OPENINGS[opening])[:-1]
        written = backend.llm.detokenize(head).decode()
        gbnf = reply_gbnf(schema, places_in(user), words_in(user), opening, written)
        backend.evaluate(ids, n_system)
        state = GrammarState(_import_llama(), backend.llm._model.vocab, backend.llm.n_vocab(),
                             gbnf)
        backend.max_tokens = 120
        drafted, stats = decode(backend.llm, state, backend.pieces(), head,
                                backend.llm.token_eos(), 120, time.perf_counter() + 300)
        state.free()
        backend.evaluate(ids, n_system)
        plain = backend.plain_decode(ids + head, compile_grammar(backend.llm, gbnf),
                                     backend.llm.token_eos(), time.perf_counter() + 300)
        assert drafted == plain, opening
        assert stats.passes < len(plain)  # the skeleton was checked in batches
        print(f"{opening}: {len(plain)} tokens in {stats.passes} passes "
              f"({stats.kept}/{stats.drafted} drafted kept)")
    backend.close()
