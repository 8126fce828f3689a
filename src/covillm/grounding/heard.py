"""What a speech recognizer writes for the operator's words, read back as the words meant.

A transcript of spoken instructions has no typos but *homophones*: the recognizer writes a real
word that sounds like the one said ("write" for "right", "for" for "four", "to" for "two",
"pen" for "pin"). Spelling repair cannot see them (they are spelt right), so they are read here,
on the raw words, before any other step:

- a word that means nothing in a work cell is always the word that sounds like it
  (:data:`ALWAYS`: nobody asks the robot to *write*, and there are no pens on the board);
- a word that is also a real preposition is a number only where a number fits and the
  preposition does not: after "number"; after "the", "part", "all" unless an object follows
  ("the part to the left"); before a plural part noun; at the end of an order ("do three first
  then to");
- "two" before "me" or between two sides ("closest two me", "from left two right") is "to";
- apostrophes a transcript leaves out ("thats", "theres", "theyre") are read as the two words,
  and "their" before "both", "all", "on" ... is "they're".
"""

from __future__ import annotations

ALWAYS: dict[str, str] = {"write": "right", "rite": "right", "wright": "right",
                          "pen": "pin", "pens": "pins"}
"""Words with no meaning in the cell, and the word that sounds like them."""

NUMBERS_HEARD: dict[str, str] = {"to": "two", "too": "two", "for": "four", "fore": "four"}
"""Prepositions a recognizer writes for a number that sounds the same."""

CONTRACTIONS: dict[str, tuple[str, ...]] = {
    "thats": ("that", "is"), "theres": ("there", "is"), "theyre": ("they", "are"),
    "whats": ("what", "is"), "heres": ("here", "is"), "lets": ("let", "us"),
}
"""Contractions written without their apostrophe."""

_BEFORE_NUMBER = frozenset({"the", "number", "part", "all", "these", "those", "id", "nr"})
_PLURALS = frozenset({"pins", "pens", "gears", "parts", "pegs", "ones", "of"})
_ORDER_END = frozenset({"then", "and", "first", "last", "next"})
_SIDES = frozenset({"left", "right", "write", "top", "bottom", "front", "back"})
_ENDS = frozenset({".", ",", ";", "!", "?"})
_STATE = frozenset({"both", "all", "on", "in", "at", "next", "over"})
"""Words after which "their" / "there" is "they're" ("their both on the table")."""
_PREPOSITION_FOLLOWS = frozenset({"the", "a", "an", "its", "it", "me", "us", "them", "that",
                                  "this", "each", "both", *_SIDES})
"""Words after which "to" / "for" stays a preposition ("the part to the left")."""


def heard(words: list[str]) -> list[str]:
    """``words`` (lower case, split) with the homophones of the module docstring read back."""
    out: list[str] = []
    for i, w in enumerate(words):
        prev = out[-1] if out else ""
        nxt = words[i + 1] if i + 1 < len(words) else "."
        if w in CONTRACTIONS:
            out.extend(CONTRACTIONS[w])
        elif w in ALWAYS:
            out.append(ALWAYS[w])
        elif w in NUMBERS_HEARD and (
                prev == "number" or nxt in _PLURALS
                or (prev in _BEFORE_NUMBER and nxt not in _PREPOSITION_FOLLOWS)
                or (prev in _ORDER_END and nxt in _ENDS and w != "too")):  # "last too": also
            out.append(NUMBERS_HEARD[w])
        elif w == "two" and (nxt in ("me", "us") or (prev in _SIDES and nxt in _SIDES)):
            out.append("to")
        elif w in ("their", "there") and nxt in _STATE:
            out.extend(["they", "are"])  # "the gears their both on the table"
        else:
            out.append(w)
    return out
