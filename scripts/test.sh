#!/usr/bin/env bash
# Runs every test of the workspace: the README's test command, and what CI runs.
# The editor's window test needs Xvfb, xwd, ImageMagick and Mesa's software Vulkan driver
# (lavapipe); they are installed here (as root, from Debian's packages) when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
need=()
command -v Xvfb >/dev/null || need+=(xvfb)
command -v xwd >/dev/null || need+=(x11-apps)
[ -x /usr/bin/convert ] && /usr/bin/convert -version >/dev/null 2>&1 || need+=(imagemagick)
ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1 || need+=(mesa-vulkan-drivers libvulkan1)
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" libegl1 libgl1-mesa-dri >/dev/null
  else
    echo "scripts/test.sh: missing ${need[*]}; install them (apt-get) for the editor window test" >&2
  fi
fi
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
