"""The hand-written operator requests (data/requests*.jsonl): never a wrong plan."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.grounding.grounding_helpers import scene, steps

DATA = Path(__file__).parent / "data"


def _load(name: str) -> list[dict[str, object]]:
    return [json.loads(line) for line in (DATA / name).read_text().splitlines()]


@pytest.mark.parametrize(("name", "minimum"), [
    ("requests.jsonl", 47), ("requests_b.jsonl", 24), ("requests_c.jsonl", 23),
    ("requests_d.jsonl", 20), ("requests_e.jsonl", 28), ("requests_f.jsonl", 30),
    ("requests_g.jsonl", 27), ("requests_h.jsonl", 31), ("requests_i.jsonl", 35),
    ("requests_j.jsonl", 37), ("requests_k.jsonl", 38), ("requests_l.jsonl", 35),
    ("requests_m.jsonl", 37), ("requests_n.jsonl", 40), ("requests_o.jsonl", 37),
    ("requests_p.jsonl", 34), ("requests_q.jsonl", 31), ("requests_r.jsonl", 36),
    ("requests_s.jsonl", 33), ("requests_t.jsonl", 32), ("requests_u.jsonl", 31),
    ("requests_v.jsonl", 26), ("requests_w.jsonl", 30), ("requests_x.jsonl", 31),
    ("requests_y.jsonl", 26), ("requests_z.jsonl", 25), ("requests_aa.jsonl", 36),
    ("requests_ab.jsonl", 24), ("requests_ac.jsonl", 23), ("requests_ad.jsonl", 32),
    ("requests_ae.jsonl", 24), ("requests_af.jsonl", 28), ("requests_ag.jsonl", 23),
    ("requests_ah.jsonl", 15), ("requests_ai.jsonl", 26), ("requests_aj.jsonl", 25),
    ("requests_ak.jsonl", 22), ("requests_al.jsonl", 29),
    ("requests_am.jsonl", 34), ("requests_an.jsonl", 22),
    ("requests_ao.jsonl", 14), ("requests_ap.jsonl", 27),
    ("requests_aq.jsonl", 24), ("requests_ar.jsonl", 25),
    ("requests_as.jsonl", 31), ("requests_at.jsonl", 21),
    ("requests_au.jsonl", 15), ("requests_av.jsonl", 18),
    ("requests_aw.jsonl", 25), ("requests_ax.jsonl", 29),
    ("requests_ay.jsonl", 29), ("requests_az.jsonl", 22),
    ("requests_ba.jsonl", 16), ("requests_bb.jsonl", 22)])
def test_hand_written_requests(name: str, minimum: int) -> None:
    rows = _load(name)
    assert len(rows) >= 20
    right = 0
    for r in rows:
        sc = scene(*[tuple(p) for p in r["parts"]])  # type: ignore[attr-defined]
        got = steps(sc, *r["messages"])  # type: ignore[misc]
        expected = None if r["expected"] == "clarify" else [
            (c, d) for c, d in r["expected"]]  # type: ignore[attr-defined]
        # a plan is either exactly right or absent: a question is safe, a wrong plan is not
        assert got is None or got == expected, (r["id"], got, expected)
        right += got == expected
    assert right >= minimum
