#!/usr/bin/env bash
# Set up what CoViLLM needs on a fresh Debian/Ubuntu machine: system libraries (libusb for
# pyrealsense2, EGL/Mesa for headless MuJoCo rendering), a Python 3.11 virtual environment in .venv
# with pinned packages, and covillm itself in editable mode. Safe to run again: it skips what is
# already in place.
#
#   scripts/setup.sh                 core: the demo, the console, the tests' tools (requirements.lock)
#   scripts/setup.sh --extras llm    + the local LLM planner (requirements-llm.lock; llama.cpp is
#                                      built for this CPU, a few minutes)
#   scripts/setup.sh --extras finetune   + local LoRA fine-tuning (requirements-finetune.lock: torch,
#                                      transformers, peft; about 1 GB)
#   scripts/setup.sh --extras ray    + Ray, for bench sweeps on a cluster (requirements-ray.lock)
#   scripts/setup.sh --all           core + llm + finetune + ray + Debian's chromium for the browser tests
set -euo pipefail
cd "$(dirname "$0")/.."
extras=()
browser=0
while [ $# -gt 0 ]; do
  case "$1" in
    --extras) IFS=, read -r -a more <<< "${2:?--extras needs a list, e.g. llm,finetune}"; extras+=("${more[@]}"); shift 2 ;;
    --all) extras+=(llm finetune ray); browser=1; shift ;;
    -h|--help) sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "[setup] unknown argument: $1 (see scripts/setup.sh --help)" >&2; exit 2 ;;
  esac
done
for e in "${extras[@]}"; do
  [ -f "requirements-$e.lock" ] || { echo "[setup] unknown extra: $e (llm, finetune, ray)" >&2; exit 2; }
done
ROOT=$(pwd)
VENV="$ROOT/.venv"
STAMP="$VENV/.covillm-setup"
say() { printf '\033[1m[setup]\033[0m %s\n' "$*"; }

# --- system packages ---------------------------------------------------------------------------
need_apt=()
ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0' || need_apt+=(libusb-1.0-0)
ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1' || need_apt+=(libegl1 libgl1)
ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa' || need_apt+=(libegl-mesa0)
if [ "$browser" = 1 ]; then  # the end-to-end console tests drive Debian's chromium (never a downloaded one)
  [ -x /usr/bin/chromium ] || need_apt+=(chromium)
  [ -x /usr/bin/chromedriver ] || need_apt+=(chromium-driver)
fi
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

locks=(requirements.lock)
for e in "${extras[@]}"; do locks+=("requirements-$e.lock"); done
# the stamp keeps one "hash lock" line per installed lock (the hash covers the lock, pyproject.toml
# and this script), so a plain run after --all finds everything in place
lock_hash() { cat "$1" pyproject.toml scripts/setup.sh | sha256sum | cut -d' ' -f1; }
missing=0
for lock in "${locks[@]}"; do
  grep -qx "$(lock_hash "$lock") $lock" "$STAMP" 2>/dev/null || missing=1
done
if [ "$missing" = 0 ] && [ -x "$VENV/bin/covillm" ]; then
  say "environment up to date ($VENV: ${locks[*]})"
  exit 0
fi

[ -x "$VENV/bin/python" ] || { say "creating $VENV"; "$PY" -m venv "$VENV"; }
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check -q)
say "installing pinned packages (${locks[*]})"
cat "${locks[@]}" | grep -v -i '^llama[-_]cpp[-_]python' > "$VENV/requirements.install.txt"
"${PIP[@]}" install -r "$VENV/requirements.install.txt"

# llama-cpp-python ships as source; the default build uses -march=native features that crash on
# some CPUs (AMX), so build it portable, and never from a cached wheel of a default build.
if printf '%s\n' "${extras[@]}" | grep -qx llm; then
  llama_version=$(grep -i '^llama[-_]cpp[-_]python==' requirements-llm.lock | cut -d= -f3)
  if ! "$VENV/bin/python" -c "import llama_cpp, sys; sys.exit(llama_cpp.__version__ != '$llama_version')" 2>/dev/null \
     || [ ! -f "$VENV/.llama-portable" ]; then
    say "building llama-cpp-python $llama_version (portable CPU build, a few minutes)"
    CMAKE_ARGS="-DGGML_NATIVE=OFF" "${PIP[@]}" install --no-cache-dir --force-reinstall --no-deps \
      "llama-cpp-python==$llama_version"
    touch "$VENV/.llama-portable"
  fi
fi

say "installing covillm (editable)"
"${PIP[@]}" install --no-deps --no-build-isolation -e . 2>/dev/null || "${PIP[@]}" install --no-deps -e .
kept=$(grep -v -F -f <(printf ' %s\n' "${locks[@]}") "$STAMP" 2>/dev/null || true)
{ [ -n "$kept" ] && echo "$kept"; for lock in "${locks[@]}"; do echo "$(lock_hash "$lock") $lock"; done; } > "$STAMP"
say "done: activate with 'source .venv/bin/activate', then try 'covillm --help'"
