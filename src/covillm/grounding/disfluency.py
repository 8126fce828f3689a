"""Spoken disfluencies taken out of the tokens before the clauses are cut.

Speech repairs itself as it goes. The usual shape (Shriberg's *reparandum – interregnum –
repair*) is ``A , EDIT , B``: a phrase ``A``, editing words (``no``, ``sorry``, ``wait``, ``I
mean``) and the phrase ``B`` said instead of it. Read here, on canonical tokens:

- fillers (:data:`FILLERS`: "uh", "um", "yeah"; "I think", "is that right" before a pause),
  a tag question that asks the listener to agree (:data:`TAGS`: "..., then 4, right?") and
  radio procedure words said as a clause (:data:`PROWORDS`: "over.", "copy, ...") carry
  nothing;
- a repair: when ``A`` and ``B`` are *parallel* (``A`` is short, states nothing — no "is" —,
  and names no part word that ``B`` does not), ``A`` and the editing words go
  ("the left gear, no, sorry, the right gear" → "the right gear"); a correction that keeps a
  part's name and changes only its place ("the pin is top left, sorry, I mean bottom left") is
  not parallel and stays for the clause reader;
- a restart: ``A`` broken off after "that is" and ``B`` naming the same noun
  ("the gear that's, the left gear") keeps ``B``;
- a stutter: ``A`` ending in the words ``B`` starts with ("a medium, medium rectangular pin")
  becomes one phrase, and ``B`` said twice in a row once.
"""

from __future__ import annotations

from covillm.grounding.mentions import NAME_WORDS

FILLERS = frozenset({"uh", "um", "uhm", "umm", "hmm", "er", "erm", "ah", "eh", "mm", "yeah",
                     "yep", "okay", "ok", "oh"})
"""Words with no content in an instruction."""

FILLER_PHRASES: tuple[tuple[str, ...], ...] = (("i", "think"), ("i", "guess"), ("you", "know"),
                                               ("kind", "of"), ("sort", "of"),
                                               ("is", "that", "right"), ("let", "us", "see"),
                                               ("nothing", "else"), ("nothing", "other"),
                                               ("nothing", "more"),
                                               *((g, w) for g in ("hi", "hello", "hey", "morning")
                                                 for w in ("all", "everyone", "team", "guys")))
"""Hedges said before a pause ("a medium rectangular pin I think, ..."), the emphasis of an
"only" ("just that one, nothing else") and an e-mail's greeting ("Hi all," is not all parts)."""

EDITS = frozenset({"no", "sorry", "wait", "oops", "i", "mean", "rather", "not", "that", "one"})
"""Words of an interregnum; it must hold one of :data:`STRONG`."""

STRONG = frozenset({"no", "sorry", "wait", "oops", "mean", "rather"})

TAGS = frozenset({"right", "correct", "yes", "agreed", "understood", "clear"})
"""Words that, after a comma (or as a sentence of their own) and before "?", ask to be agreed
with: "so 2 then 4, right?" holds no side."""

_BREAKS = frozenset({",", ".", ";", "!", "?", ":", "\n", "and", "then", "/"})
_LINKERS = frozenset({"is", "are", "=", "->"})


def fluent(tokens: list[str]) -> list[str]:
    """``tokens`` with the fillers, repairs, restarts and stutters of the module docstring read."""
    t = _drop_fillers(tokens)
    while any(w == "," and _mended(t, i) for i, w in enumerate(t)):
        pass  # each mend shortens ``t``; read again from the start
    return t


def _mended(t: list[str], i: int) -> bool:
    """Mend ``t`` in place at the comma ``t[i]``, if a repair, restart or stutter meets there."""
    j = i + 1
    while j < len(t) and (t[j] in EDITS or t[j] == ","):
        j += 1
    edit = [x for x in t[i + 1:j] if x != ","]
    a0 = _start(t, i)
    reparandum, repair = t[a0:i], t[j:_end(t, j)]
    if not reparandum or not repair:
        return False
    restart = (not edit and reparandum[-2:] in (["that", "is"], ["which", "is"])
               and repair[0] == "the" and bool(set(reparandum) & set(repair) & {"gear", "pin"}))
    if restart or (set(edit) & STRONG and t[j - 1] == "," and _parallel(reparandum, repair)):
        del t[a0:j]
    elif not edit and reparandum == repair:
        del t[i:j + len(repair)]
    elif not edit and (k := _overlap(reparandum, repair)):
        del t[i - k:i + 1]
    else:
        return False
    return True


def _drop_fillers(tokens: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(tokens):
        if (tokens[i] in TAGS and tokens[i + 1:i + 2] == ["?"]
                and (not out or out[-1] in (",", ".", "?", "!", "\n"))):
            if out and out[-1] == ",":
                out.pop()  # "..., right?" → "...?"
            i += 1
            continue
        phrase = next((p for p in FILLER_PHRASES if tuple(tokens[i:i + len(p)]) == p
                       and (i + len(p) == len(tokens) or tokens[i + len(p)] in _BREAKS)), None)
        if phrase is not None:
            i += len(phrase)
        elif tokens[i] in FILLERS:
            i += 1
        else:
            out.append(tokens[i])
            i += 1
            continue
        if out and out[-1] == "," and i < len(tokens) and tokens[i] in (",", "."):
            out.pop()  # ", uh ," → ","
    return out


def _start(t: list[str], i: int) -> int:
    a = i
    while a > 0 and t[a - 1] not in _BREAKS:
        a -= 1
    return a


def _end(t: list[str], j: int) -> int:
    b = j
    while b < len(t) and t[b] not in _BREAKS:
        b += 1
    return b


def _parallel(a: list[str], b: list[str]) -> bool:
    return (len(a) <= 5 and not set(a) & _LINKERS and set(a) & NAME_WORDS <= set(b) & NAME_WORDS)


def _overlap(a: list[str], b: list[str]) -> int:
    """The longest ``k`` with ``a[-k:] == b[:k]``, of part-name words only."""
    for k in range(min(len(a), len(b), 3), 0, -1):
        if a[-k:] == b[:k] and set(b[:k]) <= NAME_WORDS:
            return k
    return 0


PROWORDS = frozenset({"over", "out", "roger", "copy", "copied", "wilco", "affirmative", "ack"})
"""Radio procedure words ("... far right. over."): a whole clause of them carries nothing."""


def without_prowords(words: list[str]) -> list[str]:
    """Raw ``words`` without the clauses made only of :data:`PROWORDS` ("over.", "over and out",
    "copy, the far one is ..."); read before "over" can become "above"."""
    out: list[str] = []
    i = 0
    while i < len(words):
        j = i
        while j < len(words) and (words[j] in PROWORDS or (words[j] == "and" and j > i)):
            j += 1
        if (j > i and (not out or out[-1] in _BREAKS) and words[j - 1] != "and"
                and (j == len(words) or words[j] in _BREAKS)):
            i = j + (j < len(words) and words[j] in (",", "."))
            continue
        out.append(words[i])
        i += 1
    return out
