"""A lark grammar for the selector phrases of the operator's language, over canonical tokens.

The vocabulary (:mod:`.vocabulary`) turns words into canonical tokens ("largest" → ``biggest``,
"next to" → ``near``); each token maps to one terminal (:data:`TERMINALS`), and the LALR parser
reads the longest run of tokens at the cursor that forms a whole selector:

.. code-block:: text

    ordinal      ORD [filler] FROM [THE] SIDE             "second one from the left"
                 ORD [FILLER] (ON|AT) [THE] SIDE          "the second one on the left"
    from_end     LAST [filler] FROM [THE] SIDE            "the last one from the right"
                 LAST [FILLER] (ON|AT) [THE] SIDE         "the last one on the right" (= rightmost)
                 ORD TO LAST [filler] FROM [THE] SIDE     "second to last from the top"
                 NEAR LAST [filler] FROM [THE] SIDE       "next to last from the left"
                 LAST BUT FILLER FROM [THE] SIDE          "the last but one from the left"
                 PENULTIMATE [filler] FROM [THE] SIDE     "the penultimate one from the right"
    superlative  [ORD] SUPER [FILLER] [IN [THE] PICTURE]  "the second biggest", "largest one"
    remaining    [LAST] REMAINING [FILLER]                "the remaining one", "the other part"
    in_line      (ORD|LAST) [FILLER] (IN|OF) [THE] SIDE LINE
                                                          "the first one in the top row" (rows
                                                          count from the left, columns from the
                                                          top)

A part noun after a superlative or "remaining" is left to the mention parser ("the largest
pin" names a pin); after an ordinal it is a filler ("the second pin from the left").
The result is the phrase's selectors (one, or a line and a rank within it) and the number of
tokens read.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from functools import lru_cache
from typing import Any, Literal

from lark import Lark, Token, Transformer
from lark.exceptions import LarkError
from lark.lexer import Lexer

from covillm.grounding.language import (
    Ordinal,
    Remaining,
    RowMember,
    Selector,
    Side,
    Superlative,
)
from covillm.grounding.vocabulary import ORDINALS

_GRAMMAR = r"""
start: ordinal | from_end | superlative | remaining | in_line
ordinal: ORD filler? FROM THE? SIDE
       | ORD FILLER? (ON | AT) THE? SIDE
from_end: LAST filler? FROM THE? SIDE              -> last_from
        | LAST FILLER? (ON | AT) THE? SIDE         -> last_on
        | ORD TO LAST filler? FROM THE? SIDE       -> kth_last_from
        | NEAR LAST filler? FROM THE? SIDE         -> next_last_from
        | LAST BUT FILLER FROM THE? SIDE           -> next_last_from
        | PENULTIMATE filler? FROM THE? SIDE       -> next_last_from
superlative: ORD? SUPER FILLER? scope?
remaining: LAST? REMAINING FILLER?
in_line: (ORD | LAST) FILLER? (IN | OF) THE? (SIDE | MIDDLE) LINE
filler: FILLER | NOUN
scope: IN THE? PICTURE
%declare ORD LAST FROM THE SIDE SUPER FILLER NOUN REMAINING TO NEAR IN PICTURE ON AT MIDDLE LINE
%declare BUT PENULTIMATE OF
"""

TERMINALS: dict[str, str] = {
    **{w: "ORD" for w in ORDINALS}, "last": "LAST", "from": "FROM", "the": "THE",
    **{w: "SIDE" for w in ("left", "right", "top", "bottom")},
    "biggest": "SUPER", "smallest": "SUPER",
    **{w: "FILLER" for w in ("one", "part", "piece", "object", "item")},
    "gear": "NOUN", "pin": "NOUN",
    **{w: "REMAINING" for w in ("remaining", "other", "leftover")},
    "to": "TO", "near": "NEAR", "in": "IN", "of": "OF", "on": "ON", "at": "AT", "middle": "MIDDLE",
    "row": "LINE", "column": "LINE", "but": "BUT", "penultimate": "PENULTIMATE",
    **{w: "PICTURE" for w in ("picture", "image", "photo", "overlay", "frame", "scene",
                              "workspace", "view")},
}
"""Canonical token → terminal of the grammar (a token not listed ends the phrase)."""

TRIGGERS = frozenset(w for w, t in TERMINALS.items() if t in ("ORD", "LAST", "SUPER", "NEAR",
                                                               "REMAINING", "PENULTIMATE"))
"""Tokens a selector phrase can start with."""

_LONGEST = 8


class _Tokens(Lexer):
    """Feeds a list of canonical words as terminals (the words are already tokens)."""

    def __init__(self, lexer_conf: Any) -> None:
        pass

    def lex(self, data: Any) -> Iterator[Token]:  # type: ignore[override]
        for w in data:
            yield Token(TERMINALS[w], w)


class _ToSelector(Transformer[Token, Any]):
    def start(self, items: list[Any]) -> tuple[Selector, ...]:
        got = items[0]
        return got if isinstance(got, tuple) else (got,)

    def in_line(self, items: list[Token]) -> tuple[Selector, ...]:
        line = next(t for t in items if t.type == "LINE")
        where = next(str(t) for t in items if t.type in ("SIDE", "MIDDLE"))
        axis: Literal["row", "column"] = "row" if line == "row" else "column"
        first = Side.LEFT if axis == "row" else Side.TOP
        if items[0].type == "LAST":
            return (RowMember(axis, where), Ordinal(1, first.opposite))
        return (RowMember(axis, where), Ordinal(ORDINALS[items[0]], first))

    def ordinal(self, items: list[Token]) -> Selector:
        return Ordinal(ORDINALS[items[0]], Side(_side(items)))

    def last_from(self, items: list[Token]) -> Selector:
        return Ordinal(1, Side(_side(items)).opposite)

    def last_on(self, items: list[Token]) -> Selector:
        return Ordinal(1, Side(_side(items)))

    def kth_last_from(self, items: list[Token]) -> Selector:
        return Ordinal(ORDINALS[items[0]], Side(_side(items)).opposite)

    def next_last_from(self, items: list[Token]) -> Selector:
        return Ordinal(2, Side(_side(items)).opposite)

    def superlative(self, items: list[Token]) -> Selector:
        k = ORDINALS[items[0]] if items[0].type == "ORD" else 1
        sup = next(t for t in items if isinstance(t, Token) and t.type == "SUPER")
        return Superlative(sup == "biggest", k)

    def remaining(self, items: list[Token]) -> Selector:
        return Remaining()


def _side(items: list[Any]) -> str:
    return next(str(t) for t in items if isinstance(t, Token) and t.type == "SIDE")


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark(_GRAMMAR, parser="lalr", lexer=_Tokens)


@lru_cache(maxsize=2048)
def _parse(words: tuple[str, ...]) -> tuple[Selector, ...] | None:
    try:
        tree = _parser().parse(words)
    except LarkError:
        return None
    out: tuple[Selector, ...] = _ToSelector().transform(tree)
    return out


def selector_at(tokens: Sequence[str], i: int) -> tuple[tuple[Selector, ...], int] | None:
    """The selector phrase that starts at ``tokens[i]`` and how many tokens it spans (the
    longest that parses), or ``None``."""
    if i >= len(tokens) or tokens[i] not in TRIGGERS:
        return None
    end = i
    while end < len(tokens) and end - i < _LONGEST and tokens[end] in TERMINALS:
        end += 1
    for j in range(end, i, -1):
        sel = _parse(tuple(tokens[i:j]))
        if sel is not None:
            return sel, j - i
    return None
