#!/usr/bin/env bash
# Re-renders the renderer's golden images (crates/mirage-render/tests/golden/*.png) after a
# deliberate change to how scenes look; review the new images before committing them.
set -euo pipefail
cd "$(dirname "$0")/.."
MIRAGE_ACCEPT_GOLDEN=1 cargo test --release -p mirage-render --test render demos_match_their_golden_images
git status --short crates/mirage-render/tests/golden
