#!/usr/bin/env bash
# Re-makes README's pictures (docs/images/*.png, 480×270) from the demos with the built
# `mirage` (MIRAGE_BIN, else target/release/mirage). Look at them before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
m="${MIRAGE_BIN:-${CARGO_TARGET_DIR:-target}/release/mirage}"
size=(--width 480 --height 270)
"$m" render builtin:sunset --solve "${size[@]}" --out docs/images/sunset.png
"$m" render builtin:sunset --camera wide --solve "${size[@]}" --out docs/images/sunset-wide.png
"$m" render builtin:road --solve "${size[@]}" --out docs/images/road.png
"$m" render examples/liner.toml --straight --out docs/images/liner.png
"$m" render examples/cycles-compare.toml --straight "${size[@]}" --out docs/images/car.png
