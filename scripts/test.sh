#!/usr/bin/env bash
# Runs every test of the workspace: the README's test command, and what CI runs.
# Nothing outside cargo is needed yet (the trace PNG renders text with system fonts
# where present and without them elsewhere); when a test needs a system package, this
# script installs it first.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --release -- -D warnings
cargo test --workspace --release
