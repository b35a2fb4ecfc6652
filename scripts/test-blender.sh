#!/usr/bin/env bash
# The Blender add-on's tests, headless in Blender's Python module: a CPython 3.11 venv with
# bpy 5.0.1, numpy and pytest, the mirage package built into it from ./python (or the venv
# given as MIRAGE_VENV where it is CPython 3.11 and has it), then pytest over blender/tests (the
# `mirage` binary built for the Cycles comparison). Prints its own time.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
py=$(command -v python3.11 || true)
if [[ -z "$py" ]]; then
  echo "test-blender: bpy 5.0.1 needs CPython 3.11 (python3.11 not found)" >&2
  exit 1
fi
is311() { [[ "$("$1/bin/python" -c 'import sys; print(sys.version_info[:2] == (3, 11))')" == True ]]; }
if [[ -n "${MIRAGE_VENV:-}" ]] && is311 "$MIRAGE_VENV"; then
  venv="$MIRAGE_VENV"
else
  venv="$(mktemp -d)/venv"
  "$py" -m venv "$venv"
  "$venv/bin/pip" install -q ./python
fi
"$venv/bin/pip" install -q "bpy==5.0.1" numpy pytest
# The Cycles comparison runs the `mirage` binary beside Blender.
cargo build --release -q -p mirage-cli
export MIRAGE_BIN="${MIRAGE_BIN:-${CARGO_TARGET_DIR:-target}/release/mirage}"
"$venv/bin/python" -m pytest -q -p no:cacheprovider blender/tests
echo "test-blender: $(( $(date +%s) - start )) s"
