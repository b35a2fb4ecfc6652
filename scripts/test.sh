#!/usr/bin/env bash
# Runs every test of the workspace: the README's test command, and what CI runs.
# The editor's window test needs Xvfb, xwd, ImageMagick and Mesa's software Vulkan driver
# (lavapipe), and the EXR test OpenEXR's own exrheader as an independent reader; they are
# installed here (as root, from Debian's packages) when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
command -v Xvfb >/dev/null || need+=(xvfb)
command -v xwd >/dev/null || need+=(x11-apps)
[ -x /usr/bin/convert ] && /usr/bin/convert -version >/dev/null 2>&1 || need+=(imagemagick)
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers libvulkan1)
command -v exrheader >/dev/null || need+=(openexr)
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
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
# The headless build (no editor) for render-farm nodes: it builds, links no GUI or GPU crate,
# and its `edit` says so with exit code 2.
headless="${CARGO_TARGET_DIR:-target}/headless"
cargo build --release -p mirage-cli --no-default-features --target-dir "$headless"
if cargo tree -p mirage-cli --no-default-features -e normal | grep -qE "(^|[^a-z_-])(eframe|egui|wgpu|winit) v"; then
  echo "scripts/test.sh: the headless mirage links GUI or GPU crates" >&2
  exit 1
fi
# With only the GPU renderer (`--features gpu`) it has wgpu but still no GUI.
if cargo tree -p mirage-cli --no-default-features --features gpu -e normal | grep -qE "(^|[^a-z_-])(eframe|egui|winit) v"; then
  echo "scripts/test.sh: the GPU-only mirage links GUI crates" >&2
  exit 1
fi
set +e
"$headless/release/mirage" edit 2>/dev/null
code=$?
set -e
if [ "$code" != 2 ]; then
  echo "scripts/test.sh: headless 'mirage edit' exited $code, expected 2" >&2
  exit 1
fi
"$headless/release/mirage" solve >/dev/null
echo "scripts/test.sh: headless build checked"
