#!/usr/bin/env bash
# Install what the demo needs (scripts/setup.sh: the core packages only, no torch, no llama.cpp),
# then run the collaborative assembly demo in the
# MuJoCo twin: Case 3 Product 1 of the paper (four parts) by default. Arguments go to
# `covillm demo`, e.g. scripts/demo.sh --case 2 --product 3 --seed 7, or --interactive.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export MUJOCO_GL="${MUJOCO_GL:-egl}"
exec .venv/bin/covillm demo "$@"
