"""The clauses of the operator's words.

A clause ends at punctuation (``,`` ``;`` ``.`` but not a decimal point), a line break, an arrow
or a word of sequence (``then``, ``followed by``, ``finally``). "The leftmost one is the big
gear. Assemble it first, then the pin" has three clauses. A clause describes at most one part's
place, and an order sentence names one step per clause, which is what a planner's quotes are held
to (:mod:`covillm.finetune.ft_backend`).
"""

from __future__ import annotations

import re
from functools import lru_cache

Spans = tuple[tuple[int, int], ...]
"""Pieces of a text as ``(begin, end)`` offsets."""

CLAUSE_BREAK = re.compile(r"[,;\n]|->|\.(?!\d)|\b(?:then|followed by|finally)\b", re.IGNORECASE)
"""What ends a clause."""


@lru_cache(maxsize=256)
def clauses(words: str) -> Spans:
    """The spans ``(begin, end)`` of the non-empty clauses of ``words``, leading and trailing
    blanks left out."""
    out, begin = [], 0
    for cut in [*CLAUSE_BREAK.finditer(words), None]:
        end = len(words) if cut is None else cut.start()
        piece = words[begin:end]
        if piece.strip():
            out.append((begin + len(piece) - len(piece.lstrip()),
                        end - len(piece) + len(piece.rstrip())))
        begin = 0 if cut is None else cut.end()
    return tuple(out)
