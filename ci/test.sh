#!/usr/bin/env bash
# The whole check, as CI runs it on a fresh machine: install what is missing, then
# format, lint, and run every test. Usage: bash ci/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

# Keep repeated runs on the same machine warm: build outside the clone unless told otherwise.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/landsim/target}"
export CARGO_TERM_COLOR="${CARGO_TERM_COLOR:-never}"

bash ci/install-deps.sh

echo "== cargo fmt --check"
cargo fmt --all -- --check

echo "== cargo clippy"
cargo clippy --workspace --all-targets -- -D warnings

echo "== cargo test"
cargo test --workspace --no-fail-fast

bash ci/realdata.sh

bash ci/report.sh
