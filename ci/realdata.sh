#!/usr/bin/env bash
# Evaluates the detector on the real recorded Kinect frames kept beside the repository in
# ../shared/realdata and fails below the targets: the forward-view model (method `forward`)
# mean floor IoU >= 0.6, no frame below 0.3, the negative frame not safe (see detector/REALDATA.md). A user's own clone may not
# have the frames: then it says so loudly and skips only this step.
set -euo pipefail
cd "$(dirname "$0")/.."
data="../shared/realdata"
if [ ! -d "$data" ]; then
    echo "!!!!!! ../shared/realdata is absent: SKIPPING the real-frame evaluation (only this step) !!!!!!"
    exit 0
fi
out="${CARGO_TARGET_DIR:-target}/realdata-eval"
echo "== landsim eval ../shared/realdata --method all --check (forward: mean IoU >= 0.6, every frame >= 0.3, negative not safe)"
cargo run --quiet -- eval "$data" --method all --out "$out" --check
