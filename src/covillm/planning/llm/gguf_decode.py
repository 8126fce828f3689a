"""Greedy decoding under a GBNF grammar that checks the grammar's forced text in one batch.

Much of a reply is fixed by its grammar: the JSON keys and punctuation, the rest of a catalog
name once its first words are written, an id that follows from its ``where``. Token by token,
each of those tokens still costs one forward pass. This decoder drafts them instead and lets the
model check the draft in one batch (speculative decoding with the grammar as the draft model):

- the *allowed set* ``G(s)`` of grammar state ``s`` is the tokens the grammar sampler leaves
  finite (``llama_sampler_apply`` on zero logits);
- when every token of ``G(s)`` is a prefix of the longest one, ``t*``, the text of ``t*`` is the
  only way on, and ``t*`` is drafted; drafting goes on from ``s·t*`` until a state offers a real
  choice (or ``max_draft`` tokens);
- the chosen token and the draft ``d_1 … d_k`` are evaluated in one batch with the logits of
  every position; ``d_j`` is kept while ``d_j = argmax_{t ∈ G(s_{j-1})} logit_{j-1}(t)``, the
  token greedy decoding would have chosen there, and the cache is cut after the last kept one.

So the reply is *exactly* the greedy reply under the grammar (the draft only decides which
forward passes can be shared), and a draft the model disagrees with costs one batch row.
"""

from __future__ import annotations

import ctypes
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from covillm.planning.llm.base import LLMError, LLMTimeoutError


@dataclass
class DecodeStats:
    """What one decode did: tokens written, forward passes (batches) and drafted tokens kept."""

    tokens: int = 0
    passes: int = 0
    drafted: int = 0
    kept: int = 0
    tokens_per_pass: list[int] = field(default_factory=list)


class GrammarState:
    """A llama.cpp grammar sampler and the allowed sets of its states (module docstring)."""

    def __init__(self, llama_cpp: Any, vocab: Any, n_vocab: int, text: str,
                 handle: Any = None) -> None:
        import numpy as np

        self.lc, self.vocab, self.n_vocab = llama_cpp, vocab, n_vocab
        self.handle = handle or llama_cpp.llama_sampler_init_grammar(
            vocab, text.encode("utf-8"), b"root")
        if not self.handle:
            raise LLMError("the reply grammar does not parse (llama.cpp refused it)")
        self._data = np.recarray((n_vocab,), dtype=np.dtype(
            [("id", np.intc), ("logit", np.single), ("p", np.single)], align=True))
        self._ids = np.arange(n_vocab, dtype=np.intc)
        self._arr = llama_cpp.llama_token_data_array(
            data=self._data.ctypes.data_as(llama_cpp.llama_token_data_p), size=n_vocab,
            selected=-1, sorted=False)

    def allowed(self) -> Any:
        """The token ids the grammar admits next (sorted)."""
        import numpy as np

        self._data.id[:] = self._ids
        self._data.logit[:] = 0.0
        self._data.p[:] = 0.0
        self._arr.size = self.n_vocab
        self._arr.sorted = False
        self.lc.llama_sampler_apply(self.handle, ctypes.byref(self._arr))
        n = int(self._arr.size)
        ids, logits = self._data.id[:n], self._data.logit[:n]
        return np.sort(ids[np.isfinite(logits)])

    def accept(self, token: int) -> None:
        self.lc.llama_sampler_accept(self.handle, token)

    def clone(self) -> GrammarState:
        return GrammarState(self.lc, self.vocab, self.n_vocab, "",
                            handle=self.lc.llama_sampler_clone(self.handle))

    def free(self) -> None:
        if self.handle:
            self.lc.llama_sampler_free(self.handle)
            self.handle = None


def forced(allowed: Any, pieces: list[bytes]) -> int | None:
    """The token whose text every allowed token's text begins (the longest allowed one, when all
    others are prefixes of it), else ``None``."""
    if len(allowed) == 0:
        return None
    longest = max((int(t) for t in allowed), key=lambda t: len(pieces[t]))
    top = pieces[longest]
    return longest if all(top.startswith(pieces[int(t)]) for t in allowed) else None


def decode(llm: Any, grammar: GrammarState, pieces: list[bytes], head: list[int],
           eos: int, max_tokens: int, deadline: float, max_draft: int = 24,
           logits: Callable[[int], Any] | None = None) -> tuple[list[int], DecodeStats]:
    """Greedy tokens after ``head`` (already a prefix of the grammar's language, not yet in the
    cache, which holds the prompt) until the grammar ends (EOS) or ``max_tokens``.

    ``llm`` is a ``llama_cpp.Llama`` whose cache ends at the prompt; ``logits(n)`` returns the
    last ``n`` rows of logits of the last batch (float64 array ``(n, n_vocab)``)."""
    import numpy as np

    stats = DecodeStats()
    rows_of = logits or (lambda n: _rows(llm, n))
    row = _eval(llm, head, rows_of)[-1]
    stats.passes += 1
    new: list[int] = []
    allowed = grammar.allowed()
    while len(new) < max_tokens:
        if time.perf_counter() > deadline:
            raise LLMTimeoutError("the reply did not finish in time")
        if len(allowed) == 0:
            break
        tok = int(allowed[int(np.argmax(row[allowed]))])
        if tok == eos:
            break
        grammar.accept(tok)
        new.append(tok)
        if len(new) >= max_tokens:
            break
        draft: list[int] = []
        sets: list[Any] = []
        sim = grammar.clone()
        try:
            while len(draft) < max_draft:
                a = sim.allowed()
                t = forced(a, pieces)
                sets.append(a)
                if t is None or t == eos:
                    break
                draft.append(t)
                sim.accept(t)
        finally:
            sim.free()
        batch = [tok, *draft]
        rows = _eval(llm, batch, rows_of)
        stats.passes += 1
        stats.drafted += len(draft)
        kept = 0
        for j, d in enumerate(draft):
            a = sets[j]
            if int(a[int(np.argmax(rows[j][a]))]) != d or len(new) >= max_tokens:
                break
            grammar.accept(d)
            new.append(d)
            kept += 1
        stats.kept += kept
        stats.tokens_per_pass.append(1 + kept)
        _cut(llm, len(batch) - 1 - kept)
        row = rows[kept]
        allowed = sets[kept] if kept < len(sets) else grammar.allowed()
    stats.tokens = len(new)
    return new, stats


def _rows(llm: Any, n: int) -> Any:
    import numpy as np

    out = np.ctypeslib.as_array(llm._ctx.get_logits(), shape=(n, llm.n_vocab()))
    return out.astype(np.float64)


def _eval(llm: Any, tokens: list[int], rows_of: Callable[[int], Any]) -> Any:
    """Evaluate ``tokens`` after the cache in one batch; the logits after each of them."""
    n_past = llm.n_tokens
    llm._batch.set_batch(batch=tokens, n_past=n_past, logits_all=True)
    llm._ctx.decode(llm._batch)
    llm.input_ids[n_past: n_past + len(tokens)] = tokens
    llm.n_tokens = n_past + len(tokens)
    return rows_of(len(tokens))


def _cut(llm: Any, drop: int) -> None:
    """Drop the last ``drop`` tokens from the cache."""
    if drop > 0:
        llm.n_tokens -= drop
        llm._ctx.kv_cache_seq_rm(-1, llm.n_tokens, -1)


def vocab_pieces(llama_cpp: Any, llm: Any) -> list[bytes]:
    """The text of every token of ``llm``'s vocabulary (special tokens as written)."""
    buf = ctypes.create_string_buffer(256)
    vocab = llm._model.vocab
    out = []
    for t in range(llm.n_vocab()):
        n = llama_cpp.llama_token_to_piece(vocab, t, buf, len(buf), 0, True)
        out.append(buf.raw[: max(n, 0)])
    return out
