#!/usr/bin/env bash
# Re-makes the golden images after a deliberate change to how things look: the renderer's
# (crates/mirage-render/tests/golden/*.png) and the editor window's egui_kittest snapshot
# (crates/mirage-edit/tests/snapshots/*.png). Review the new images before committing them.
set -euo pipefail
cd "$(dirname "$0")/.."
MIRAGE_ACCEPT_GOLDEN=1 cargo test --release -p mirage-render --test renders demos_match_their_golden_images
UPDATE_SNAPSHOTS=1 cargo test --release -p mirage-edit --test editor the_editor_window_matches_its_snapshot
git status --short crates/mirage-render/tests/golden crates/mirage-edit/tests/snapshots
