"""SmolLM2 (+ an optional LoRA adapter) as an :class:`~covillm.planning.llm.base.LLMBackend`.

Planner ``local-ft`` is :class:`~covillm.planning.llm_planner.LLMPlanner` over this backend with
the adapter of ``planner.finetuned_adapter``; without an adapter the same backend is the untuned
base model, so both are decoded and guarded the same way.

Decoding is greedy and, by default, constrained: at each step the highest-scoring token that keeps
the text a prefix of the reply language is taken (the ``top_k`` best are tried first, then, in score
order, every token whose first character the language allows next). The language and its rules
are those of :mod:`covillm.finetune.reply_rules` (schema, places from the id's line, nothing
twice, quotes verbatim from the operator's words, a quote's component one it names), checked by
partial matching with the ``regex`` package; no rule assumes how the operator phrases a request.

The first choice, plan or ask, is taken on whole openings rather than token by token: with
``ℓ(o) = Σ_t log p(o_t | prompt, o_<t)`` over the tokens of each opening the language admits
(``{"parts": [{"said": "`` for a traced plan, ``{"status": "ok", ...`` for a bare one,
``{"status": "clarify", ...`` for a question), the reply opens with
``argmax_o ℓ(o) − m·[o asks]``: asking must be ``e^m`` times likelier than planning
(``clarify_margin`` ``m``, nats; chosen on tuning scenes, never on the test).

Text the language fixes (the JSON skeleton between two choices) is tokenized and fed in one
forward pass instead of being decoded token by token, so a 4-step reply costs ~15 forward passes
instead of ~90. Decoding stops at a complete reply or after ``max_new_tokens`` (an unfinished
reply is rejected by the planner's parser and retried). The system prompt's keys/values come
from the base weights (:class:`covillm.finetune.lora.PrefixCache`), exactly as in training.
A quote after which no rule can be met (no token fits after it) is given up: decoding returns to
where it began and never writes it, or anything it begins, there again (at most
``max_backtracks`` times a reply).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from covillm.catalog import Catalog, load_catalog
from covillm.config import PlannerSettings
from covillm.finetune import FinetuneError
from covillm.finetune.lora import PrefixCache, _require, load_base, prompt_text, set_threads
from covillm.finetune.reply_rules import (
    STEPS_OPEN,
    given_up,
    reply_fits,
    reply_pattern,
    rest_pattern,
)
from covillm.planning.llm.base import LLMBackend, LLMCall, LLMTimeoutError, LLMUnavailableError
from covillm.planning.prompt import places_in, words_in

DEFAULT_ADAPTER = "adapters/smollm2-lora"
_CHARS = [chr(c) for c in range(32, 127)]

OPENINGS = {
    "plan": '{"parts": [{"said": "',
    "bare": '{"status": "ok", "steps": [{"',
    "ask": '{"status": "clarify", "steps": [], "question": "',
}
CLARIFY_MARGIN = PlannerSettings().clarify_margin  # one default: the config's


def _common(a: Sequence[int], b: Sequence[int]) -> int:
    """Length of the common prefix of two token lists."""
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        n += 1
    return n


@dataclass
class _Request:
    """What the decoding checks need of one request: the operator's words (what every ``said``
    copies), the localization phrases per id, the component names, and, filled while decoding,
    the quotes given up per reply prefix (:func:`~covillm.finetune.reply_rules.led_nowhere`)."""

    words: str
    places: Mapping[int, Sequence[str]]
    names: Sequence[str]
    dead: dict[str, set[str]] = field(default_factory=dict)


@lru_cache(maxsize=2)
def _load(adapter: str | None) -> tuple[Any, Any, dict[str, PrefixCache]]:
    model, tok = load_base()
    if adapter is not None:
        _, _, peft = _require()
        try:
            model = peft.PeftModel.from_pretrained(model, adapter)
        except (OSError, ValueError) as exc:
            raise LLMUnavailableError(f"cannot load LoRA adapter {adapter}: {exc}") from exc
    model.eval()
    return model, tok, {}


class TransformersBackend(LLMBackend):
    """Greedy, grammar-constrained decoding with transformers; base model or base + LoRA."""

    reads_cues = False  # the tuned model is trained on the dataset's prompts (no parser reading)

    def __init__(
        self,
        adapter: str | Path | None = None,
        timeout_s: float = 60.0,
        max_new_tokens: int = 320,
        constrained: bool = True,
        top_k: int = 20,
        threads: int | None = 1,
        clarify_margin: float = CLARIFY_MARGIN,
        catalog: Catalog | None = None,
        max_backtracks: int = 12,
    ) -> None:
        if adapter is not None and not (Path(adapter) / "adapter_config.json").is_file():
            raise LLMUnavailableError(
                f"no LoRA adapter at {adapter}: train one with `covillm finetune local`"
            )
        try:
            set_threads(threads)
            self.model, self.tok, self._prefixes = _load(
                str(adapter) if adapter is not None else None
            )
        except FinetuneError as exc:
            raise LLMUnavailableError(str(exc)) from exc
        self.adapter = str(adapter) if adapter is not None else None
        self.name = "local-ft" if adapter is not None else "local-hf"
        self.model_id = f"SmolLM2-135M-Instruct+{Path(adapter).name}" if adapter else \
            "SmolLM2-135M-Instruct"
        self.timeout_s = timeout_s
        self.max_new_tokens = max_new_tokens
        self.constrained = constrained
        self.top_k = top_k
        self.clarify_margin = clarify_margin
        self.catalog = catalog or load_catalog()  # what a quoted name denotes (names_fit)
        self.max_backtracks = max_backtracks
        self.openings: dict[str, float] = {}  # ℓ(o) of the last request (diagnostics)
        self.eos_id = int(self.tok.convert_tokens_to_ids("<|im_end|>"))
        self._pieces: dict[int, str] = {}
        self._all: list[str] = []
        self._by_first: dict[str, list[int]] | None = None

    def _prefix(self, system: str) -> PrefixCache:
        if system not in self._prefixes:
            self._prefixes[system] = PrefixCache(self.model, self.tok, system)
        return self._prefixes[system]

    def _piece(self, token: int) -> str:
        if token not in self._pieces:
            self._pieces[token] = self.tok.decode([token])
        return self._pieces[token]

    def complete(
        self,
        messages: Sequence[dict[str, str]],
        schema: dict[str, Any],
        allowed_ids: Sequence[int],
    ) -> LLMCall:
        import regex
        import torch

        t0 = time.perf_counter()
        msgs = list(messages)
        ids = list(self.tok(prompt_text(self.tok, msgs), add_special_tokens=False)["input_ids"])
        past, rest = (None, ids)
        if msgs and msgs[0].get("role") == "system":
            past, rest = self._prefix(msgs[0]["content"]).split(ids)
        user = next((m["content"] for m in msgs if m.get("role") == "user"), "")
        places = places_in(user)
        words = words_in(user)  # what every `said` must copy
        names = list(schema["properties"]["steps"]["items"]["properties"]["component"]["enum"])
        pattern = regex.compile(reply_pattern(schema, places)) if self.constrained else None
        narrowed: tuple[bool, int] | None = None  # entries closed when `pattern` was built
        cached = ids[: len(ids) - len(rest)]  # tokens the cache holds (the system prompt)
        want = list(ids)  # tokens the cache should hold: prompt, then the reply so far
        start = len(ids)
        req = _Request(words, places, names)
        backtracks = 0
        with torch.no_grad():
            for _ in range(2 * self.max_new_tokens):
                if time.perf_counter() - t0 > self.timeout_s:
                    raise LLMTimeoutError(
                        f"{self.model_id} did not finish within {self.timeout_s:g} s"
                    )
                # bring the cache to `want` (rewinding where it differs); logits at its end
                lcp = _common(cached, want)
                if lcp == len(want):
                    lcp -= 1
                if past is not None and lcp < len(cached):
                    past.crop(lcp - len(cached))  # negative: tokens to drop
                out = self.model(input_ids=torch.tensor([want[lcp:]]), past_key_values=past,
                                 use_cache=True, logits_to_keep=1)
                past, cached = out.past_key_values, list(want)
                text = self.tok.decode(want[start:])
                if pattern is not None and places:
                    key = (STEPS_OPEN in text, text.count("}"))
                    if key != narrowed:
                        narrowed = key
                        narrow = rest_pattern(text, names, places)
                        tighter = regex.compile(narrow) if narrow else None
                        # never narrow into a dead end: the text so far must still fit
                        if tighter is not None and tighter.fullmatch(text, partial=True):
                            pattern = tighter
                if len(want) - start >= self.max_new_tokens or (
                    pattern is not None and pattern.fullmatch(text)
                ):
                    break
                if pattern is not None and len(want) == start:
                    opening = self._open(out.logits[0, -1], past, want, pattern)
                    if opening:
                        want = want + opening
                        continue
                token = self._choose(out.logits[0, -1], text, pattern, req)
                said = given_up(text) if token is None and pattern is not None else None
                if said is not None and backtracks < self.max_backtracks:
                    # a quote that cannot go on: never write it (or anything it begins) here
                    # again; go back to where it started and let the model quote otherwise
                    begin, value = said
                    req.dead.setdefault(text[:begin], set()).add(value)
                    backtracks += 1
                    keep = next(k for k in range(len(want) - start, -1, -1)
                                if len(self.tok.decode(want[start:start + k])) <= begin)
                    want = want[: start + keep]
                    continue
                if token is None or token == self.eos_id:
                    break
                text += self._piece(token)
                want.append(token)
                if pattern is None or pattern.fullmatch(text):
                    continue
                forced = self._forced(text, pattern)
                if forced:
                    # the skeleton that must follow, tokenized as in training (BPE merges
                    # across it); the last token is held back: it may merge with what follows
                    # (no gain over the chosen token: let the model choose the next one)
                    canon = list(self.tok(text + forced, add_special_tokens=False)["input_ids"])
                    if len(canon) - 1 > len(want) - start:
                        want = want[:start] + canon[:-1]
        text = self.tok.decode(want[start:])
        n_new = len(want) - start
        return LLMCall.from_text(
            text, latency_s=time.perf_counter() - t0, prompt_tokens=len(ids),
            completion_tokens=n_new, model=self.model_id,
            mode="grammar" if self.constrained else "greedy",
        )

    def _open(self, logits: Any, past: Any, want: list[int], pattern: Any) -> list[int]:
        """The tokens of the opening to write (the last held back: it may merge with what
        follows), scored as the module docstring says; ``past`` holds ``want`` and is left so."""
        import torch

        scored: dict[str, float] = {}
        toks: dict[str, list[int]] = {}
        first = torch.log_softmax(logits.float(), dim=-1)
        for name, text in OPENINGS.items():
            if not pattern.fullmatch(text, partial=True):
                continue
            ids = list(self.tok(text, add_special_tokens=False)["input_ids"])[:-1]
            lp = float(first[ids[0]])
            if len(ids) > 1:
                out = self.model(input_ids=torch.tensor([ids[:-1]]), past_key_values=past,
                                 use_cache=True)
                logp = torch.log_softmax(out.logits[0].float(), dim=-1)
                lp += float(sum(logp[k, t] for k, t in enumerate(ids[1:])))
                past.crop(-(len(ids) - 1))  # back to the prompt (negative: tokens to drop)
            scored[name], toks[name] = lp, ids
        self.openings = scored
        if len(scored) < 2:
            return []
        best = max(scored, key=lambda k: scored[k] - (self.clarify_margin if k == "ask" else 0.0))
        return toks[best]

    def _forced(self, text: str, pattern: Any) -> str:
        """The characters the language allows as the only continuation of ``text``."""
        if pattern is None:
            return ""
        out = ""
        while len(out) < 200 and not pattern.fullmatch(text + out):
            nxt = [c for c in _CHARS if pattern.fullmatch(text + out + c, partial=True)]
            if len(nxt) != 1:
                break
            out += nxt[0]
        return out

    def _vocab(self) -> tuple[list[str], dict[str, list[int]]]:
        """Every token's text, and the tokens grouped by their first character (built once)."""
        if self._by_first is None:
            n = len(self.tok)
            pieces = self.tok.batch_decode([[i] for i in range(n)])
            groups: dict[str, list[int]] = {}
            for i, p in enumerate(pieces):
                if p and i != self.eos_id:
                    groups.setdefault(p[0], []).append(i)
            self._all = pieces
            self._by_first = groups
        return self._all, self._by_first

    def _fits(self, text: str, pattern: Any, req: _Request) -> bool:
        """Whether ``text`` keeps every rule of :mod:`covillm.finetune.reply_rules` and begins
        no quote that led nowhere before."""
        return reply_fits(text, pattern, req.words, req.names, req.places, self.catalog,
                          req.dead)

    def _choose(self, logits: Any, text: str, pattern: Any, req: _Request) -> int | None:
        if pattern is None:
            return int(logits.argmax())
        for token in logits.topk(self.top_k).indices.tolist():
            if token != self.eos_id and self._fits(text + self._piece(token), pattern, req):
                return int(token)
        # none of the best fits: among the tokens whose first character may come next, the
        # best-scoring one that fits
        pieces, by_first = self._vocab()
        cands = [i for c, ids in by_first.items()
                 if pattern.fullmatch(text + c, partial=True) for i in ids]
        if not cands:
            return None
        import torch

        idx = torch.tensor(cands)
        for j in logits[idx].argsort(descending=True).tolist():
            token = cands[j]
            if self._fits(text + pieces[token], pattern, req):
                return int(token)
        return None


def make_ft_planner(settings: PlannerSettings, catalog: Catalog) -> Any:
    """Planner ``local-ft``: LLMPlanner over SmolLM2 + ``settings.finetuned_adapter``."""
    from covillm.planning.llm_planner import LLMPlanner

    adapter = settings.finetuned_adapter or DEFAULT_ADAPTER
    backend = TransformersBackend(adapter, timeout_s=settings.timeout_s,
                                  clarify_margin=settings.clarify_margin, catalog=catalog)
    return LLMPlanner(backend, catalog, retries=settings.retries, name="local-ft")
