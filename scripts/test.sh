#!/usr/bin/env bash
# Install everything (scripts/setup.sh --all: the LLM and fine-tuning extras, and Debian's chromium +
# chromium-driver for the console's browser tests), then run lint, type checks and the whole test
# suite. Extra arguments go to pytest, e.g. scripts/test.sh -k localize
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --all
export MUJOCO_GL=egl PYOPENGL_PLATFORM=egl
echo "[test] ruff"; .venv/bin/ruff check src tests bench
echo "[test] mypy"; .venv/bin/mypy
echo "[test] pytest"
.venv/bin/python -m pytest -q -ra --durations=15 "$@"
