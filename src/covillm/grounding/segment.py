"""Cutting one message's tokens into clauses, and numbered lists into ``listN`` markers.

A clause ends at ``. ; ! ? , / |``, a line break, "and", "then", "finally" or "except" (outside
brackets);
"between A and B" keeps its "and" as ``&``. A numbered item ("1.", "2)", "step 3:") opens a
clause of its own; a heading that names one side ("On the left:") becomes that side's line.
"""

from __future__ import annotations

from covillm.grounding.language import Side
from covillm.grounding.mentions import NAME_WORDS
from covillm.grounding.vocabulary import LINKERS, ORDINALS, VERBS, PluralNoun

SEP = {".", ";", "!", "?", "\n", ",", "/", "|", "and", "then", "finally", "&", "except"}
SENTENCE = {".", ";", "!", "?", "\n"}
_NOUN = {"gear", "pin"}


def split(tokens: list[str]) -> list[tuple[list[str], str]]:
    """Clauses with the separator that opened them ("." for the first one)."""
    out: list[tuple[list[str], str]] = []
    cur: list[str] = []
    opener = "."
    in_between = False
    depth = 0
    sentence = 0  # where the sentence being read begins in ``out``
    for i, t in enumerate(tokens):
        if cur and depth <= 0 and _run_on(cur, tokens, i):
            out.append((cur, opener))  # speech without punctuation: a clause starts here
            cur, opener = [], "," if tokens[i] not in _ASSEMBLE | {"so"} else "."
        depth += {"(": 1, ")": -1}.get(t, 0)
        if t == "between":
            in_between = True
        if t == "and" and in_between:
            cur.append("&")
            in_between = False
            continue
        if t.startswith("list") and t[4:].isdigit():
            if cur:
                out.append((cur, opener))
            cur = [t]
            opener = "\n"  # a numbered item starts a sentence of its own
            continue
        if t == ":" and depth <= 0 and ((set(cur) & VERBS and set(cur) & {"row", "column"})
                                        or cur[:1] == ["except"]):
            # "just do the bottom row: the medium gear is the left one, ...", "everything
            # except the big gear: the small gear is ...": the instruction, then its parts
            out.append((cur, opener))
            cur, opener = [], ","
            continue
        side = _side_heading(cur, tokens[i + 1:]) if t == ":" and depth <= 0 else None
        if side is None and t == ":" and depth <= 0 and sentence < len(out) and all(
                o == "," for _, o in out[sentence + 1:]):
            # "Front area, three parts: ...": a heading said over clauses of its own
            whole = [w for c, _ in out[sentence:] for w in c] + cur
            side = _side_heading(whole, tokens[i + 1:])
            if side is not None:
                cur, opener = whole, out[sentence][1]
                del out[sentence:]
        if side is not None:
            # "On the left there are three parts stacked: A at the top, ...", "The gears are on
            # the left: ...": the line on that side, for the rest of the sentence
            if set(cur) & _GROUP:
                out.append((cur, opener))  # "the pair at the top are both round pins:": a group
            else:
                out.append((["the", side, "column" if side in ("left", "right") else "row"],
                            opener))
            cur, opener = [], ","
            continue
        if t == "," and cur and cur[-1] in ("one", "part") and tokens[i + 1:i + 2] == ["is"]:
            continue  # "the bottom one, is the small pin": the comma of a pause, one clause
        if (t == "then" and cur and cur[-1] in _NOUN and i + 1 < len(tokens)
                and tokens[i + 1] == ","):
            cur.append(t)  # "medium gear next, third from left": the item's own step word
            continue
        if t in SEP and depth <= 0:
            if cur:
                out.append((cur, opener))
            cur = []
            opener = t
            if t in SENTENCE:
                in_between = False
                sentence = len(out)
            if t in ("then", "finally", "except"):
                cur.append(t)  # "except the gear": the clause says what is left out
            continue
        cur.append(t)
    if cur:
        out.append((cur, opener))
    return out


_HEADING_SIDES = frozenset({"left", "right", "top", "bottom"})
_NOT_HEADING = frozenset({"row", "column", "from", "to", "middle", "everything", "all", "small",
                          "medium", "big", "biggest", "smallest", "rightof", "leftof", "above",
                          "below", "near", "between", "opposite", "last", "alone", "except"})


def _side_heading(cur: list[str], after: list[str]) -> str | None:
    """The side a heading before ":" names alone ("on the left there are three parts", "the gears
    are at the back"), or ``None``. The heading has exactly one side, no verb, ordinal, size,
    relation, line or part named in the singular (a kind said in the plural is its topic, and
    then the items name their parts with a noun of their own), and the first item ``after`` it
    places its part of its own ("Left: the big pin." and "The lowest part: the medium gear, ..."
    are a place and its part)."""
    sides = [t for t in cur if t in _HEADING_SIDES]
    if len(sides) != 1 or set(cur) & (VERBS | _NOT_HEADING) or any(t in ORDINALS for t in cur):
        return None
    kinds = [t for t in cur if t in _NOUN]
    if any(not isinstance(t, PluralNoun) for t in kinds):
        return None
    end = next((j for j, t in enumerate(after) if t in SEP), len(after))
    if not set(after[:end]) & _PLACED:
        return None
    if kinds and not set(after[:end]) & (_NOUN | {"one", "part"}):
        return None  # "the two at the top are pins: big circular on the left": the kind ends it
    return sides[0]


_GROUP = frozenset({"two", "three", "four", "both", "pair"})
_PLACED = _HEADING_SIDES | {"middle", "rightof", "leftof", "above", "below", "near", "between"}


_ITEM_ENDS = frozenset({"only", "please", "pls", "thanks", "first", "last", "next", "after",
                        "before"})
"""Words that close a named and placed item rather than open a description after its place
("med circ pin bottom R only")."""
_ASSEMBLE = frozenset({"assemble", "install", "insert", "put", "mount", "do", "start", "begin"})
_PLACES = frozenset({"left", "right", "top", "bottom", "middle"})


def _run_on(cur: list[str], tokens: list[str], i: int) -> bool:
    """Whether a new clause starts at ``tokens[i]`` though nothing marks it, in a clause that
    already named a part: right after a part noun, at an assembly verb or a place that opens a
    description; after a linker too ("left one is a medium rectangular pin middle one is the big
    gear ... assemble left to right"), at a place that opens "<place> one is"."""
    if not set(cur) & _NOUN:
        return False
    at = [*tokens[i:i + 4], "", "", ""]
    if (at[0] in _PLACES and at[1] == "one" and at[2] in NAME_WORDS and i > 0
            and tokens[i - 1] not in ("the", "this", "that")):
        return True  # "the two pins at the back | left one medium circular pin | right one ..."
    if at[0] == "the" and at[1] in _PLACES and at[2] in ("one", "part") and at[3] in LINKERS:
        return True  # "the two gears in the middle | the left one is the medium gear ..."
    if at[0] in ("just", "only") and at[1] in ("that", "this", "it", "those", "these"):
        return True  # "... the medium circular pin just that one nothing else"
    if at[0] == "so" and at[1] not in ("that", "far", "much", "many"):
        return True  # "all the gears smallest to biggest so small gear front right ..."
    if cur[-1] in ("first", "last") and at[0] in NAME_WORDS - _NOUN:
        return True  # "gears all three biggest first | big gear top left then ..."
    if cur[-1] in _NOUN:
        # right after a part's name: an assembly verb ("... medium square pin do them right to
        # left") or a place that opens a description ("... big gear top right is the medium
        # gear", "... pin third from the left is the big gear", "... gear middle one ...")
        if at[0] in _ASSEMBLE or at[0] in ("small", "medium", "big"):
            return True  # "... is the medium gear | medium gear goes first"
        if at[0] in _PLACES and at[1] in _PLACE_GOES_ON:
            j = i
            while j < len(tokens) and tokens[j] in _PLACE_GOES_ON | _PLACES and tokens[j] != "is":
                j += 1
            # "..., small circular pin top left, ...": the place ends the item, it is the name's;
            # so it does before the next name when this item gave its name first ("small gear
            # front right medium gear back left"): the clause ends after the place
            if j < len(tokens) and tokens[j] in NAME_WORDS and not _place_first(cur):
                return False
            return j < len(tokens) and tokens[j] not in SEP | _ITEM_ENDS
        if at[0] in ORDINALS and at[0] != "first" and at[1] in ("from", "one", "part"):
            return True
    if at[0] in NAME_WORDS and cur[-1] in _PLACES | {"corner"} and not _place_first(cur):
        k = len(cur)
        while k > 0 and cur[k - 1] in _PLACES | {"corner"}:
            k -= 1
        if k > 0 and cur[k - 1] in _NOUN:
            return True  # "... small gear front right | medium gear back left"
    if not set(cur) & LINKERS:
        return False
    if at[0] in _PLACES and at[1] in ("one", "part") and at[2] in LINKERS:
        return True
    return at[0] in _ASSEMBLE and cur[-1] in _NOUN | {"one"}


def _place_first(cur: list[str]) -> bool:
    """Whether the clause said a place before its first part name ("top left small gear")."""
    first = next((k for k, t in enumerate(cur) if t in NAME_WORDS), len(cur))
    return any(t in _PLACES for t in cur[:first])


_PLACE_GOES_ON = frozenset({"one", "part", "is", "left", "right", "top", "bottom", "middle",
                            "row", "column", "corner"})


def list_markers(tokens: list[str]) -> list[str]:
    """``1.`` / ``1)`` / ``step 1:`` at a line start or after a listed part become ``listN``."""
    out: list[str] = []
    i = 0
    expect = -1  # the next list number once a list has started
    while i < len(tokens):
        t = tokens[i]
        start = not out or out[-1] in (".", "\n", ";", ",", ":")
        if t == "step" and i + 1 < len(tokens) and tokens[i + 1].isdigit():
            out.append(f"list{tokens[i + 1]}")
            i += 3 if i + 2 < len(tokens) and tokens[i + 2] in (":", ".", ")", ",") else 2
            continue
        nxt = tokens[i + 1] if i + 1 < len(tokens) else ""
        after = tokens[i + 2] if i + 2 < len(tokens) else ""
        line_start = not out or out[-1] in ("\n", ":", ".")
        if (t.isdigit() and nxt in (".", ")") and after and not after.isdigit()
                and after not in LINKERS
                and ((int(t) == 1 and (line_start or nxt == ")")) or int(t) == expect)
                and (start or out[-1] in _NOUN or out[-1] == "\n")):
            out.append(f"list{t}")
            expect = int(t) + 1
            i += 2
            continue
        out.append(t)
        i += 1
    return out


_COUNTING = {"counting", "count", "counted", "numbering", "numbered", "going", "starting",
             "beginning"}
_SIDES = {"left", "right", "top", "bottom"}
_ALONG = {"down", "up", "along", "across", "over", "all", "the", "part", "parts", "them", "of",
          "everything"}
"""Words between a counting word and its "from" that name no line: "counting all the parts
from the left" counts every part, as "counting from the left" does."""
_FILLERS = {"one", "part", "piece"}
_NOT_BARE = {"from", "row", "column", "to", "in", "on", "at", "biggest", "smallest", "near",
             *_SIDES, "middle"}


def counting_scope(tokens: list[str]) -> list[str]:
    """ "Counting from the left: the first is A, the second B, the last one C" → each bare
    ordinal gets "from the left" (in a sentence with a verb only after "the": "assemble the
    last one first" keeps its ordering "first"). The scope runs to the end of the message."""
    out: list[str] = []
    side: str | None = None
    i = 0
    while i < len(tokens):
        t = tokens[i]
        if t == "from" and _fronted_side(tokens, i):
            t, i = "counting", i - 1  # "from the right, the second one is ...": counting
        if t in _COUNTING:  # "counting down from the top", "counting all parts from the left"
            k = i + 1
            while k < len(tokens) and tokens[k] in _ALONG:
                k += 1
            if k > i + 1 and tokens[k:k + 1] == ["from"]:
                tokens = [*tokens[:i + 1], *tokens[k:]]
        nxt = tokens[i + 1: i + 4]
        if t in _COUNTING and (nxt[:1] == ["from"] or (nxt[:1] == ["at"] and t in (
                "starting", "beginning"))):
            skip = (nxt[1:2] == ["the"]) + (tokens[i + 2 + (nxt[1:2] == ["the"]):][:1]
                                             in (["one"], ["part"]))
            rest = tokens[i + 2 + skip:i + 4 + skip]  # "counting from the one nearest me: ..."
            at = i + 2 + skip + 1
            at += at < len(tokens) and tokens[at] in ("end", "side")  # "at the near end: ..."
            listing = (at + 1 < len(tokens) and tokens[at] == ":"
                       and tokens[at + 1] not in ORDINALS and tokens[at + 1] != "the")
            if rest and rest[0] in _SIDES and (listing or t not in ("starting", "beginning")):
                # ("counterclockwise starting from the top" is where a turn starts, not a count)
                side, i = rest[0], at
                if listing:
                    # "Counting from the left: A, B, C": a listing from that side
                    out += ["from", side, "to", Side(side).opposite.value, ":"]
                    side = None
                    i += 1
                    continue
                if tokens[i:i + 1] in (["to"], ["towards"]):  # "from left to right, the third"
                    far = i + 1 + (tokens[i + 1:i + 2] == ["the"])
                    if tokens[far:far + 1] == [Side(side).opposite.value]:
                        i = far + 1
                if i < len(tokens) and tokens[i] in (":", ","):
                    i += 1
                continue
        out.append(t)
        i += 1
        if side is None or not (t in ORDINALS or t == "last"):
            continue
        if t in ("first", "last") and len(out) >= 2 and out[-2] in ("gear", "pin"):
            continue  # "the rectangular pin first": the step, not a rank in the line
        j = i
        while j < len(tokens) and tokens[j] in _FILLERS:
            j += 1
        if j < len(tokens) and tokens[j] in _NOT_BARE:
            continue
        if _in_verb_sentence(tokens, i - 1) and (len(out) < 2 or out[-2] != "the"):
            continue
        out.extend(tokens[i:j])
        out.extend(["from", "the", side])
        i = j
    return out


def _fronted_side(tokens: list[str], i: int) -> bool:
    """Whether ``tokens[i]`` ("from") opens a clause with a side and a pause before an ordinal:
    "from the right, the second one", "and from the left: the third"."""
    if i > 0 and tokens[i - 1] not in (",", ".", ";", ":", "and", "then", "\n"):
        return False
    k = i + 1 + (tokens[i + 1:i + 2] == ["the"])
    if k >= len(tokens) or tokens[k] not in _SIDES:
        return False
    after = tokens[k + 1:k + 4]
    if after[:1] in ([","], [":"]):
        after = after[1:]
    return bool(after) and (after[0] in ORDINALS or after[0] == "last" or (
        after[0] == "the" and len(after) > 1 and (after[1] in ORDINALS or after[1] == "last")))


def _in_verb_sentence(tokens: list[str], i: int) -> bool:
    a = i
    while a > 0 and tokens[a - 1] not in SENTENCE:
        a -= 1
    b = i
    while b < len(tokens) and tokens[b] not in SENTENCE:
        b += 1
    return any(t in VERBS for t in tokens[a:b])

