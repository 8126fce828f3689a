""""Left" that means *remaining*: "whatever is left is the big gear", "the last part left is X".

"Left" is a side almost everywhere, but after a part noun at the end of its phrase ("the part
left", "the only one left is …") or after "what is" ("what's left"), it says what remains once
the other parts are named: the :class:`~covillm.grounding.language.Remaining` selector, whose
words are "the remaining part". A side keeps its own shapes: "the one left of the gear", "the
part on the left", "the left one", "top left".
"""

from __future__ import annotations

_NOUNS = frozenset({"part", "one", "piece", "thing", "item", "object"})
_QUALIFIERS = frozenset({"last", "only", "final", "single"})
_ENDS = frozenset({"is", "are", ",", ".", ";", "?", "!", ":", "\n", "over", "then", "and",
                   "should", "goes", "go", "must", "can", "will", "comes"})
_WHAT = frozenset({"what", "whatever", "whichever"})


def left_as_remaining(tokens: list[str]) -> list[str]:
    """``tokens`` with each "left" that means remaining read as "the remaining part"."""
    out: list[str] = []
    for i, t in enumerate(tokens):
        nxt = tokens[i + 1] if i + 1 < len(tokens) else "."
        if t != "left" or nxt not in _ENDS or not out:
            out.append(t)
            continue
        if out[-1] in _NOUNS:  # "the last part left" → "the remaining part"
            noun = out.pop()
            while out and out[-1] in _QUALIFIERS:
                out.pop()
            if not out or out[-1] not in ("the", "a"):
                out.append("the")
            out += ["remaining", noun]
        elif out[-1] in ("is", "remains") and len(out) >= 2 and out[-2] in _WHAT:
            del out[-2:]  # "whatever is left is X" → "the remaining part is X"
            out += ["the", "remaining", "part"]
        else:
            out.append(t)
    return out
