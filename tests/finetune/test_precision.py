"""Precision from the CPU's flags, and the expected duration from the first steps."""

from __future__ import annotations

from pathlib import Path

import pytest

from covillm.finetune import FinetuneError
from covillm.finetune import precision as prec

EPYC_AVX2 = "processor\t: 0\nvendor_id\t: AuthenticAMD\nflags\t\t: fpu sse2 avx avx2 fma\n"
SAPPHIRE = "processor\t: 0\nflags\t\t: avx2 avx512f avx512_bf16 amx_bf16 amx_tile\n"


def cpuinfo(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "cpuinfo"
    path.write_text(text)
    return path


def test_flags_are_read_from_cpuinfo(tmp_path: Path) -> None:
    flags = prec.cpu_flags(cpuinfo(tmp_path, EPYC_AVX2))
    assert {"avx", "avx2"} <= flags and "avx512_bf16" not in flags
    assert prec.cpu_flags(tmp_path / "missing") == frozenset()


def test_auto_picks_bf16_only_with_native_support(tmp_path: Path) -> None:
    avx2 = prec.cpu_flags(cpuinfo(tmp_path, EPYC_AVX2))
    amx = prec.cpu_flags(cpuinfo(tmp_path, SAPPHIRE))
    assert prec.resolve("auto", avx2) == "fp32"
    assert prec.resolve("auto", amx) == "bf16"
    assert prec.resolve("auto", frozenset({"avx512_bf16"})) == "bf16"
    assert prec.resolve("bf16", avx2) == "bf16"  # asked: as asked
    assert prec.resolve("fp32", amx) == "fp32"
    with pytest.raises(FinetuneError, match="precision"):
        prec.resolve("fp16", avx2)


def test_this_machine_resolves() -> None:
    assert prec.resolve("auto") in ("bf16", "fp32")
    assert prec.resolve("auto") == ("bf16" if prec.native_bf16() else "fp32")


def test_expected_duration_leaves_the_first_step_out() -> None:
    # first step 10 s (warm-up), then 2 s a step: 10 + 2 + 2 + 97 * 2 for 100 steps
    assert prec.expected_seconds([10.0, 2.0, 2.0], 100) == pytest.approx(208.0)
    assert prec.expected_seconds([3.0], 5) == pytest.approx(15.0)
    assert prec.expected_seconds([1.0, 2.0, 4.0], 3) == pytest.approx(7.0)
    assert prec.steady_seconds([10.0, 2.0, 3.0, 2.5]) == pytest.approx(2.5)
    with pytest.raises(FinetuneError):
        prec.expected_seconds([], 10)


def test_clock() -> None:
    assert prec.clock(45.2) == "45 s"
    assert prec.clock(750) == "12 min 30 s"
    assert prec.clock(3900) == "1 h 05 min"
