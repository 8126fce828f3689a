"""Which floating-point precision LoRA training runs in on this CPU, and how long it will take.

bf16 autocast halves the bytes a matmul moves, but only pays off where the CPU multiplies bf16
natively: AVX512-BF16 (``vdpbf16ps``) or AMX (tile ``tdpbf16ps``). Elsewhere (an AVX2-only
CPU) bf16 is emulated and a step costs many times the fp32 step (docs/finetune.md: 12.8× the
CPU time on this project's AVX2 EPYC), so ``auto`` picks bf16 only where one of those is present.

The flags come from ``/proc/cpuinfo`` (Linux: ``avx512_bf16``, ``amx_bf16``); elsewhere from
torch's own checks (``torch.cpu._is_avx512_bf16_supported``, ``torch.cpu._is_amx_tile_supported``).

Expected duration after ``k`` measured steps of durations ``d_1..d_k`` (the first includes
one-time warm-up and is left out when there are more):

    T ≈ Σ_{i≤k} d_i + (N − k) · median(d_2..d_k)
"""

from __future__ import annotations

import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Literal

from covillm.finetune import FinetuneError

Precision = Literal["auto", "bf16", "fp32"]
PRECISIONS: tuple[str, ...] = ("auto", "bf16", "fp32")
BF16_FLAGS = frozenset({"avx512_bf16", "amx_bf16"})
CPUINFO = Path("/proc/cpuinfo")


def cpu_flags(cpuinfo: Path = CPUINFO) -> frozenset[str]:
    """The ``flags`` of the first processor in ``cpuinfo`` (empty where there is none)."""
    try:
        text = cpuinfo.read_text()
    except OSError:
        return frozenset()
    for line in text.splitlines():
        key, sep, value = line.partition(":")
        if sep and key.strip() in ("flags", "Features"):
            return frozenset(value.split())
    return frozenset()


def _torch_bf16() -> bool:
    try:
        import torch
    except ImportError:
        return False
    checks = ("_is_avx512_bf16_supported", "_is_amx_tile_supported")
    return any(bool(getattr(torch.cpu, name, lambda: False)()) for name in checks)


def native_bf16(flags: frozenset[str] | None = None) -> bool:
    """Whether this CPU multiplies bf16 natively (AVX512-BF16 or AMX-BF16)."""
    flags = cpu_flags() if flags is None else flags
    if flags:
        return bool(flags & BF16_FLAGS)
    return _torch_bf16()


def resolve(precision: str, flags: frozenset[str] | None = None) -> Literal["bf16", "fp32"]:
    """``bf16`` or ``fp32``: as asked, or for ``auto`` what the CPU runs natively."""
    if precision not in PRECISIONS:
        raise FinetuneError(f"--precision must be one of {', '.join(PRECISIONS)}, "
                            f"got {precision!r}")
    if precision == "auto":
        return "bf16" if native_bf16(flags) else "fp32"
    return "bf16" if precision == "bf16" else "fp32"


def expected_seconds(durations: Sequence[float], steps: int) -> float:
    """The whole run's expected wall time from the first steps' ``durations`` (module doc)."""
    left = max(0, steps - len(durations))
    return float(sum(durations) + left * steady_seconds(durations))


def steady_seconds(durations: Sequence[float]) -> float:
    """One step's steady duration: the median of the steps after the first (of all, if one)."""
    if not durations:
        raise FinetuneError("no step measured yet")
    return float(statistics.median(list(durations[1:]) or list(durations)))


def clock(seconds: float) -> str:
    """``1 h 05 min``, ``12 min 30 s`` or ``45 s``."""
    s = round(seconds)
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    if s >= 60:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s} s"
