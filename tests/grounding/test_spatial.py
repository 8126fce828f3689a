"""Spatial selectors: ties within the tolerance are reported, never broken."""

from __future__ import annotations

from covillm.grounding import spatial
from covillm.grounding.spatial import Point
from tests.grounding.grounding_helpers import scene

PTS = [Point(1, 100, 100, 400), Point(2, 300, 110, 1500), Point(3, 500, 300, 60),
       Point(4, 110, 400, 390)]


def test_extremes_and_ties() -> None:
    assert spatial.extreme(PTS, "right") == [3]
    assert spatial.extreme(PTS, "top") == [1, 2]  # 10 px apart: a tie
    # 10 px higher but 200 px away across: no clear top one, even with a finer tolerance
    assert spatial.extreme(PTS, "top", tol=5) == [1, 2]
    assert spatial.ranked(PTS, "top", 1, tol=5) == [1]  # the rank alone still tells them apart
    assert sorted(spatial.extreme(PTS, "left")) == [1, 4]


def test_ranked_from_a_side() -> None:
    assert spatial.ranked(PTS, "right", 2) == [2]
    assert spatial.ranked(PTS, "bottom", 2) == [3]
    assert spatial.ranked(PTS, "left", 9) == []


def test_corners_and_middle() -> None:
    assert spatial.anchored(PTS, "right", "bottom") == [3]
    assert spatial.anchored(PTS, "left", "bottom") == [4]
    # no part is both right of the middle (u > 300) and above it (v < 250): an empty corner
    assert spatial.anchored(PTS, "right", "top") == []
    assert spatial.anchored(PTS, "left", "top") == [1]


def test_relations() -> None:
    assert spatial.relation(PTS, PTS[0], "right") == [2]
    assert spatial.relation(PTS, PTS[0], "below") == [4]
    assert spatial.relation(PTS, PTS[0], "above") == []
    assert spatial.nearest(PTS, PTS[2]) == [2]
    assert spatial.between(PTS, PTS[0], PTS[2]) == [2]


def test_rows_and_sizes() -> None:
    rows = spatial.lines(PTS, "row")
    assert [[p.id for p in r] for r in rows] == [[1, 2], [3], [4]]
    assert spatial.by_size(PTS, largest=True) == [2]
    assert spatial.by_size(PTS, largest=False) == [3]
    assert sorted(spatial.by_size(PTS, largest=True, k=2)) == [1, 4]  # 400 vs 390: a tie


def test_facts_per_detection() -> None:
    sc = scene((1, "small gear", 80, 60), (2, "big gear", 600, 450), (3, "small circular pin",
                                                                      320, 240))
    f = {x.id: x for x in spatial.facts(sc.detections)}
    assert f[1].region == "top left" and f[2].region == "bottom right" and f[3].region == "centre"
    assert (f[1].rank_from_left, f[2].rank_from_left, f[3].rank_from_left) == (1, 3, 2)
    assert f[2].size_rank == 1 and f[3].size_rank == 3
    assert "part 1: top left" in f[1].describe()


def test_singled_out_lists_only_phrases_that_resolve_to_one_part() -> None:
    where = spatial.singled_out(PTS)
    assert "rightmost" in where[3] and "bottom-most" in where[4]
    assert "2nd from right" in where[2] and "2nd from bottom" in where[3]
    assert "bottom-right corner" in where[3] and "bottom-left corner" in where[4]
    assert "right of #1" in where[2] and "below #1" in where[4] and "between #1 and #3" in where[2]
    assert "largest" in where[2] and "smallest" in where[3]
    # ties are never listed: 1 and 2 are level at the top, 1 and 4 level on the left
    every = [p for phrases in where.values() for p in phrases]
    for tied in ("top-most", "leftmost", "top-right corner", "above #1"):
        assert tied not in every
    assert len(every) == len(set(every))  # a phrase points at one part


def test_singled_out_needs_two_parts() -> None:
    assert spatial.singled_out(PTS[:1]) == {1: []}


def test_the_middle_is_nearest_the_parts_mean() -> None:
    # a row of three and one part high above its middle: the box centre lies between the row's
    # middle and the lone part; the mean does not
    pts = [Point(1, 100, 300, 1.0), Point(2, 320, 290, 1.0), Point(3, 540, 305, 1.0),
           Point(4, 320, 60, 1.0)]
    assert spatial.anchored(pts, None, None) == [2]


def test_isolated_is_the_part_farthest_from_its_nearest_neighbour() -> None:
    pts = [Point(1, 100, 200, 1.0), Point(2, 180, 260, 1.0), Point(3, 120, 330, 1.0),
           Point(4, 560, 250, 1.0)]
    assert spatial.isolated(pts) == [4]
    row = [Point(i, 100.0 * i, 240, 1.0) for i in range(1, 5)]
    assert spatial.isolated(row) == [1, 2, 3, 4]  # evenly spaced: none stands apart
    assert spatial.isolated(pts[:2]) == [1, 2]


def test_group_is_the_k_parts_nearest_a_side_set_apart_by_a_gap() -> None:
    pts = [Point(1, 110, 150, 1.0), Point(2, 200, 250, 1.0), Point(3, 100, 340, 1.0),
           Point(4, 470, 200, 1.0), Point(5, 540, 300, 1.0)]
    assert sorted(spatial.group(pts, "left", 3)) == [1, 2, 3]
    assert sorted(spatial.group(pts, "right", 2)) == [4, 5]
    assert spatial.group(pts, "left", 1) == []  # 100 and 110: no gap sets one apart
    assert spatial.group(pts, "left", 6) == []


def test_the_middle_of_a_side_is_the_middle_of_its_line_of_three() -> None:
    from covillm.grounding.spatial import Point, anchored
    back = [Point(1, 100, 120, 1.0), Point(2, 260, 120, 1.0), Point(3, 420, 120, 1.0),
            Point(4, 560, 260, 1.0), Point(5, 180, 380, 1.0)]
    assert anchored(back, None, "top") == [2]  # not 3, though 3 is as near the box's middle
    # a line of two has no middle part: the anchor on the box decides (the nearer to its middle)
    assert anchored([back[1], back[2], back[3], back[4]], None, "top") == [3]
