"""Noise on generated words, and where the quoted words lie after it.

:func:`noise` puts a typo in one of :data:`TYPO_WORDS` (a letter swap or a dropped letter) at
``typo_rate`` and lower-cases the whole text now and then; :func:`verbatim` maps character spans
of the clean text onto the noisy one (same length after a swap or a case change, one character
shorter after a deletion), so a reply's quotes stay the operator's words, typos included.
"""

from __future__ import annotations

import random

TYPO_WORDS = ("rectangular", "circular", "assemble", "leftmost", "rightmost", "medium", "bottom",
               "right", "small", "gear", "install", "second", "third", "between", "smallest",
               "biggest", "middle", "finally", "round", "square", "insert", "after", "before")
"""Words a typo may hit."""


def typo(rng: random.Random, text: str) -> str:
    words = text.split(" ")
    idx = [i for i, w in enumerate(words) if w.strip(".,;:").lower() in TYPO_WORDS]
    if not idx:
        return text
    i = rng.choice(idx)
    w = words[i]
    core = w.rstrip(".,;:")
    tail = w[len(core):]
    if len(core) < 5:
        return text
    j = rng.randrange(1, len(core) - 2)
    if rng.random() < 0.5:
        core = core[:j] + core[j + 1] + core[j] + core[j + 2:]
    else:
        core = core[:j] + core[j + 1:]
    words[i] = core + tail
    return " ".join(words)


def quotes_at(text: str, quotes: list[str]) -> list[tuple[int, int]]:
    """Where each quote (a clause of ``text``) lies in ``text``."""
    spans = []
    for q in quotes:
        a = text.find(q)
        assert a >= 0, (q, text)
        spans.append((a, a + len(q)))
    return spans


def names_at(text: str, names: list[str] | tuple[str, ...], begin: int) -> list[tuple[int, int]]:
    """Where the instruction (from ``begin``) names each part: in turn, else anywhere after."""
    spans, at = [], begin
    for name in names:
        a = text.find(name, at)
        if a < 0:  # "Assemble B after A" names them out of order
            a = text.find(name, begin)
        assert a >= 0, (name, text)
        spans.append((a, a + len(name)))
        at = a + len(name)
    return spans


def verbatim(clean: str, noisy: str, spans: list[tuple[int, int]]) -> tuple[str, ...]:
    """The text of ``clean``'s ``spans`` in ``noisy`` (what :func:`noise` made of ``clean``: the
    same length after a swap or a case change, one character shorter after a deletion)."""
    p = next((k for k, (a, b) in enumerate(zip(clean.lower(), noisy.lower(), strict=False))
              if a != b), len(noisy))
    cut = len(clean) - len(noisy)  # 1 after a deletion at p

    def at(x: int) -> int:
        return x - cut if x > p else x

    return tuple(noisy[at(a):at(b)] for a, b in spans)


def noise(rng: random.Random, text: str, typo_rate: float) -> str:
    if rng.random() < typo_rate:
        text = typo(rng, text)
    if rng.random() < 0.15:
        text = text.lower()
    return text
