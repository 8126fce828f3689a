#!/usr/bin/env bash
# Rebuild llama-cpp-python from source for this CPU family.
#
# The default build enables -march=native paths (AMX on recent Xeons) that crash at the first
# decode on some hosts; GGML_NATIVE=OFF builds portable kernels. Never reuse a cached wheel.
#
# Usage: scripts/build-llama.sh [VENV]   (default: .venv next to this repository)
set -euo pipefail

VERSION="0.3.36"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${1:-$here/.venv}"
py="$venv/bin/python"

if [[ ! -x "$py" ]]; then
    echo "build-llama.sh: no python at $py" >&2
    exit 2
fi

# 1. the server extra's dependencies (uvicorn, fastapi, sse-starlette, starlette-context,
#    pydantic-settings); the package itself is rebuilt in step 2.
"$py" -m pip install "llama-cpp-python[server]==${VERSION}"
# 2. the portable source build, replacing whatever wheel is installed.
CMAKE_ARGS="-DGGML_NATIVE=OFF" "$py" -m pip install --no-cache-dir --force-reinstall --no-deps \
    "llama-cpp-python[server]==${VERSION}"

"$py" - <<'PY'
import llama_cpp
print("llama_cpp", llama_cpp.__version__, "built")
PY
