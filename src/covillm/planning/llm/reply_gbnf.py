"""The tuned model's reply language as a llama.cpp GBNF grammar (planner ``local-ft-gguf``).

The language is the exact serialization :func:`covillm.planning.prompt.reply_text` writes, built
from the same pieces as the transformers backend's (the schema's enums, the localization
phrases per id, the operator's words); it keeps only rules every correct reply obeys::

    plan:    {"parts": [P(, P){0,n-1}], "status": "ok", "steps": [S(, S){0,n-1}], "question": ""}
    P:       {("said": "<quote>", )?"component": "<name>", "where": "<phrase of line i>",
              "detection_id": i}
    S:       {("said": "<quote>", )?"component": "<name>", "detection_id": <id>}
    bare:    {"status": "ok", "steps": [S(, S){0,n-1}], "question": ""}
    clarify: {"status": "clarify", "steps": [], "question": "<1-300 characters, no quotes>"}

``n`` is the number of detections, ``<name>`` a catalog name, ``<id>`` a detected id, and a
``where`` one of the phrases line ``i`` of the localization list gives (or ``id i``), followed by
that ``i``: the model picks the phrase and the id follows from the list. A ``<quote>`` is a
verbatim piece of the operator's words that begins and ends at a word boundary, across commas
and "then" alike (how the operator splits a request is no rule of the reply). Only characters a
JSON string would escape (quotes, backslashes, line breaks) end a piece: with a segment's words
``w_0 … w_m`` and ``s_k`` the text between ``w_k`` and ``w_{k+1}``, rule
``r_k ::= w_k (s_k r_{k+1})?`` spells every piece that starts at ``w_k``, and a quote is any
``r_k`` (grammar size linear in the words).

The reply opens with one of three fixed :data:`OPENINGS`; the backend scores them and starts
the grammar where the chosen one ends (:func:`reply_gbnf` with ``written``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

OPENINGS = {
    "plan": '{"parts": [{"said": "',
    "bare": '{"status": "ok", "steps": [{"',
    "ask": '{"status": "clarify", "steps": [], "question": "',
}
QUESTION_MAX_CHARS = 300
# the fixed text between the choices, as json.dumps writes it
_K_SAID = '"said": "'
_Q_END = '", '
_K_COMPONENT = '"component": "'
_K_WHERE = '", "where": "'
_K_ID = '", "detection_id": '
_STEPS_END = '], "question": ""}'
_PARTS_END = '], "status": "ok", "steps": ['
_ASK_END = '"}'
_UNQUOTABLE = re.compile(r'["\\\x00-\x1f]')  # never inside a JSON string the model writes
_WORD = re.compile(r"[^\W_]+")  # a run of letters and digits


def lit(text: str) -> str:
    """``text`` as a GBNF string literal."""
    body = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{body}"'


def _alt(items: Sequence[str]) -> str:
    return "(" + " | ".join(items) + ")"


def quote_rules(words: str) -> tuple[list[str], list[str]]:
    """``(rules, starts)``: GBNF rules ``q-c-k`` spelling every whole-word piece of ``words``
    that starts at word ``k`` of segment ``c`` (the words between characters a JSON string
    would escape; module docstring), and the names of those start rules."""
    rules: list[str] = []
    starts: list[str] = []
    segments = _UNQUOTABLE.split(words)
    for c, seg in enumerate(segments):
        found = list(_WORD.finditer(seg))
        for k, m in enumerate(found):
            name = f"q-{c}-{k}"
            if k + 1 < len(found):
                gap = seg[m.end(): found[k + 1].start()]
                rules.append(f"{name} ::= {lit(m.group())} ({lit(gap)} q-{c}-{k + 1})?")
            else:
                rules.append(f"{name} ::= {lit(m.group())}")
            starts.append(name)
    return rules, starts


def reply_gbnf(schema: dict[str, Any], places: Mapping[int, Sequence[str]], words: str,
               opening: str, written: str = "") -> str:
    """The grammar of the replies that open with ``OPENINGS[opening]``, from the point where
    ``written`` (a prefix of that opening) ends."""
    head = OPENINGS[opening]
    if not head.startswith(written):
        raise ValueError(f"{written!r} does not begin the {opening} opening")
    step = schema["properties"]["steps"]["items"]["properties"]
    names = _alt([lit(n) for n in step["component"]["enum"]])
    ids = [str(i) for i in step["detection_id"].get("enum", [])]
    n = int(schema["properties"]["steps"].get("maxItems") or max(1, len(ids)))
    more = f"{{0,{n - 1}}}"
    quote_r, starts = quote_rules(words)
    rules = [r'qchar ::= [^"\\\x00-\x1f]', *quote_r]
    said = ""
    if starts:
        rules.append(f"quote ::= {_alt(starts)}")
        said = f"({lit(_K_SAID)} quote {lit(_Q_END)})? "
    ident = _alt([lit(i) for i in ids]) if ids else "[0-9]+"
    component = f"{lit(_K_COMPONENT[1:])} {names} {lit(_K_ID)} {ident} {lit('}')}"
    rules.append(f"step ::= {lit('{')} {said}{lit(chr(34))} {component}")
    steps_tail = f"({lit(', ')} step){more} {lit(_STEPS_END)}"
    root = lit(head[len(written):])
    if opening == "ask":
        body = f"qchar{{1,{QUESTION_MAX_CHARS}}} {lit(_ASK_END)}"
    elif opening == "bare":  # the opening ends inside the first step, after its '{"'
        first = f"({lit(_K_SAID[1:])} quote {lit(_Q_END + chr(34))})? " if starts else ""
        body = f"{first}{component} {steps_tail}"
    else:
        pairs = [lit(f"{w}{_K_ID}{i}") for i, ws in places.items() for w in ws]
        if not pairs or not starts:
            raise ValueError("a plan with parts needs localization phrases and words to quote")
        rules.append(f"place ::= {_alt(pairs)}")
        rules.append(f"part-body ::= {lit(_K_COMPONENT)} {names} {lit(_K_WHERE)} place "
                     f"{lit('}')}")
        rules.append(f"part ::= {lit('{')} {said}part-body")
        body = (f"quote {lit(_Q_END)} part-body ({lit(', ')} part){more} "
                f"{lit(_PARTS_END)} step {steps_tail}")
    return "\n".join([f"root ::= {root} {body}", *rules]) + "\n"


def allowed_openings(schema: dict[str, Any], places: Mapping[int, Sequence[str]], words: str
                     ) -> list[str]:
    """The openings the language admits for this request: ``ask`` always; ``bare`` when there
    are ids to plan; ``plan`` when the list also gives places and the words can be quoted."""
    out = ["ask"]
    if "ok" in schema["properties"]["status"]["enum"]:
        out.append("bare")
        if any(places.values()) and quote_rules(words)[1]:
            out.append("plan")
    return out
