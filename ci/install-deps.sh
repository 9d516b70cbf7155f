#!/usr/bin/env bash
# Installs what the tests need when it is missing: the Vulkan software adapter (lavapipe) for
# the wgpu depth renderer, Chromium for the report check, the ground-station clients the
# MAVLink tests fly with (pymavlink, MAVSDK's `mavsdk` — the native core, no server binary —
# and MAVProxy), Python's mcap package for the replay test (tests/mcap_replay.rs), Zenoh's
# Python binding with numpy and python/'s landsim_client for the camera link, and the Rust
# components used by the checks. Safe to run repeatedly.
set -euo pipefail

need_apt=()
[ -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || [ -n "$(ls /usr/share/vulkan/icd.d/lvp_icd*.json 2>/dev/null)" ] || need_apt+=(mesa-vulkan-drivers)
ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1' || need_apt+=(libvulkan1)
# Headless Chromium checks report.html (ci/report.sh).
command -v chromium >/dev/null 2>&1 || need_apt+=(chromium)
command -v bc >/dev/null 2>&1 || need_apt+=(bc)
if [ ${#need_apt[@]} -gt 0 ]; then
    echo "== installing ${need_apt[*]}"
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi

# python module -> pip package
for pair in pymavlink:pymavlink mavsdk:mavsdk MAVProxy:MAVProxy; do
    module=${pair%%:*}
    package=${pair##*:}
    if ! python3 -c "import $module" 2>/dev/null; then
        echo "== installing $package"
        python3 -m pip install --quiet "$package"
    fi
done

if ! python3 -c 'import mcap.reader' 2>/dev/null; then
    echo "== installing mcap (Python)"
    python3 -m pip install --quiet mcap
fi

# The camera link's Python side (tests/camera_link.rs): Zenoh's Python binding pinned to the
# Rust crate's release, numpy, and the project's own client package from python/.
if ! python3 -c 'import sys, importlib.metadata as m; import zenoh; sys.exit(m.version("eclipse-zenoh") != "1.10.2")' 2>/dev/null; then
    echo "== installing eclipse-zenoh 1.10.2"
    python3 -m pip install --quiet "eclipse-zenoh==1.10.2"
fi
if ! python3 -c 'import numpy' 2>/dev/null; then
    echo "== installing numpy"
    python3 -m pip install --quiet numpy
fi
client_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/python"
installed=$(python3 -c 'import landsim_client, os; print(os.path.realpath(landsim_client.__file__))' 2>/dev/null || true)
if [ -z "$installed" ] || ! cmp -s "$installed" "$client_dir/landsim_client/__init__.py"; then
    echo "== installing landsim_client (python/)"
    python3 -m pip install --quiet "$client_dir"
    rm -rf "$client_dir/build" "$client_dir"/*.egg-info
fi

for component in rustfmt clippy; do
    if ! rustup component list --installed 2>/dev/null | grep -q "^$component"; then
        rustup component add "$component"
    fi
done
