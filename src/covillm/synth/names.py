"""Part names as an operator says them: synonyms per word and unique short forms.

:func:`name_variant` draws a synonym per word (big/large, round/circular, square/rectangle,
peg/pin, cog/gear, little/tiny, middle-sized); :func:`short_name` shortens a name when the short
form still fits only that part among those named ("the gear").
"""

from __future__ import annotations

import random

_SIZE = {"small": ["small", "small", "little", "tiny"], "medium": ["medium", "medium",
         "middle-sized", "mid-size"], "big": ["big", "big", "large"]}
_SHAPE = {"circular": ["circular", "round", "round"], "rectangular": ["rectangular", "square",
          "rectangle"]}
_NOUN = {"gear": ["gear", "gear", "gear", "cog"], "pin": ["pin", "pin", "pin", "peg"]}


def name_variant(rng: random.Random, component: str) -> str:
    words = component.split()
    size, rest = words[0], words[1:]
    out = [rng.choice(_SIZE[size])]
    if len(rest) == 2:
        out.append(rng.choice(_SHAPE[rest[0]]))
    noun = rest[-1]
    out.append(rng.choice(_NOUN[noun]))
    return " ".join(out)


def short_name(rng: random.Random, component: str, named: list[str]) -> str:
    """A shorter name when it still fits only ``component`` among ``named``; else a variant."""
    words = component.split()
    options = []
    cat = " ".join(words[1:])
    if sum(1 for n in named if n.endswith(cat)) == 1:
        options.append(" ".join(words[1:]) if len(words) == 3 else words[-1])
        if len(words) == 3:
            options.append(f"{rng.choice(_SHAPE[words[1]])} {rng.choice(_NOUN[words[2]])}")
    if sum(1 for n in named if n.split()[-1] == words[-1]) == 1:
        options.append(rng.choice(_NOUN[words[-1]]))
    if options and rng.random() < 0.6:
        return rng.choice(options)
    return name_variant(rng, component)
