#!/usr/bin/env bash
# Evaluates the detector on the real recorded Kinect frames kept beside the repository in
# ../shared/realdata. A user's own clone may not have them: then say so loudly and skip.
set -euo pipefail
cd "$(dirname "$0")/.."
data="../shared/realdata"
if [ ! -d "$data" ]; then
    echo "!! ../shared/realdata is absent: SKIPPING the real-frame evaluation (only this step)."
    exit 0
fi
if ! cargo run --quiet --release -- help eval >/dev/null 2>&1; then
    echo "!! this build has no 'landsim eval' command yet: SKIPPING the real-frame evaluation."
    exit 0
fi
cargo run --quiet --release -- eval "$data" --out "${CARGO_TARGET_DIR:-target}/realdata-eval" --check
