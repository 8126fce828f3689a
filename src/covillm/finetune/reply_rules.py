"""The rules the tuned model's decoding keeps: only those every correct reply obeys.

A reply is the exact serialization :func:`covillm.planning.prompt.reply_text` writes, with the
schema's enums (catalog names, the ``n`` detected ids)::

    ok:      {("parts": [P(, P)*], )?"status": "ok", "steps": [S(, S){0,n-1}], "question": ""}
    P:       {("said": "<quote>", )?"component": "<name>", "where": "<phrase of line i>",
              "detection_id": <i>}
    S:       {("said": "<quote>", )?"component": "<name>", "detection_id": <id>}
    clarify: {"status": "clarify", "steps": [], "question": "<1-300 characters, no quotes>"}

The rules, each one the validator (:mod:`covillm.planning.validate`) also enforces, so decoding
never removes a reply the guard would pass:

1. **schema** (:func:`reply_pattern`): the skeleton above, catalog names, detected ids, at most
   ``n`` steps;
2. **places are the id's facts** (:func:`reply_pattern`): a part's ``where`` is one of the
   phrases line ``i`` of the localization list gives (or ``"id i"``), and its id is that ``i``;
3. **nothing twice, steps are the parts** (:func:`rest_pattern`, :func:`closes_fit`): no
   component or detection is taken by two parts or two steps, and once parts are written each
   step is one of them with the part's id;
4. **quotes are the operator's words** (:func:`quote_fits`): every ``said`` is a verbatim piece
   of the words, starting and ending at word boundaries (typos included, never corrected), and
   no two parts quote the same piece;
5. **a quote's component is one it names** (:func:`names_fit`): with ``N(q)`` the parts the
   names in quote ``q`` denote (:func:`covillm.grounding.naming.named`), the component is in
   ``∪ N(q)``, or any when ``q`` names none ("the piece on the left").

Nothing here assumes how the operator phrases a request: a quote may run across commas and
"then", the parts may be described in any order, a step may quote any piece of the words (or
none), and which place phrase a part's words mean is the model's choice (the validator still
checks it). :func:`given_up` and :func:`led_nowhere` are the decoder's bookkeeping for quotes
after which no rule can be met.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

from covillm.catalog import Catalog
from covillm.grounding.naming import named

PARTS_OPEN = '{"parts": ['
STEPS_OPEN = '"status": "ok", "steps": ['
QUOTE_MAX_CHARS = 160  # a bound on one quote's length (ends a looping model), not a phrasing rule
_QUOTE = r'(?:"said": "[^"\\\n]{1,' + str(QUOTE_MAX_CHARS) + r'}", )?'
_SAID_OPEN = '"said": "'
_ENTRY_OPEN = "{" + _SAID_OPEN  # an entry that quotes
_COMPONENT = ', "component": "'
_SAID_DONE = re.compile(r'"said": "([^"]*)"')
_DONE_PART = re.compile(r'\{(?:"said": "[^"]*", )?"component": "([^"]*)", "where": "([^"]*)", '
                        r'"detection_id": (\d+)\}')
_DONE_STEP = re.compile(r'\{(?:"said": "[^"]*", )?"component": "([^"]*)", "detection_id": (\d+)\}')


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
    """The regular expression of every reply :func:`reply_text` can write under ``schema``
    (rules 1 and 2).

    With ``places`` (per id, the phrases of its localization line,
    :func:`covillm.planning.prompt.places_in`) an ok reply may open with its ``parts``; a part's
    ``where`` is one of those phrases and its ``detection_id`` the id whose line has it, so the
    model's choice is the phrase and the id follows from the list.
    """
    step = schema["properties"]["steps"]["items"]["properties"]
    names = [re.escape(n) for n in step["component"]["enum"]]
    ids = "|".join(str(i) for i in step["detection_id"].get("enum", [])) or r"\d+"
    item = (r'\{' + _QUOTE + r'"component": "' + _alt(names) + r'", "detection_id": (?:' + ids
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


def parts_written(head: str) -> dict[int, str]:
    """The parts written in ``head``: detection id → component, in the order written."""
    return {int(m.group(3)): m.group(1) for m in _DONE_PART.finditer(head)}


def rest_pattern(text: str, names: Sequence[str], places: Mapping[int, Sequence[str]]
                 ) -> str | None:
    """The language of the rest of a reply that opens with ``parts``, given ``text`` so far
    (rule 3).

    A part takes a component and a detection no earlier part took; once the parts are written,
    each step is one of them (its id the part's) and no component is planned twice. The next
    entry is drawn from what is left; the pattern is rebuilt each time an entry closes. ``None``
    for a reply that does not open with parts (the fixed language applies).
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
        any_step = r'\{' + _QUOTE + r'"component": "' + _alt([re.escape(n) for n in names]) + \
            r'", "detection_id": \d+\}'
        steps = re.escape(STEPS_OPEN) + _series(any_step) + close
        part = _part(free_names, free) if free and free_names else None
        end = done[-1].end() if done else len(PARTS_OPEN)
        if not done and part is None:
            return None
        more = "" if part is None else (r"(?:, " + part + r")*" if done else _series(part))
        return re.escape(text[:end]) + more + r"\], " + steps
    bound = [(c, i) for i, c in parts_written(head).items()]
    done_steps = list(_DONE_STEP.finditer(text, len(head) + len(sep)))
    used = {m.group(1) for m in done_steps}
    free_pairs = [re.escape(c) + '", "detection_id": ' + str(i) for c, i in bound
                  if c not in used]
    item = (r'\{' + _QUOTE + r'"component": "' + _alt(free_pairs) + r"\}") if free_pairs else None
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


def _last_said(text: str, opener: str = _SAID_OPEN) -> tuple[int, str, int | None] | None:
    """The ``said`` written last in ``text``: where its value begins, the value (so far), and
    where its closing quote ends (``None`` while it is being written); ``None``: no quote."""
    at = text.rfind(opener)
    if at < 0:
        return None
    begin = at + len(opener)
    close = text.find('"', begin)
    return (begin, text[begin:], None) if close < 0 else (begin, text[begin:close], close + 1)


def words_at(words: str, value: str, closed: bool) -> list[int]:
    """Where ``value`` begins a word of ``words`` (and, when ``closed``, ends one)."""
    out, at = [], words.find(value)
    while at >= 0:
        end = at + len(value)
        if (at == 0 or not words[at - 1].isalnum()) and (
                not closed or end == len(words) or not words[end].isalnum()):
            out.append(at)
        at = words.find(value, at + 1)
    return out


def quote_fits(text: str, words: str) -> bool:
    """Rule 4: the ``said`` written last (finished or being written) is a verbatim piece of
    ``words`` that begins at a word boundary (and, once closed, ends at one); a part's finished
    quote is not one an earlier part already quoted."""
    last = _last_said(text)
    if last is None:
        return True
    begin, value, end = last
    if not words_at(words, value, closed=end is not None):
        return False
    head = text[: begin - len(_SAID_OPEN)]
    if end is None or STEPS_OPEN in head:
        return True
    return value not in _SAID_DONE.findall(head)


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


def _admits(head: str, names: Sequence[frozenset[str]], value: str, pattern: Any) -> bool:
    """Whether some component the ``names`` denote begins with ``value`` and may follow
    ``head`` (the entry up to its component's opening quote) in the language."""
    return any(c.startswith(value) and pattern.fullmatch(head + c + '"', partial=True)
               for c in sorted(set().union(*names)))


def names_fit(text: str, pattern: Any, catalog: Catalog) -> bool:
    """Rule 5: the entry being written, once its ``said`` is closed, can still take a
    component its quote names.

    With ``N`` the parts the quote's names denote (:func:`covillm.grounding.naming.named`; no
    rule when it names none), the component must be one of ``∪ N``, begin with what is written of
    it, and be one the language admits there (``pattern``: not taken yet). A quote after which no
    such component is left cannot close (the decoder then gives it up, :func:`given_up`).
    """
    last = _last_said(text, _ENTRY_OPEN)
    if last is None:
        return True
    _, said, end = last
    if end is None:
        return True
    names = named(said, catalog)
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


def led_nowhere(text: str, dead: Mapping[str, set[str]]) -> bool:
    """Whether the last ``said`` of ``text`` begins with a quote that was a dead end at the same
    point of the reply before (``dead``: reply prefix → quotes the decoder gave up there)."""
    last = _last_said(text) if dead else None
    if last is None:
        return False
    begin, value, _ = last
    return any(value.startswith(d) for d in dead.get(text[:begin], ()))


def reply_fits(text: str, pattern: Any, words: str, names: Sequence[str],
               places: Mapping[int, Sequence[str]], catalog: Catalog,
               dead: Mapping[str, set[str]] | None = None) -> bool:
    """Whether ``text`` is a prefix of the language ``pattern`` (a compiled ``regex``) that keeps
    rules 3–5, and begins no quote that led nowhere at this point before (``dead``)."""
    return (bool(pattern.fullmatch(text, partial=True))
            and quote_fits(text, words)
            and closes_fit(text, names, places)
            and names_fit(text, pattern, catalog)
            and not led_nowhere(text, dead or {}))
