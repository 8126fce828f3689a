#!/usr/bin/env bash
# Set up everything CoViLLM needs on a fresh Debian/Ubuntu machine: system libraries (libusb for
# pyrealsense2, EGL/Mesa for headless MuJoCo rendering), a Python 3.11 virtual environment in .venv
# with the pinned packages of requirements.lock, llama-cpp-python built for this CPU, and covillm
# itself in editable mode. Safe to run again: it skips what is already in place.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
VENV="$ROOT/.venv"
STAMP="$VENV/.covillm-setup"
say() { printf '\033[1m[setup]\033[0m %s\n' "$*"; }

# --- system packages ---------------------------------------------------------------------------
need_apt=()
ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0' || need_apt+=(libusb-1.0-0)
ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' || need_apt+=(libegl1 libgl1)
ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa' || need_apt+=(libegl-mesa0)
if [ ${#need_apt[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  say "installing system packages: ${need_apt[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

# --- Python ------------------------------------------------------------------------------------
PY=""
for cand in python3.11 python3; do
  if command -v "$cand" >/dev/null && "$cand" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    PY=$(command -v "$cand"); break
  fi
done
if [ -z "$PY" ]; then
  echo "[setup] CoViLLM needs Python 3.11 (python3.11 not found)" >&2
  exit 1
fi

want=$(cat requirements.lock pyproject.toml scripts/setup.sh | sha256sum | cut -d' ' -f1)
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ] && [ -x "$VENV/bin/covillm" ]; then
  say "environment up to date ($VENV)"
  exit 0
fi

[ -x "$VENV/bin/python" ] || { say "creating $VENV"; "$PY" -m venv "$VENV"; }
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check -q)
say "installing pinned packages (requirements.lock)"
grep -v -i '^llama[-_]cpp[-_]python' requirements.lock > "$VENV/requirements.nollama.txt"
"${PIP[@]}" install -r "$VENV/requirements.nollama.txt"

# llama-cpp-python ships as source; the default build uses -march=native features that crash on
# some CPUs (AMX), so build it portable, and never from a cached wheel of a default build.
llama_version=$(grep -i '^llama[-_]cpp[-_]python==' requirements.lock | cut -d= -f3)
if ! "$VENV/bin/python" -c "import llama_cpp, sys; sys.exit(llama_cpp.__version__ != '$llama_version')" 2>/dev/null \
   || [ ! -f "$VENV/.llama-portable" ]; then
  say "building llama-cpp-python $llama_version (portable CPU build, a few minutes)"
  CMAKE_ARGS="-DGGML_NATIVE=OFF" "${PIP[@]}" install --no-cache-dir --force-reinstall --no-deps \
    "llama-cpp-python==$llama_version"
  touch "$VENV/.llama-portable"
fi

say "installing covillm (editable)"
"${PIP[@]}" install --no-deps --no-build-isolation -e . 2>/dev/null || "${PIP[@]}" install --no-deps -e .
echo "$want" > "$STAMP"
say "done: activate with 'source .venv/bin/activate', then try 'covillm --help'"
