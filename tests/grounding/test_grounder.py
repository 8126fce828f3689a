"""The deterministic grounder: every expression family, asking back, merging answers."""

from __future__ import annotations

import random

import pytest

from covillm.grounding import GroundingError
from covillm.products import load_products
from covillm.synth import impossible, phrasing
from covillm.synth.scenes import product_scene, random_scene
from tests.grounding.grounding_helpers import CATALOG, run, scene, steps

# 2 x 2 grid
GRID = scene((1, "big gear", 120, 130), (2, "small gear", 480, 90),
             (3, "small rectangular pin", 130, 380), (4, "small circular pin", 500, 420))
# a row, ids not in positional order
ROW = scene((3, "big circular pin", 90, 240), (1, "small gear", 250, 250),
            (4, "medium rectangular pin", 400, 235), (2, "medium circular pin", 560, 245))
# a triangle: one part low in the middle
TRI = scene((2, "medium gear", 200, 200), (1, "medium circular pin", 420, 190),
            (3, "small gear", 310, 400))


def test_the_papers_example() -> None:
    sc = scene((1, "small gear", 100, 300), (2, "big circular pin", 520, 90),
               (3, "small rectangular pin", 180, 420))
    text = ("The leftmost one is the small gear, the one at the top right is a big round pin, "
            "the part below the gear is the small rectangular pin. Assemble the gear first, "
            "then the square pin, then the round pin.")
    assert steps(sc, text) == [("small gear", 1), ("small rectangular pin", 3),
                               ("big circular pin", 2)]


@pytest.mark.parametrize(
    ("cue", "detection"),
    [
        ("The leftmost part", 3), ("The one on the far right", 2), ("The part on the left", 3),
        ("The second from the left", 1), ("The third one from the left", 4),
        ("The 2nd from the right", 4), ("Part 4", 4), ("#2", 2), ("Number 1", 1),
        ("The biggest part", 1), ("The smallest one", 4),
    ],
)
def test_row_cues(cue: str, detection: int) -> None:
    target = ROW.truth[detection]
    others = [c for i, c in ROW.truth.items() if i != detection]
    assert steps(ROW, f"{cue} is the {target}. Assemble the {target}.") == [(target, detection)]
    # the same cue among full classification of the others by id
    text = f"{cue} is the {target}. " + " ".join(
        f"Part {ROW.id_of(c)} is the {c}." for c in others
    ) + f" Assemble the {target}, then the {others[0]}."
    assert steps(ROW, text) == [(target, detection), (others[0], ROW.id_of(others[0]))]


@pytest.mark.parametrize(
    ("cue", "detection"),
    [
        ("the one at the top left", 1), ("the part in the upper-right corner", 2),
        ("the bottom left one", 3), ("the lower right part", 4), ("the topmost part", 2),
        ("the lowest part", 4), ("the highest one", 2), ("the bottom-most one", 4),
        ("the left one in the top row", 1), ("the right one in the bottom row", 4),
        ("the top one in the left column", 1), ("the lower one in the right column", 4),
        ("the second from the top", 1), ("the third from the top", 3),
        ("the part below the big gear", 3), ("the part right of the big gear", 2),
        ("the one above the small circular pin", 2),
        ("the one left of the small circular pin", 3),
        ("the one next to the small circular pin", 2), ("the part beside the big gear", 3),
        ("the one closest to the big gear", 3), ("the biggest part", 1),
    ],
)
def test_grid_cues(cue: str, detection: int) -> None:
    target = GRID.truth[detection]
    anchor = "Part 1 is the big gear. Part 4 is the small circular pin. "
    if target in ("big gear", "small circular pin"):
        anchor = "".join(f"Part {i} is the {c}. " for i, c in GRID.truth.items()
                         if c != target and c in ("big gear", "small circular pin"))
    text = f"{anchor}{cue[0].upper() + cue[1:]} is the {target}. Assemble the {target}."
    assert steps(GRID, text) == [(target, detection)], text


def test_middle_and_between() -> None:
    sc = scene((1, "small gear", 100, 240), (2, "medium gear", 320, 250), (3, "big gear", 540, 230))
    assert steps(sc, "The one in the middle is the medium gear. Assemble the medium gear.") == [
        ("medium gear", 2)]
    assert steps(sc, "The small gear is part 1, the big gear is part 3 and the medium gear is "
                     "between the small gear and the big gear. Install the medium gear.") == [
        ("medium gear", 2)]


@pytest.mark.parametrize(
    ("instruction", "order"),
    [
        ("Assemble the medium gear first, then the circular pin, then the small gear.",
         ["medium gear", "medium circular pin", "small gear"]),
        ("First the small gear, after that the medium gear, finally the round pin.",
         ["small gear", "medium gear", "medium circular pin"]),
        ("Start with the round pin, next the small gear and last the medium gear.",
         ["medium circular pin", "small gear", "medium gear"]),
        ("Put the small gear in before the medium gear, and the round pin last.",
         ["small gear", "medium gear", "medium circular pin"]),
        ("Assemble the medium gear after the small gear, then the circular pin.",
         ["small gear", "medium gear", "medium circular pin"]),
        ("Assemble the round pin, the small gear and the medium gear.",
         ["medium circular pin", "small gear", "medium gear"]),
        ("1. small gear\n2. medium circular pin\n3. medium gear",
         ["small gear", "medium circular pin", "medium gear"]),
        ("Assemble them in that order.", ["medium gear", "medium circular pin", "small gear"]),
        ("Assemble everything from left to right.",
         ["medium gear", "small gear", "medium circular pin"]),
        ("Assemble all parts from right to left.",
         ["medium circular pin", "small gear", "medium gear"]),
        ("Do the small gear second, the medium gear first and the round pin third.",
         ["medium gear", "small gear", "medium circular pin"]),
        ("Order: small gear -> medium gear -> medium round pin",
         ["small gear", "medium gear", "medium circular pin"]),
    ],
)
def test_ordering_language(instruction: str, order: list[str]) -> None:
    cls = ("The leftmost is the medium gear, the medium circular pin is on the right, "
           "the small gear is at the bottom. ")
    assert steps(TRI, cls + instruction) == [(c, TRI.id_of(c)) for c in order]


def test_only_the_instructed_parts_are_planned() -> None:
    g = run(GRID, "Part 1 is the big gear. Part 2 is the small gear. Assemble the small gear.")
    assert list(g.steps) == [("small gear", 2)]
    assert g.cues.assignments == {"big gear": 1, "small gear": 2}
    assert g.cues.ordered is False
    # no verb needed when an id and a name share a clause
    assert steps(GRID, "Part 1 is the big gear, part 2 the small gear. Assemble the small gear."
                 ) == [("small gear", 2)]


@pytest.mark.parametrize(
    ("text", "code", "words"),
    [
        ("The leftmost one is the small gear. Assemble the small gear.", "ambiguous_location",
         "equally"),
        ("Part 1 is the big gear. Part 2 is the small gear. Assemble the gear.",
         "ambiguous_reference", "the big gear or the small gear"),
        ("Part 7 is the big gear. Assemble the big gear.", "no_match", "part 7"),
        ("The part above the big gear is the small gear. Part 1 is the big gear. "
         "Assemble the small gear.", "no_match", "points at no part"),
        ("Part 1 is the big gear and part 1 is the small gear. Assemble the big gear.",
         "contradiction", "Part 1 was named both"),
        ("Part 1 is the big gear, part 2 is the big gear. Assemble the big gear.",
         "contradiction", "on both part 1 and part 2"),
        ("Part 1 is the big gear. Assemble the big gear and the hex bolt.", "unknown_part",
         "hex bolt"),
        ("Part 1 is the big gear. Assemble the big gear, then the triangular pin.",
         "unknown_part", "triangular pin"),
        ("Part 1 is the big gear. Assemble the big gear, then the small gear.",
         "unnamed_instructed", "where it is"),
        ("Part 1 is the big gear and part 2 is the small gear.", "no_instruction",
         "What should I assemble"),
        ("Assemble the big gear.", "unnamed_instructed", "big gear"),
        ("Part 1 is the big gear. Part 2 is the pin. Assemble the big gear and the pin.",
         "incomplete_name", "Which pin"),
        ("The small gear is right of the big round pin. Assemble the small gear.",
         "unresolved_reference", "did not say where the big"),
    ],
)
def test_asks_back_instead_of_guessing(text: str, code: str, words: str) -> None:
    sc = scene((1, "big gear", 100, 100), (2, "small gear", 104, 380), (3, "big circular pin",
                                                                        450, 240))
    g = run(sc, text)
    assert not g.ok, g
    assert code in [i.code for i in g.cues.issues], g.cues.issues
    assert words in (g.question or ""), g.question


def test_answers_merge_with_the_request() -> None:
    sc = scene((1, "small gear", 100, 100), (2, "medium rectangular pin", 104, 380),
               (3, "big gear", 450, 240))
    first = "The part on the left is the small gear and the big gear is on the right. " \
            "Assemble the small gear then the big gear."
    assert steps(sc, first) is None
    assert steps(sc, first, "The small gear is the top left one.") == [("small gear", 1),
                                                                       ("big gear", 3)]
    assert steps(sc, first, "part 1") == [("small gear", 1), ("big gear", 3)]
    # a later message replaces what an earlier one said about the same part
    assert steps(sc, "Part 2 is the small gear, part 3 the big gear. Assemble the small gear.",
                 "Sorry, part 1 is the small gear.") == [("small gear", 1)]
    # an answer naming the missing part
    q = "Part 1 is the small gear. Assemble the small gear and then the big gear."
    assert steps(sc, q) is None
    assert steps(sc, q, "The big gear is part 3.") == [("small gear", 1), ("big gear", 3)]


def test_no_messages_is_an_input_error() -> None:
    with pytest.raises(GroundingError):
        run(GRID, "   ")


@pytest.mark.parametrize("product", load_products(), ids=lambda p: p.label)
def test_table_1_products_on_generated_layouts(product) -> None:
    rng = random.Random(product.case * 10 + product.product)
    for _ in range(15):
        sc = product_scene(rng, product.case, product.product, CATALOG)
        req = phrasing.request(sc, rng)
        assert steps(sc, *req.messages) == req.expected, req.messages


def test_generated_scenes_and_impossible_requests() -> None:
    rng = random.Random(7)
    for _ in range(60):
        sc = random_scene(rng, rng.choice((2, 3, 4)), CATALOG)
        req = phrasing.request(sc, rng)
        assert steps(sc, *req.messages) == req.expected, req.messages
    for k in range(70):
        kind = impossible.IMPOSSIBLE_KINDS[k % len(impossible.IMPOSSIBLE_KINDS)]
        sc, req = impossible.impossible(random_scene(rng, rng.choice((2, 3, 4)), CATALOG), rng,
                                      kind, CATALOG)
        g = run(sc, *req.messages)
        assert not g.ok, (kind, req.messages)
        assert g.question


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # quantifiers cover every named part; explicit items only order some of them
        ("Part 2 is the medium gear, part 1 the medium circular pin. Assemble both, pin first.",
         [("medium circular pin", 1), ("medium gear", 2)]),
        ("Part 2 is the medium gear and part 3 the small gear. Assemble from the small gear to "
         "the medium gear.", [("small gear", 3), ("medium gear", 2)]),
        # bare ids in the instruction, a sentence-final number is not a list marker
        ("Part 2 is the medium gear. Part 1 is the medium circular pin. Go 2, 1.",
         [("medium gear", 2), ("medium circular pin", 1)]),
        # "from right to left" orders everything named
        ("The rightmost is the medium circular pin, the lowest is the small gear and the leftmost "
         "is the medium gear. Assemble them all from right to left.",
         [("medium circular pin", 1), ("small gear", 3), ("medium gear", 2)]),
        # more words for the part just named; a negated aside is not a cue
        ("The gear on the left, it's the medium one. Part 1 is the medium circular pin. "
         "Assemble the medium gear, then the medium circular pin.",
         [("medium gear", 2), ("medium circular pin", 1)]),
        ("The medium gear is part 2, not part 3. Assemble the medium gear.", [("medium gear", 2)]),
        # parenthesised cues and relative clauses
        ("Assemble the medium gear (top left) first, then the small gear (#3).",
         [("medium gear", 2), ("small gear", 3)]),
        ("The small gear is below the medium round pin, which is at the top right. Assemble the "
         "small gear.", [("small gear", 3)]),
    ],
)
def test_more_phrasings(text: str, expected: list[tuple[str, int]]) -> None:
    assert steps(TRI, text) == expected, run(TRI, text).question


@pytest.mark.parametrize(
    "text",
    [
        "Assemble the medium gear first and the medium gear last.",  # the same part twice
        "Part 2 is the medium gear. Assemble the medium gear and the other one.",  # not parsed
        "Stacked top to bottom are parts 2, 1, 3. Assemble 3, then 2.",  # the listing is wrong
    ],
)
def test_unclear_instructions_are_questions(text: str) -> None:
    assert steps(TRI, text) is None


def test_bottom_up_and_level_parts() -> None:
    ids = " ".join(f"Part {i} is the {c}." for i, c in GRID.truth.items())
    assert steps(GRID, ids + " Assemble everything from the bottom up.") == [
        ("small circular pin", 4), ("small rectangular pin", 3), ("big gear", 1),
        ("small gear", 2)]
    # the medium gear and the circular pin are level (10 px): "top to bottom" cannot order them
    tri = " ".join(f"Part {i} is the {c}." for i, c in TRI.truth.items())
    g = run(TRI, tri + " Assemble all of them from top to bottom.")
    assert not g.ok and g.code == "ambiguous_order"


def test_a_sort_after_the_listed_parts_orders_them() -> None:
    from tests.grounding.grounding_helpers import scene, steps

    sc = scene((1, "medium gear", 100, 120), (2, "small circular pin", 300, 250),
               (3, "big rectangular pin", 520, 100), (4, "small gear", 480, 400))
    said = ("Take all four: medium gear top left, small circular pin in the middle, big "
            "rectangular pin top right, small gear bottom right.")
    assert steps(sc, said + " Go by size, largest first.") == [
        ("medium gear", 1), ("small gear", 4), ("big rectangular pin", 3),
        ("small circular pin", 2)]
    # without a sort, the listing's own order stands
    assert steps(sc, said) == [("medium gear", 1), ("small circular pin", 2),
                               ("big rectangular pin", 3), ("small gear", 4)]


def test_an_instruction_that_opens_with_then_asks_what_comes_first() -> None:
    from tests.grounding.grounding_helpers import scene, steps

    sc = scene((2, "small gear", 200, 150), (3, "medium circular pin", 560, 140),
               (1, "big gear", 380, 300))
    # a bare item (a name and its place) before "then" is the first step
    said = "The small gear, the leftmost part; then the medium circular pin, rightmost."
    assert steps(sc, said) == [("small gear", 2), ("medium circular pin", 3)]
    # a statement before "then" does not say what comes first
    said = "The small gear is the leftmost part; then the medium circular pin, rightmost."
    assert steps(sc, said) is None
    assert steps(sc, "The small gear is the leftmost part. Assemble it, then the medium "
                     "circular pin, the rightmost.") == [("small gear", 2),
                                                         ("medium circular pin", 3)]


def test_a_shared_grounder_is_never_written_by_a_call() -> None:
    # one grounder per catalog serves every caller (the console plans on worker threads): the
    # picture's centre of one call must not be left on it for the next
    from concurrent.futures import ThreadPoolExecutor

    from covillm.grounding import Grounder

    g = Grounder(CATALOG)
    before = dict(vars(g))
    sc = scene((1, "big gear", 100, 100), (2, "small gear", 320, 240), (3, "small circular pin",
                                                                         560, 400))
    text = "The part in the centre of the picture is the small gear. Assemble it."
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda _: g.ground(sc.detections, [text]).steps, range(16)))
    assert got == [(("small gear", 2),)] * 16
    assert vars(g) == before
