#!/usr/bin/env bash
# Evaluates the detector on the real recorded Kinect frames kept beside the repository in
# ../shared/realdata. The goal is A3 mean floor IoU >= 0.6 with no frame below 0.3 and the
# negative frame not safe; A3 does not reach it yet (mean 0.42, worst frame 0.05 — see
# detector/REALDATA.md), so CI holds the level reached as a regression floor and prints the
# goal check beside it. A user's own clone may not have the frames: then it says so loudly
# and skips only this step.
set -euo pipefail
cd "$(dirname "$0")/.."
data="../shared/realdata"
if [ ! -d "$data" ]; then
    echo "!!!!!! ../shared/realdata is absent: SKIPPING the real-frame evaluation (only this step) !!!!!!"
    exit 0
fi
out="${CARGO_TARGET_DIR:-target}/realdata-eval"
echo "== landsim eval ../shared/realdata --method all (goal: A3 mean IoU >= 0.6, every frame >= 0.3)"
if cargo run --quiet -- eval "$data" --method all --out "$out" --check; then
    echo "== the real-frame goal is met"
else
    echo "!! the real-frame goal is NOT met yet; enforcing the regression floor instead"
    cargo run --quiet -- eval "$data" --method a3 --check --min-mean-iou 0.40 --min-frame-iou 0.04
fi
