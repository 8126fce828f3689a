"""SmolLM2 (+ an optional LoRA adapter) as an :class:`~covillm.planning.llm.base.LLMBackend`.

Planner ``local-ft`` is :class:`~covillm.planning.llm_planner.LLMPlanner` over this backend with
the adapter of ``planner.finetuned_adapter``; without an adapter the same backend is the untuned
base model, so both are decoded and guarded the same way.

Decoding is greedy and, by default, constrained: at each step the highest-scoring token that keeps
the text a prefix of the reply language is taken (the ``top_k`` best are tried first, then, in score
order, every token whose first character the language allows next). The language is
the exact serialization :func:`covillm.planning.prompt.reply_text` writes, with the schema's
enums (catalog names, the n detected ids)::

    ok:      {("parts": [P(, P)*], )?"status": "ok", "steps": [S(, S){0,n-1}], "question": ""}
    P:       {("said": "<1-160 characters>", )?"component": "<name>", "where": "<phrase of line i>",
              "detection_id": <i>}
    S:       {("said": "<1-60 characters>", )?"component": "<name>", "detection_id": <id>}
    clarify: {"status": "clarify", "steps": [], "question": "<1-300 characters, no quotes>"}

checked by partial matching with the ``regex`` package. The first choice, plan or ask, is taken
on whole openings rather than token by token: with ``ℓ(o) = Σ_t log p(o_t | prompt, o_<t)`` over
the tokens of each opening the language admits (``{"parts": [{"said": "`` for a traced plan,
``{"status": "ok", ...`` for a bare one, ``{"status": "clarify", ...`` for a question), the reply
opens with ``argmax_o ℓ(o) − m·[o asks]``: asking must be ``e^m`` times likelier than planning
(``clarify_margin`` ``m``, nats; chosen on tuning scenes, never on the test).

Text the language fixes (the JSON skeleton between two choices) is tokenized and fed in one
forward pass instead of being decoded token by token, so a 4-step reply costs ~15 forward passes
instead of ~90. Decoding stops at a complete reply or after ``max_new_tokens`` (an unfinished
reply is rejected by the planner's parser and retried). The system prompt's keys/values come
from the base weights (:class:`covillm.finetune.lora.PrefixCache`), exactly as in training.

A part's ``where`` is one of the phrases the localization list gives detection ``i`` (or
``"id i"``), and its id is then ``i``; once the parts are written, each step's component is one
of them and its id the part's, and no component or detection is taken twice
(:func:`rest_pattern`). Every ``said`` is copied from the operator's words, whole words
within one clause (:mod:`covillm.grounding.clauses`), and the reply reads the words in order
(:func:`quote_fits`): the parts quote the clauses that say a place, none skipped and
none left over (:func:`covers_fit`), and the steps quote the order's names one clause after the
other (unless the words order by "after" or "before"). The component written after a ``said`` is
one the quoted words name (a clause that names none, an answer, is a part named elsewhere and not
yet taken: :func:`unnamed_may_be`), and a ``said`` closes only if the language still admits such
a component there (:func:`names_fit`); likewise a part's ``where`` says what its quote says
(:func:`places_fit`: "the second from the top" is the ``2nd from top``, not the ``top-most``;
"right of the gear" is ``right of #r`` with a gear at ``r``, and the gear already placed if one
is). A quote that can go nowhere (no token fits after it, or no quote can begin after it) is
given up: decoding returns to where it began and never writes it, or anything it begins, there
again (:func:`given_up`, :func:`led_nowhere`; at most ``max_backtracks`` times a reply).
The grammar only admits replies whose trace the validator can check: the model chooses quotes,
phrases, components and order, and the ids follow from the list.
"""

from __future__ import annotations

import re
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
from covillm.grounding.clauses import CLAUSE_BREAK, Spans
from covillm.grounding.naming import named, naming_clauses
from covillm.grounding.placing import (
    listed_rank,
    may_place,
    placed_clauses,
    says_place,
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


PARTS_OPEN = '{"parts": ['
STEPS_OPEN = '"status": "ok", "steps": ['
_SAID = r'(?:"said": "[^"\\\n]{1,60}", )?'
_QUOTE = r'(?:"said": "[^"\\\n]{1,160}", )?'


def _alt(options: Sequence[str]) -> str:
    return "(?:" + "|".join(options) + ")"


def _series(item: str, most: int | None = None) -> str:
    """One or more ``item`` separated by ``", "`` (at most ``most``)."""
    more = "*" if most is None else f"{{0,{max(0, most - 1)}}}"
    return item + r"(?:, " + item + r")" + more


def _part(names: Sequence[str], places: Sequence[str]) -> str:
    """A ``parts`` entry; ``places`` are ``'<phrase>", "detection_id": <id>'`` alternatives."""
    return (r'\{' + _QUOTE + r'"component": "' + _alt(names) + r'", "where": "' + _alt(places)
            + r"\}")


def reply_pattern(schema: dict[str, Any], places: Mapping[int, Sequence[str]] | None = None) -> str:
    """The regular expression of every reply :func:`reply_text` can write under ``schema``.

    With ``places`` (per id, the phrases of its localization line,
    :func:`covillm.planning.prompt.places_in`) an ok reply may open with its ``parts``; a part's
    ``where`` is one of those phrases and its ``detection_id`` the id whose line has it, so the
    model's choice is the phrase and the id follows from the list.
    """
    step = schema["properties"]["steps"]["items"]["properties"]
    names = [re.escape(n) for n in step["component"]["enum"]]
    ids = "|".join(str(i) for i in step["detection_id"].get("enum", [])) or r"\d+"
    item = (r'\{' + _SAID + r'"component": "' + _alt(names) + r'", "detection_id": (?:' + ids
            + r')\}')
    most = schema["properties"]["steps"].get("maxItems")
    steps = re.escape(STEPS_OPEN) + _series(item, most) + r'\], "question": ""\}'
    ok = r'\{' + steps
    pairs = [f'{re.escape(w)}", "detection_id": {i}' for i, ws in (places or {}).items()
             for w in ws]
    if pairs:
        ok = r'\{(?:' + re.escape(PARTS_OPEN[1:]) + _series(_part(names, pairs)) + r'\], )?' + steps
    clarify = r'\{"status": "clarify", "steps": \[\], "question": "[^"\\\n]{1,300}"\}'
    return f"(?:{ok}|{clarify})"


_DONE_PART = re.compile(r'\{(?:"said": "[^"]*", )?"component": "([^"]*)", "where": "([^"]*)", '
                        r'"detection_id": (\d+)\}')
def _parts_written(head: str) -> dict[int, str]:
    """The parts written in ``head``: detection id → component, in the order written."""
    return {int(m.group(3)): m.group(1) for m in _DONE_PART.finditer(head)}


_DONE_STEP = re.compile(r'\{(?:"said": "[^"]*", )?"component": "([^"]*)", "detection_id": (\d+)\}')


def rest_pattern(text: str, names: Sequence[str], places: Mapping[int, Sequence[str]]
                 ) -> str | None:
    """The language of the rest of a reply that opens with ``parts``, given ``text`` so far.

    Every rule here is one the validator enforces, applied while decoding: a part takes a
    component and a detection no earlier part took; once the parts are written, each step is one
    of them (its id the part's) and no component is planned twice. The next entry is drawn from
    what is left; the pattern is rebuilt each time an entry closes. ``None`` for a reply that does
    not open with parts (the fixed language applies).
    """
    if not text.startswith(PARTS_OPEN):
        return None
    head, sep, _ = text.partition(STEPS_OPEN)
    close = r'\], "question": ""\}'
    if not sep:
        done = list(_DONE_PART.finditer(text, len(PARTS_OPEN)))
        used_c = {m.group(1) for m in done}
        used_i = {int(m.group(3)) for m in done}
        free = [f'{re.escape(w)}", "detection_id": {i}' for i, ws in places.items()
                if i not in used_i for w in ws]
        free_names = [re.escape(n) for n in names if n not in used_c]
        any_step = r'\{' + _SAID + r'"component": "' + _alt([re.escape(n) for n in names]) + \
            r'", "detection_id": \d+\}'
        steps = re.escape(STEPS_OPEN) + _series(any_step) + close
        part = _part(free_names, free) if free and free_names else None
        end = done[-1].end() if done else len(PARTS_OPEN)
        if not done and part is None:
            return None
        more = "" if part is None else (r"(?:, " + part + r")*" if done else _series(part))
        return re.escape(text[:end]) + more + r"\], " + steps
    bound = [(c, i) for i, c in _parts_written(head).items()]
    done_steps = list(_DONE_STEP.finditer(text, len(head) + len(sep)))
    used = {m.group(1) for m in done_steps}
    free_pairs = [re.escape(c) + '", "detection_id": ' + str(i) for c, i in bound
                  if c not in used]
    item = (r'\{' + _SAID + r'"component": "' + _alt(free_pairs) + r"\}") if free_pairs else None
    if done_steps:
        more = "" if item is None else r"(?:, " + item + r")*"
        return re.escape(text[: done_steps[-1].end()]) + more + close
    if item is None:
        return None
    return re.escape(head + sep) + _series(item) + close


def closes_fit(text: str, names: Sequence[str], places: Mapping[int, Sequence[str]]) -> bool:
    """Where ``text`` has just closed an entry (and perhaps begun the next), whether it fits the
    language rebuilt for what is left (:func:`rest_pattern`). The decoding loop narrows the
    language only after a token is taken, so a token that closes an entry and goes on ("}, ")
    must already meet the narrower one, or a fifth step could follow four."""
    if "}" not in text[-8:] or not names:
        return True
    import regex

    narrow = rest_pattern(text, names, places)
    return narrow is None or bool(regex.fullmatch(narrow, text, partial=True))


_SAID_OPEN = '"said": "'
_ENTRY_OPEN = "{" + _SAID_OPEN  # an entry that quotes


def _last_said(text: str, opener: str = _SAID_OPEN) -> tuple[int, str, int | None] | None:
    """The ``said`` written last in ``text``: where its value begins, the value (so far), and
    where its closing quote ends (``None`` while it is being written); ``None``: no quote."""
    at = text.rfind(opener)
    if at < 0:
        return None
    begin = at + len(opener)
    close = text.find('"', begin)
    return (begin, text[begin:], None) if close < 0 else (begin, text[begin:close], close + 1)
_SAID_DONE = re.compile(r'"said": "([^"]*)"')


def _free_at(words: str, value: str, taken: list[tuple[int, int]]) -> int:
    """Where ``value`` occurs in ``words`` without overlapping a ``taken`` span; ``-1``: nowhere."""
    at = words.find(value)
    while at >= 0:
        if all(at + len(value) <= a or at >= b for a, b in taken):
            return at
        at = words.find(value, at + 1)
    return -1


_ORDER_WORDS = re.compile(r"\b(?:after|before)\b", re.IGNORECASE)


def _words_at(words: str, value: str, after: int, closed: bool) -> list[int]:
    """Where, at or after ``after``, ``value`` begins a word of ``words`` (and, when
    ``closed``, ends one)."""
    out, at = [], words.find(value, after)
    while at >= 0:
        end = at + len(value)
        if (at == 0 or not words[at - 1].isalnum()) and (
                not closed or end == len(words) or not words[end].isalnum()):
            out.append(at)
        at = words.find(value, at + 1)
    return out


def _skips(a: int, b: int, spans: Spans) -> bool:
    return any(a <= begin and end <= b for begin, end in spans)


@lru_cache(maxsize=1024)
def _ends(quotes: tuple[str, ...], words: str, kept: Spans, free_start: bool) -> frozenset[int]:
    """Where the last of ``quotes`` may end when each is read after the one before, whole
    words, and none skips a ``kept`` span (the first may, with ``free_start``); empty: the
    quotes cannot be read so. Cached: every candidate token of a step reads the same earlier
    quotes."""
    ends = frozenset({0})
    for k, q in enumerate(quotes):
        ends = frozenset(at + len(q) for a in ends for at in _words_at(words, q, a, closed=True)
                         if (k == 0 and free_start) or not _skips(a, at, kept))
        if not ends:
            break
    return ends


def quote_fits(text: str, words: str, catalog: Catalog | None = None) -> bool:
    """Whether the ``said`` values of the reply so far copy ``words``: each, finished or being
    written, is a piece of them made of whole words within one clause (no
    :data:`~covillm.grounding.clauses.CLAUSE_BREAK` inside). The parts quote pieces in the
    order the words say them, each after the one before; with ``catalog``, a part never skips
    a clause that says a place (:func:`~covillm.grounding.placing.placed_clauses`): every such
    clause describes a part. The steps quote in order too, unless the words order by "after"
    or "before" (then their names are only disjoint pieces), and, with ``catalog``, a step
    never skips a clause that names a part (:func:`~covillm.grounding.naming.naming_clauses`):
    "X first, then Y, then Z" is X, Y, Z."""
    last = _last_said(text)
    if last is None:
        return True
    begin, value, end = last
    if CLAUSE_BREAK.search(value):
        return False
    head = text[: begin - len(_SAID_OPEN)]
    cut = head.find(STEPS_OPEN)
    if cut < 0 or not _ORDER_WORDS.search(words):
        earlier = tuple(_SAID_DONE.findall(head if cut < 0 else head[cut:]))
        kept: Spans = ()
        if catalog is not None:
            kept = placed_clauses(words, catalog) if cut < 0 else naming_clauses(words, catalog)
        first = cut >= 0 and not earlier  # the first step may follow any description
        return any((first or not _skips(a, at, kept))
                   for a in _ends(earlier, words, kept, free_start=cut >= 0)
                   for at in _words_at(words, value, a, closed=end is not None))
    taken: list[tuple[int, int]] = []
    for earlier_step in _SAID_DONE.findall(head[cut:]):
        at = _free_at(words, earlier_step, taken)
        if at >= 0:
            taken.append((at, at + len(earlier_step)))
    return _free_at(words, value, taken) >= 0


def covers_fit(text: str, words: str, catalog: Catalog) -> bool:
    """Whether, once the parts are closed, every clause that says a place has a part's quote
    (no clause after the last quote is left undescribed)."""
    close = text.find("]")
    if close < 0 or not text.startswith(PARTS_OPEN):
        return True
    placed = placed_clauses(words, catalog)
    ends = _ends(tuple(_SAID_DONE.findall(text[:close])), words, placed, free_start=False)
    return not ends or not any(b >= max(ends) for b, _ in placed)


def given_up(text: str) -> tuple[int, str] | None:
    """The quote to give up when no token fits after ``text``: the one being written, or, when
    none has begun (its value still empty) or the dead end comes after it, the last one
    written; as ``(where its value begins, the value)``; ``None``: no quote to give up."""
    last = _last_said(text)
    if last is None:
        return None
    begin, value, end = last
    if end is None and not value:
        last = _last_said(text[: begin - len(_SAID_OPEN)])
        if last is None:
            return None
        begin, value, end = last
    return begin, value


_COMPONENT = ', "component": "'


def _admits(head: str, names: Sequence[frozenset[str]], value: str, pattern: Any) -> bool:
    """Whether some component the ``names`` denote begins with ``value`` and may follow
    ``head`` (the entry up to its component's opening quote) in the language."""
    return any(c.startswith(value) and pattern.fullmatch(head + c + '"', partial=True)
               for c in sorted(set().union(*names)))


def unnamed_may_be(words: str, taken: set[str], catalog: Catalog) -> tuple[frozenset[str], ...]:
    """The parts a clause that names none ("The second one from the right", an answer) may be:
    those the operator's ``words`` name without ambiguity ("small gear", not "round peg") and no
    earlier part took; when there is none of them, any part the words name."""
    names = named(words, catalog)
    sure = {c for n in names if len(n) == 1 for c in n} - taken
    return (frozenset(sure),) if sure else names


def names_fit(text: str, pattern: Any, catalog: Catalog, words: str = "") -> bool:
    """Whether the entry being written can still plan what it quotes.

    With ``names`` the parts its ``said`` names (:func:`covillm.grounding.naming.named`; for a
    part whose clause names none, "Detection 4", the parts :func:`unnamed_may_be`, since no part
    is planned that the operator did not name): once the ``said`` is
    closed, its component must be one of them, begin with what is written of it, and be one the
    language admits there (``pattern``: a component no earlier part took, for parts; a part not
    yet planned, for steps). A step's ``said`` is one name (or a detection's number), so the
    rule applies while it is written too: it names at most one part, and one the plan can still
    take.
    """
    last = _last_said(text, _ENTRY_OPEN)
    if last is None:
        return True
    begin, said, end = last
    step = STEPS_OPEN in text[:begin]
    if end is None:  # the quote is being written
        if not step:
            return True
        names = named(said, catalog)
        return not names or (len(names) == 1
                             and _admits(text + '"' + _COMPONENT, names, "", pattern))
    names = named(said, catalog)
    if step and len(names) != 1:
        return not names and not any(ch.isalpha() for ch in said)  # "3": a detection
    if not names and not step:
        taken = set(_parts_written(text[: begin - len(_ENTRY_OPEN)]).values())
        names = unnamed_may_be(words, taken, catalog)
    if not names:
        return True
    after = text[end:]
    if len(after) <= len(_COMPONENT):
        if not _COMPONENT.startswith(after):
            return True
        value = ""
    else:
        if not after.startswith(_COMPONENT):
            return True
        value = after[len(_COMPONENT):]
        if '"' in value:
            return any(value.partition('"')[0] in n for n in names)
    return _admits(text[:end] + _COMPONENT, names, value, pattern)


_WHERE = '"where": "'
_CHOSEN = re.compile(r', "component": "([^"]*)", ')


def places_fit(text: str, pattern: Any, catalog: Catalog,
               places: Mapping[int, Sequence[str]], words: str = "") -> bool:
    """Whether the part being written can still be placed as its quote says: once its ``said``
    is closed, it must say a place (:func:`~covillm.grounding.placing.says_place`, or be a name
    a listing places), some phrase of a detection no earlier part took must say what the quote says
    (:func:`covillm.grounding.placing.may_place`: anchors checked against the parts written so
    far and the part's own component, a listed name by its rank in the operator's ``words``),
    and, once the ``where`` is
    begun, begin with what is written and be one the language admits there."""
    last = _last_said(text, _ENTRY_OPEN)
    if last is None:
        return True
    begin, said, end = last
    if end is None or STEPS_OPEN in text[:begin]:
        return True
    if not (says_place(said, catalog) or listed_rank(said, words, catalog)):
        return False  # a part's quote is the clause that says where it lies
    bound = _parts_written(text[: begin - len(_ENTRY_OPEN)])
    free = [w for i, ws in places.items() if i not in bound for w in ws]
    rest = text[end:]
    k = rest.find(_WHERE)
    if k < 0:
        return any(may_place(said, w, catalog, bound, words) for w in free)
    value = rest[k + len(_WHERE):]
    chosen = _CHOSEN.match(rest)
    component = chosen.group(1) if chosen else None
    if '"' in value:
        return may_place(said, value.partition('"')[0], catalog, bound, words, component)
    head = text[: end + k + len(_WHERE)]
    return any(w.startswith(value) and may_place(said, w, catalog, bound, words, component)
               and pattern.fullmatch(head + w + '"', partial=True) for w in free)


def led_nowhere(text: str, dead: Mapping[str, set[str]]) -> bool:
    """Whether the last ``said`` of ``text`` begins with a quote that was a dead end at the same
    point of the reply before (``dead``: reply prefix → quotes the decoder gave up there)."""
    last = _last_said(text) if dead else None
    if last is None:
        return False
    begin, value, _ = last
    return any(value.startswith(d) for d in dead.get(text[:begin], ()))


@dataclass
class _Request:
    """What the decoding checks need of one request: the operator's words (what every ``said``
    copies), the localization phrases per id, the component names, and, filled while decoding,
    the quotes given up per reply prefix (:func:`led_nowhere`)."""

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
        """Whether ``text`` is a prefix of the language, its quotes copy the operator's words,
        each component is one its quote names, each place says what its quote says, and no
        quote is one that led nowhere before."""
        return (bool(pattern.fullmatch(text, partial=True))
                and quote_fits(text, req.words, self.catalog)
                and covers_fit(text, req.words, self.catalog)
                and closes_fit(text, req.names, req.places)
                and names_fit(text, pattern, self.catalog, req.words)
                and places_fit(text, pattern, self.catalog, req.places, req.words)
                and not led_nowhere(text, req.dead))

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
