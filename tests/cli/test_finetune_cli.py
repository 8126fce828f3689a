"""``covillm finetune local|export-gguf``: bad input is one line on stderr and exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def covillm(*args: str) -> subprocess.CompletedProcess[str]:
    code = "import sys; from covillm.cli import main; sys.argv = ['covillm', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          timeout=120)


def test_bad_precision_is_refused_before_loading(tmp_path: Path) -> None:
    r = covillm("finetune", "local", "--train", str(tmp_path / "none.jsonl"), "--precision", "fp16")
    assert r.returncode == 2
    assert "--precision must be one of auto, bf16, fp32" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_export_without_an_adapter(tmp_path: Path) -> None:
    r = covillm("finetune", "export-gguf", "--adapter", str(tmp_path / "missing"))
    assert r.returncode == 2
    assert "no readable LoRA adapter" in r.stderr and "Traceback" not in r.stderr


def test_help_lists_the_options() -> None:
    r = covillm("finetune", "local", "--help")
    assert r.returncode == 0 and "--precision" in r.stdout and "--log-every" in r.stdout
    r = covillm("finetune", "export-gguf", "--help")
    assert r.returncode == 0 and "--adapter" in r.stdout
