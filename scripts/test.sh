#!/usr/bin/env bash
# Runs every test of the workspace: the README's test command, and what CI runs.
# The editor's window test needs Xvfb, xwd, ImageMagick and Mesa's software Vulkan driver
# (lavapipe), the EXR test OpenEXR's own exrheader as an independent reader, and Blender's
# Python module (scripts/test-blender.sh) a few X and GL libraries; they are installed here
# (as root, from Debian's packages) when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
command -v Xvfb >/dev/null || need+=(xvfb)
command -v xwd >/dev/null || need+=(x11-apps)
[ -x /usr/bin/convert ] && /usr/bin/convert -version >/dev/null 2>&1 || need+=(imagemagick)
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers libvulkan1)
command -v exrheader >/dev/null || need+=(openexr)
# Blender's Python module (the add-on's tests) links these X and GL libraries.
for lib in libX11.so.6:libx11-6 libXrender.so.1:libxrender1 libXfixes.so.3:libxfixes3 \
           libXi.so.6:libxi6 libxkbcommon.so.0:libxkbcommon0 libSM.so.6:libsm6 libGL.so.1:libgl1; do
  { ldconfig -p 2>/dev/null || /sbin/ldconfig -p; } | grep -q "${lib%%:*}" || need+=("${lib##*:}")
done
# The Python package's tests build it into a virtual environment.
python3 -c "import venv, ensurepip" >/dev/null 2>&1 || need+=(python3 python3-venv python3-pip)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" libegl1 libgl1-mesa-dri >/dev/null
  else
    echo "scripts/test.sh: missing ${need[*]}; install them (apt-get) for the editor window and EXR tests" >&2
  fi
fi
command -v exrheader >/dev/null && export MIRAGE_REQUIRE_EXR_TOOLS=1
cargo fmt --all -- --check
# Everything with the editor and the GPU renderer (the `edit` feature), then the default
# build's own code paths.
cargo clippy --workspace --all-targets --release --all-features -- -D warnings
cargo clippy -p mirage-cli --release -- -D warnings
cargo test --workspace --release --all-features
# The default build (no editor, no GPU) for render-farm nodes, as README's first command
# builds it: it links no GUI or GPU crate, and its `edit` says so with exit code 2.
cargo build --release -p mirage-cli
# README's first command, `cargo run --release -- demo`, builds what a plain `cargo build` in
# the root builds: nothing outside the command line's own tree (no editor, no GPU stack).
cargo build --release --message-format=json 2>/dev/null > "${TMPDIR:-/tmp}/mirage-default-build.json"
cargo tree -p mirage-cli -e normal,build --prefix none --format '{p}' | awk '{print $1}' | sort -u \
  > "${TMPDIR:-/tmp}/mirage-cli-tree.txt"
python3 - "${TMPDIR:-/tmp}/mirage-default-build.json" "${TMPDIR:-/tmp}/mirage-cli-tree.txt" <<'PY'
import json, sys
def name(package_id):  # registry+…#name@1.2.3, or path+file:///…/name#0.1.0
    source, _, tail = package_id.partition("#")
    return tail.split("@")[0] if "@" in tail else source.rstrip("/").rsplit("/", 1)[-1]
built = {name(m["package_id"]) for m in map(json.loads, open(sys.argv[1]))
         if m.get("reason") == "compiler-artifact"}
tree = set(open(sys.argv[2]).read().split())
extra = sorted(built - tree)
if extra or "mirage-cli" not in built:
    sys.exit(f"scripts/test.sh: README's `cargo run --release -- demo` builds {extra} beyond mirage-cli's tree")
print(f"scripts/test.sh: the default build compiles {len(built)} crates, all in mirage-cli's tree")
PY
if cargo tree -p mirage-cli -e normal | grep -qE "(^|[^a-z_-])(eframe|egui|wgpu|winit) v"; then
  echo "scripts/test.sh: the default mirage links GUI or GPU crates" >&2
  exit 1
fi
# With only the GPU renderer (`--features gpu`) it has wgpu but still no GUI.
if cargo tree -p mirage-cli --features gpu -e normal | grep -qE "(^|[^a-z_-])(eframe|egui|winit) v"; then
  echo "scripts/test.sh: the GPU-only mirage links GUI crates" >&2
  exit 1
fi
bin="${CARGO_TARGET_DIR:-target}/release/mirage"
set +e
"$bin" edit 2>/dev/null
code=$?
set -e
if [ "$code" != 2 ]; then
  echo "scripts/test.sh: the default build's 'mirage edit' exited $code, expected 2" >&2
  exit 1
fi
"$bin" solve >/dev/null
echo "scripts/test.sh: the default build checked"
# The Python package (python/, its own cargo workspace): formatted, clippy-clean, built from
# source into a fresh virtual environment as README says (`pip install ./python`), and its
# tests run against the `mirage` just built (dask for the cluster test).
cargo fmt --manifest-path python/Cargo.toml -- --check
cargo clippy --manifest-path python/Cargo.toml --release -- -D warnings
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q ./python pytest "dask[distributed]"
MIRAGE_BIN="$bin" "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
echo "scripts/test.sh: the Python package checked"
# The Blender add-on in Blender's Python module (bpy 5.0.1), in the same venv where it can be.
MIRAGE_VENV="$venv" bash scripts/test-blender.sh
