"""Clock-face places around the picture's centre: "the part at three o'clock".

An hour ``h`` points from the centre ``c`` along ``d_h = (sin 30°h, -cos 30°h)`` in image
coordinates (``v`` grows downwards): twelve is straight up, three to the right, six down, nine to
the left. The part at ``h`` o'clock is the one whose direction from ``c`` makes the smallest angle
with ``d_h``; it must lie within :data:`SECTOR_DEG` of it (an hour spans ±15°, a spoken
"about eleven" a little more) and beat the runner-up by :data:`MARGIN_DEG`, else the words point
at no part or at two. A part within :data:`CENTRE_PX` of the centre has no direction. The
thresholds are set from the clock face itself, not from any request set.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Sequence

from covillm.grounding import spatial
from covillm.grounding.spatial import Point

SECTOR_DEG = 20.0
"""The widest angle between a part's direction and the hour's that still reads as that hour."""
MARGIN_DEG = 10.0
"""How much nearer the hour the chosen part must be than the runner-up."""
CENTRE_PX = 20.0
"""Parts this close to the centre have no clock direction."""

HOURS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8,
         "nine": 9, "ten": 10, "eleven": 11, "twelve": 12}
"""Spoken hours; digits 1–12 are read too."""

TOKEN = "clock"
"""The canonical token is ``clock<hour word>`` ("at 3 o'clock" → ``at clockthree``)."""


TOKENS = frozenset(TOKEN + w for w in HOURS)
"""Every hour's token (``clockthree``): letters only, like every other canonical word."""


def hour_of(token: str) -> int | None:
    """The hour of a ``clock<hour word>`` token, else ``None``."""
    return HOURS.get(token[len(TOKEN):]) if token in TOKENS else None


def angle_off(p: Point, hour: int, centre: tuple[float, float]) -> float | None:
    """Degrees between ``p``'s direction from ``centre`` and the hour's, or ``None`` at the
    centre."""
    du, dv = p.u - centre[0], p.v - centre[1]
    if math.hypot(du, dv) < CENTRE_PX:
        return None
    a = math.radians(30.0 * hour)
    hu, hv = math.sin(a), -math.cos(a)
    cos = (du * hu + dv * hv) / math.hypot(du, dv)
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def at_hour(points: Sequence[Point], hour: int, centre: tuple[float, float]) -> list[int]:
    """The id at ``hour`` o'clock (module docstring): one id, none (nothing there) or two (a
    tie the words leave open)."""
    ranked = sorted((off, p.id) for p in points
                    if (off := angle_off(p, hour, centre)) is not None)
    if not ranked or ranked[0][0] > SECTOR_DEG:
        return []
    if len(ranked) > 1 and ranked[1][0] - ranked[0][0] < MARGIN_DEG:
        return [ranked[0][1], ranked[1][1]]
    return [ranked[0][1]]


_SAID = re.compile(r"\b(" + "|".join(HOURS) + r"|1[0-2]|[1-9])\s*o\s*'?\s*clock\b")


_WORD_OF = {n: w for w, n in HOURS.items()}
_BARE = re.compile(r"\bat (" + "|".join(HOURS) + r")\b(?=\s*(?:[,.;:!?]|and\b|then\b|$))")


def rewrite(text: str) -> str:
    """Lower-case ``text`` with every "<hour> o'clock" as its ``clock<hour word>`` token."""
    def token(m: re.Match[str]) -> str:
        said = m.group(1)
        return f" {TOKEN}{said if said in HOURS else _WORD_OF[int(said)]} "

    if not _SAID.search(text):
        return text
    # once the clock is said, "the small circular pin at three" is at three o'clock too
    return _BARE.sub(lambda m: f"at {TOKEN}{m.group(1)}", _SAID.sub(token, text))


SIDE_OF_HOUR = {12: "top", 1: "top right", 2: "top right", 3: "right", 4: "bottom right",
                5: "bottom right", 6: "bottom", 7: "bottom left", 8: "bottom left", 9: "left",
                10: "top left", 11: "top left"}
"""Where a turn that starts at an hour starts ("clockwise from twelve o'clock": the top)."""


def as_sides(text: str) -> str:
    """``text`` with its hour tokens as the side or corner the hour points to."""
    return re.sub(rf"\b{TOKEN}([a-z]+)\b",
                  lambda m: SIDE_OF_HOUR.get(HOURS.get(m.group(1), 0), m.group(0)), text)


def around(points: list[spatial.Point], turn: str, where: str
           ) -> tuple[list[spatial.Point], bool]:
    """ "Clockwise from the top left": ``points`` by the angle about their centroid, starting at
    the one nearest the named direction, and whether two lie in nearly the same direction.
    Image ``v`` grows downwards, so clockwise on the screen is increasing
    ``atan2(v - v̄, u - ū)``."""
    cu = sum(p.u for p in points) / len(points)
    cv = sum(p.v for p in points) / len(points)
    du = sum(spatial.DIRECTIONS[w][0] for w in where.split("-"))
    dv = sum(spatial.DIRECTIONS[w][1] for w in where.split("-"))
    a0 = math.atan2(dv, du)
    sign = 1.0 if turn == "clockwise" else -1.0
    angle = {p.id: math.atan2(p.v - cv, p.u - cu) for p in points}

    def off(a: float, b: float) -> float:
        return (sign * (a - b)) % (2 * math.pi)

    first = min(points, key=lambda p: min(off(angle[p.id], a0), off(a0, angle[p.id])))
    key = {p.id: off(angle[p.id], angle[first.id]) for p in points}
    vals = sorted(key.values())
    return (sorted(points, key=lambda p: key[p.id]),
            any(b - a < 0.15 for a, b in itertools.pairwise(vals)))
