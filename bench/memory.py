"""The memory of components in the twin: top-1 suggestions, never-named parts, words saved.

    .venv/bin/python bench/memory.py [--seeds 20] [--first-seed 0] [--json out.json]
    .venv/bin/python bench/memory.py --calibrate --first-seed 1100   # fit Σ₀ (dev seeds only)

1. Named runs: one scan per Table 1 product (seeds 1000 + k, the loop's "remember" step for each
   part the plan named, no motion).
2. Fresh layouts: on every seed, the nine catalog parts in the standard staging; each part's
   detection (nearest within 15 mm of its top-face centre) gets the memory's top-1 suggestion
   (right, wrong, or none).
3. Never named: for each part, its entries left out; *shown*: the part's detection got a
   suggestion from the memory's whole-scan assignment (what the operator would see); *scored*:
   any remaining name reached the confidence threshold on that detection alone.
4. Words: for each product, a memory of that product's named run only; on a fresh layout of the
   product (seed first-seed + k) the operator confirms when every part has its right suggestion
   (``confirming_words``), else names the parts again. Words of naming vs of the repeat.

``--calibrate`` prints the pooled within-part covariance ``Σ₀`` of :mod:`covillm.memory.match`
from the given seeds' fresh layouts; it was run on seeds 1100–1119 only.
"""

from __future__ import annotations

import argparse
import json
import pickle
import random
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.progress import track
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT / "src", ROOT, ROOT / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from supports import MATCH_M, scan, truth_of  # noqa: E402

from covillm.catalog import load_catalog  # noqa: E402
from covillm.cell.memory_hooks import with_suggestions  # noqa: E402
from covillm.cell.simulated_operator import (  # noqa: E402
    confirming_words,
    match_truth,
    operator_request,
)
from covillm.config import CellConfig  # noqa: E402
from covillm.memory import match  # noqa: E402
from covillm.memory.signature import Signature, signatures  # noqa: E402
from covillm.memory.store import ComponentMemory  # noqa: E402
from covillm.perception.detections import DetectionsFile  # noqa: E402
from covillm.products import load_products  # noqa: E402
from covillm.twin.cell import TwinCell  # noqa: E402

NAMED_FIRST_SEED = 1000


CACHE: Path | None = None
"""``--cache``: keep each scan's results here (the twin is deterministic per seed and parts)."""


def named_scan(seed: int, parts: list[str], config: CellConfig) -> tuple[
        dict[int, Signature], dict[int, str], DetectionsFile, list[tuple[str, tuple]]]:
    """Signatures, truth labels, detections file and ground truth of one scan."""
    if CACHE is not None:
        f = CACHE / f"{seed}-{'_'.join(parts).replace(' ', '-')}.pkl"
        if f.exists():
            return pickle.loads(f.read_bytes())  # type: ignore[no-any-return]
    out = _scan(seed, parts, config)
    if CACHE is not None:
        CACHE.mkdir(parents=True, exist_ok=True)
        f.write_bytes(pickle.dumps(out))
    return out


def _scan(seed: int, parts: list[str], config: CellConfig) -> tuple[
        dict[int, Signature], dict[int, str], DetectionsFile, list[tuple[str, tuple]]]:
    with TwinCell(config, parts, seed) as cell:
        loc = scan(cell, config)
        truth = truth_of(cell)
    data = loc.to_file()
    labels = match_truth(data, truth, MATCH_M)
    return signatures(loc, config.localization.top_band_m), labels, data, truth


def remember_products(memory: ComponentMemory, config: CellConfig) -> None:
    for k, prod in enumerate(track(load_products(), description="named runs")):
        sigs, labels, _, _ = named_scan(NAMED_FIRST_SEED + k, list(prod.parts), config)
        by_name = {v: i for i, v in labels.items()}
        for name in prod.parts:
            memory.remember(name, sigs[by_name[name]], f"bench-{prod.label}")


def memory_bench(seeds: list[int], config: CellConfig, tmp: Path) -> dict[str, object]:
    path = tmp / "memory.sqlite"
    path.unlink(missing_ok=True)
    memory = ComponentMemory(path)
    remember_products(memory, config)
    entries = memory.entries()
    names = load_catalog().names()
    kind = {p.name: p.category for p in load_catalog().parts}
    correct = wrong = none = total = 0
    confusions: Counter[tuple[str, str]] = Counter()
    shown = scored = checks = 0
    never: Counter[tuple[str, str]] = Counter()
    near: Counter[tuple[str, str]] = Counter()
    missed: Counter[str] = Counter()
    for seed in track(seeds, description="fresh layouts"):
        sigs, labels, _, _ = named_scan(seed, names, config)
        sugg = memory.suggest(sigs)
        for det_id, name in labels.items():
            total += 1
            got = sugg.get(det_id)
            if got is None:
                none += 1
                missed[name] += 1
            elif got[0] == name:
                correct += 1
            else:
                wrong += 1
                confusions[(name, got[0])] += 1
        for name in names:  # leave one out: the part was never named
            det = next((i for i, n in labels.items() if n == name), None)
            if det is None:
                continue
            rest = [e for e in entries if e.name != name]
            checks += 1
            if det in memory.suggest(sigs, rest):
                shown += 1
                never[(name, memory.suggest(sigs, rest)[det][0])] += 1
            best = max(memory.scores(sigs[det], rest).items(), key=lambda t: t[1])
            if best[1] >= memory.min_confidence:
                scored += 1
                near[(name, best[0])] += 1
    return {
        "named_runs": len(load_products()), "entries": len(entries), "parts_scored": total,
        "top1_correct": correct, "wrong": wrong, "no_suggestion": none,
        "confusions": [{"truth": a, "suggested": b, "n": n} for (a, b), n in confusions.items()],
        "sizes_of_one_kind_confused": sum(n for (a, b), n in confusions.items()
                                          if kind[a] == kind[b]),
        "never_named_checks": checks, "never_named_shown": shown,
        "never_named_scored": scored,
        "never_named_as": [{"truth": a, "suggested": b, "n": n} for (a, b), n in never.items()],
        "never_named_scored_as": [{"truth": a, "as": b, "n": n} for (a, b), n in near.items()],
        "no_suggestion_by_part": dict(missed),
    }


def words_bench(first_seed: int, config: CellConfig, tmp: Path) -> list[dict[str, object]]:
    out = []
    for k, prod in enumerate(track(load_products(), description="repeat products")):
        path = tmp / f"words-{k}.sqlite"
        path.unlink(missing_ok=True)
        memory = ComponentMemory(path)
        parts = list(prod.parts)
        sigs, labels, _, _ = named_scan(NAMED_FIRST_SEED + k, parts, config)
        by_name = {v: i for i, v in labels.items()}
        for name in parts:
            memory.remember(name, sigs[by_name[name]], f"bench-{prod.label}")
        sigs, labels, data, truth = named_scan(first_seed + k, parts, config)
        req = operator_request(data, truth, parts, random.Random(k))
        naming = sum(len(m.split()) for m in req.messages)
        said = confirming_words(with_suggestions(data, memory.suggest(sigs)), truth, parts)
        repeat = len(said.split()) if said else naming
        out.append({"product": prod.label, "seed": first_seed + k, "naming_words": naming,
                    "repeat_words": repeat, "confirmed": said is not None, "repeat": said})
    return out


def calibrate(seeds: list[int], config: CellConfig) -> None:
    names = load_catalog().names()
    groups: dict[str, list[Signature]] = {n: [] for n in names}
    for seed in track(seeds, description="calibration layouts"):
        sigs, labels, _, _ = named_scan(seed, names, config)
        for det_id, name in labels.items():
            groups[name].append(sigs[det_id])
    np.set_printoptions(precision=4, suppress=True)
    radial = {n: float(np.mean([s.radial for s in g])) for n, g in groups.items() if g}
    for label, keep in (("ROUND", True), ("ANGULAR", False)):
        part = [n for n, r in radial.items() if (r < match.CORNER_RADIAL) == keep]
        S = match.pooled_cov(groups[n] for n in part)
        print(f"{label}_COV (features {match.FEATURES}), seeds {seeds[0]}-{seeds[-1]}, {part}:")
        print(repr(S))
    for name, g in groups.items():
        sd = np.sqrt(np.diag(match.scaled_scatter(g)[0] / max(len(g) - 1, 1)))
        print(f"  {name:24s} n={len(g):2d} radial {radial[name]:.3f} scaled sd {sd}")


def print_results(console: Console, mem: dict, words: list[dict]) -> None:
    n = mem["parts_scored"]
    table = Table(title=f"memory of components: {mem['entries']} entries from "
                  f"{mem['named_runs']} named runs")
    table.add_column("measure")
    table.add_column("result")
    table.add_row("top-1 correct", f"{mem['top1_correct']}/{n} "
                  f"({100 * mem['top1_correct'] / max(n, 1):.1f} %)")
    table.add_row("wrong · none", f"{mem['wrong']} · {mem['no_suggestion']}")
    table.add_row("three sizes of one kind confused", str(mem["sizes_of_one_kind_confused"]))
    table.add_row("never named: shown · scored ≥ 0.5",
                  f"{mem['never_named_shown']}/{mem['never_named_checks']} · "
                  f"{mem['never_named_scored']}/{mem['never_named_checks']}")
    naming = sum(int(w["naming_words"]) for w in words)
    repeat = sum(int(w["repeat_words"]) for w in words)
    table.add_row("repeat products confirmed only",
                  f"{sum(bool(w['confirmed']) for w in words)}/{len(words)}")
    table.add_row("operator words: naming → repeat", f"{naming} → {repeat} "
                  f"(saved {naming - repeat}, {100 * (naming - repeat) / max(naming, 1):.0f} %)")
    console.print(table)
    for c in mem["confusions"]:
        console.print(f"  confused: {c['truth']} → {c['suggested']} ×{c['n']}")
    for c in mem["never_named_as"]:
        console.print(f"  never named but shown: {c['truth']} as {c['suggested']} ×{c['n']}")
    for c in mem["never_named_scored_as"]:
        console.print(f"  never named, scored ≥ 0.5: {c['truth']} as {c['as']} ×{c['n']}")
    console.print(f"  no suggestion: {mem['no_suggestion_by_part']}")
    for w in words:
        console.print(f"  {w['product']} (seed {w['seed']}): {w['naming_words']} → "
                      f"{w['repeat_words']} words" + ("" if w["confirmed"] else " (named again)"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--calibrate", action="store_true")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--cache", action="store_true", help="keep scans in runs/bench-memory/scans")
    ap.add_argument("--accept-p", type=float, default=None, help="dev only: override p")
    ap.add_argument("--prior-weight", type=float, default=None, help="dev only: override ν₀")
    args = ap.parse_args()
    global CACHE
    if args.cache:
        CACHE = ROOT / "runs" / "bench-memory" / "scans"
    if args.accept_p is not None:
        match.ACCEPT_P = args.accept_p
    if args.prior_weight is not None:
        match.PRIOR_WEIGHT = args.prior_weight
    config = CellConfig()
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    if args.calibrate:
        calibrate(seeds, config)
        return
    console = Console()
    t0 = time.perf_counter()
    tmp = ROOT / "runs" / "bench-memory"
    tmp.mkdir(parents=True, exist_ok=True)
    mem = memory_bench(seeds, config, tmp)
    words = words_bench(args.first_seed, config, tmp)
    print_results(console, mem, words)
    console.print(f"seeds {seeds[0]}–{seeds[-1]} · {time.perf_counter() - t0:.0f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"seeds": seeds, "memory": mem, "words": words},
                                        indent=1) + "\n")


if __name__ == "__main__":
    main()
