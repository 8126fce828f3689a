"""A kind said once for several parts: "all three gears: the small one is top left, the big one
top middle", "the rectangular pins are both in the front row: small on the left, big in the
middle".

A *topic* is a kind phrase without a size (``[shape] noun``) said of several parts: in the plural
("gears first, big then medium"), after a quantifier ("two", "three", "both", "all") or followed
by "are" or ":". Until another kind is named
in full, a bare size word ("small", "the big one") stands for that size of the topic's kind, so
the tokens are completed before the clauses are parsed: ``small`` → ``small rectangular pin``,
``the big one`` → ``the big gear``. A size inside a sort ("big to small", "from small to big") is
an order, not a part, and is left as it is.
"""

from __future__ import annotations

from covillm.grounding.language import Mention
from covillm.grounding.mentions import NOUNS, SHAPES, SIZES
from covillm.grounding.vocabulary import LINKERS, ORDINALS, VERBS, PluralNoun

QUANTIFIERS = frozenset({"two", "three", "four", "five", "six", "both", "all"})
"""Words that make a kind phrase speak of several parts."""

_SORT_WORDS = frozenset({"to", "from", "->", "towards"})


def _topic_at(tokens: list[str], i: int) -> list[str] | None:
    """The kind phrase ending at noun ``tokens[i]`` when it speaks of several parts."""
    j = i - 1 if i > 0 and tokens[i - 1] in SHAPES else i
    if j > 0 and tokens[j - 1] in SIZES:
        return None
    plural = any(t in QUANTIFIERS for t in tokens[max(0, j - 3):j]) or (
        i + 1 < len(tokens) and tokens[i + 1] in ("are", ":")) or isinstance(tokens[i], PluralNoun)
    return tokens[j:i + 1] if plural else None


def sizes_of_a_kind(tokens: list[str]) -> list[str]:
    """ "big, medium and small circular pins" → "big circular pin , medium circular pin and small
    circular pin": bare sizes listed before a sized kind in the plural take its kind."""
    out = list(tokens)
    for i in range(len(tokens) - 1, 0, -1):
        if not isinstance(tokens[i], PluralNoun):
            continue
        j = i - 1 if tokens[i - 1] in SHAPES else i
        if j < 1 or tokens[j - 1] not in SIZES:
            continue
        kind = [*tokens[j:i], str(tokens[i])]
        k = j - 2  # the separator before the sized kind
        if k >= 1 and tokens[k] in (",", "and") and tokens[k - 1] in SIZES:
            out[i] = str(tokens[i])  # each item is one part now
        while k >= 1 and tokens[k] in (",", "and") and tokens[k - 1] in SIZES:
            out[k:k] = kind  # after the bare size at k - 1 (right to left: indexes hold)
            k -= 2
    return out


def complete_kinds(tokens: list[str]) -> list[str]:
    """``tokens`` with every bare size word completed by the topic's kind (module docstring)."""
    tokens = sizes_of_a_kind(tokens)
    out: list[str] = []
    topic: list[str] | None = None
    n = len(tokens)
    for i, t in enumerate(tokens):
        if t in NOUNS:
            said = _topic_at(tokens, i)
            if said is not None:
                topic = said
            elif topic is not None and i > 0 and tokens[i - 1] in SIZES | SHAPES and (
                    t != topic[-1] or (tokens[i - 1] in SHAPES and tokens[i - 1] not in topic)):
                topic = None  # another kind named in full ends the topic
        nxt = tokens[i + 1] if i + 1 < n else ""
        prev = tokens[i - 1] if i > 0 else ""
        if (topic is not None and t in SIZES and nxt not in SHAPES | NOUNS
                and nxt not in _SORT_WORDS and prev not in _SORT_WORDS):
            out.append(t)
            out.extend(topic)
            continue
        if (topic is None and t in SHAPES and prev in SIZES and nxt not in NOUNS
                and nxt not in ("one", "ones", "part", "piece")):
            out.extend((t, "pin"))  # "lg circ far R": only pins have a shape, so a size and a
            continue  # shape name a pin (a kind said before them, "pins: big circular on the
            # left", is their topic instead)
        if topic is not None and t in ("one", "ones") and prev in SIZES and out[-1] in NOUNS:
            continue  # "the big one": the topic's noun took its place
        out.append(t)
    return out


def names_a_group(tokens: list[str]) -> bool:
    """Whether the words speak of a group by its kind and count ("both rectangular pins", "the
    two gears"): a bare sort then orders that group, not every part in view."""
    return any(t in NOUNS and _topic_at(tokens, i) is not None
               and any(q in QUANTIFIERS for q in tokens[max(0, i - 4):i + 3])
               for i, t in enumerate(tokens))


def scoped_kind(tokens: list[str]) -> bool:
    """Whether a quantifier scopes a kind right after it ("all three gears", "both pins", "all
    of the round pins"): then it counts that kind, not every part named."""
    for i, t in enumerate(tokens):
        if t not in QUANTIFIERS:
            continue
        j = i + 1
        while j < len(tokens) and (tokens[j] in QUANTIFIERS or tokens[j] in ("the", "of")):
            j += 1
        if j < len(tokens) and tokens[j] in SHAPES:
            j += 1
        if j < len(tokens) and tokens[j] in NOUNS:
            return True
    return False


def plural_kinds(tokens: list[str]) -> list[Mention]:
    """The kinds a clause names in the plural with no size and no count ("assemble the gears",
    "then the round pins"): said so, a kind means at least two parts."""
    out: list[Mention] = []
    for i, t in enumerate(tokens):
        if not isinstance(t, PluralNoun):
            continue
        shape = tokens[i - 1] if i > 0 and tokens[i - 1] in SHAPES else None
        j = i - 1 if shape else i
        before = tokens[max(0, j - 3):j]
        if (j > 0 and tokens[j - 1] in SIZES) or any(
                b in QUANTIFIERS - {"all"} or b.isdigit() or b in _COUNTS for b in before):
            continue  # "the small pins" names sizes; "the two gears" counts itself
        out.append(Mention(shape=shape, noun=str(t)))
    return out


_COUNTS = frozenset({"other", "remaining", "rest"})


_ENDS = frozenset({".", ",", ";", "!", "?", "\n", "and", "then"})


def distribute_pairs(tokens: list[str]) -> list[str]:
    """ "The third and fourth from the left are A and B" → "the third from the left is A , the
    fourth from the left is B": two ranks that share their side, said with two names in turn
    (a rank and a name each, the shared words said once)."""
    out: list[str] = []
    i, n = 0, len(tokens)
    while i < n:
        t = tokens[i]
        j = i + 2 if i + 1 < n and tokens[i + 1] == "and" else -1
        if j > 0 and j < n and tokens[j] == "the":
            j += 1
        if t in ORDINALS and j > 0 and j < n and tokens[j] in ORDINALS:
            k = j + 1
            while k < n and tokens[k] not in LINKERS and tokens[k] not in _ENDS:
                k += 1  # the shared words: "from the left", "part in the top row"
            shared = tokens[j + 1:k]
            names = _two_names(tokens, k + 1) if k < n and tokens[k] in ("are", ":") else None
            if shared and names is not None:
                (a, b), end = names
                out += [t, *shared, "is", *a, ",", "the", tokens[j], *shared, "is", *b]
                i = end
                continue
        out.append(t)
        i += 1
    return out


def _two_names(tokens: list[str], i: int) -> tuple[tuple[list[str], list[str]], int] | None:
    """Two part names joined by "and" from ``tokens[i]``, and where they end."""
    a_end = i
    while a_end < len(tokens) and tokens[a_end] not in _ENDS:
        a_end += 1
    if a_end >= len(tokens) or tokens[a_end] != "and":
        return None
    b_end = a_end + 1
    while b_end < len(tokens) and tokens[b_end] not in _ENDS:
        b_end += 1
    a, b = tokens[i:a_end], tokens[a_end + 1:b_end]
    if not (set(a) & NOUNS and set(b) & NOUNS):
        return None
    return (a, b), b_end


def postnominal(tokens: list[str]) -> list[str]:
    """ "the gear medium is second", "the pin square medium": a size or shape said after the
    noun (as in French or Spanish) moves before it, when the noun had none before it and no other
    part's name follows (``the medium gear is second``, ``the medium square pin``)."""
    out: list[str] = []
    i = 0
    while i < len(tokens):
        t = tokens[i]
        j = i + 1
        while j < len(tokens) and j - i <= 2 and tokens[j] in SIZES | SHAPES:
            j += 1
        after = tokens[j] if j < len(tokens) else ""
        if (t in NOUNS and j > i + 1 and (not out or out[-1] not in SIZES | SHAPES)
                and after not in NOUNS | SIZES | {"one", "ones"}):
            mods = tokens[i + 1:j]
            out.extend([*(m for m in mods if m in SIZES), *(m for m in mods if m in SHAPES), t])
            i = j
            continue
        out.append(t)
        i += 1
    return out


def it_in_order(tokens: list[str]) -> list[str]:
    """ "The pin at the back is a medium rectangular pin. Do it after the medium gear": "it" as the
    object of a step placed before or after another part is the part named in full just before
    it (the last ``size [shape] noun`` of the message); with none, the words stay as they are."""
    out = list(tokens)
    for i in range(len(out) - 2, 0, -1):
        if placed_it(out, i):
            name = _last_name(out, i)
            if name is not None:
                out[i:i + 1] = ["the", *name]
    return out


_PARTICLES = frozenset({"in", "on", "right", "just", "directly", "straight", "immediately"})


def placed_it(tokens: list[str], i: int) -> bool:
    """Whether ``tokens[i]`` is an "it" that a verb places before or after another part ("do it
    after the medium gear", "put it in right after ..."; particles may stand between)."""
    if tokens[i] != "it" or i == 0 or tokens[i - 1] not in VERBS:
        return False
    j = i + 1
    while j < len(tokens) and tokens[j] in _PARTICLES:
        j += 1
    return j < len(tokens) and tokens[j] in ("after", "before")


def _last_name(tokens: list[str], end: int) -> list[str] | None:
    for j in range(end - 1, -1, -1):
        if tokens[j] in NOUNS and not isinstance(tokens[j], PluralNoun):
            k = j - 1 if j > 0 and tokens[j - 1] in SHAPES else j
            if k > 0 and tokens[k - 1] in SIZES:
                return tokens[k - 1:j + 1]
            return None
    return None
