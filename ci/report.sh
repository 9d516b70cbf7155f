#!/usr/bin/env bash
# Checks the suite's report.html in headless Chromium: a small suite (two library scenes,
# two seeds) is flown, the page is loaded from disk with the network off, and the check fails
# when the page reports a script error, never finishes loading, or renders blank.
# Usage: bash ci/report.sh   (Chromium from ci/install-deps.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/landsim/target}"

CHROMIUM="$(command -v chromium || command -v chromium-browser || true)"
if [ -z "$CHROMIUM" ]; then
    echo "report check: chromium is not installed (bash ci/install-deps.sh)" >&2
    exit 1
fi
echo "== report.html in headless Chromium"
cargo build --quiet
LANDSIM="$CARGO_TARGET_DIR/debug/landsim"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/scenes"
cp scenarios/scenes/desk_edge.toml scenarios/scenes/land_10m.toml "$work/scenes/"
"$LANDSIM" suite "$work/scenes" --seeds 2 --out "$work/out" --renderer cpu >/dev/null
report="$work/out/report.html"
size=$(du -sb "$work/out" | cut -f1)
echo "report: $(stat -c %s "$report") bytes of HTML, $size bytes with the run folders"

flags=(--headless --no-sandbox --disable-gpu --no-first-run --disable-extensions
       --user-data-dir="$work/profile" --proxy-server=127.0.0.1:9 --window-size=1280,1000)
start=$(date +%s.%N)
timeout 60 "$CHROMIUM" "${flags[@]}" --virtual-time-budget=5000 --dump-dom "file://$report" \
    > "$work/dom.html" 2> "$work/chromium.log"
end=$(date +%s.%N)
echo "load + DOM dump: $(echo "$end - $start" | bc) s (Chromium start-up included)"
grep -q 'data-ready="1"' "$work/dom.html" || { echo "report check: the page did not finish loading" >&2; exit 1; }
if grep -q 'data-error=' "$work/dom.html"; then
    echo "report check: script error: $(grep -o 'data-error="[^"]*"' "$work/dom.html")" >&2
    exit 1
fi
timeout 60 "$CHROMIUM" "${flags[@]}" --screenshot="$work/shot.png" "file://$report" \
    >/dev/null 2>>"$work/chromium.log"
python3 - "$work/shot.png" <<'PY'
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, width, height = 8, b"", 0, 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        width, height, depth, colour = struct.unpack(">IIBB", body[:10])
        channels = {2: 3, 6: 4, 0: 1, 4: 2}[colour]
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw = zlib.decompress(idat)
stride = width * channels + 1
# Un-filter enough to count colours: Sub/Up/Average/Paeth rows are reconstructed.
prev = bytearray(stride - 1)
colours = set()
for y in range(height):
    f, row = raw[y * stride], bytearray(raw[y * stride + 1:(y + 1) * stride])
    for i in range(len(row)):
        a = row[i - channels] if i >= channels else 0
        b = prev[i]
        c = prev[i - channels] if i >= channels else 0
        if f == 1: row[i] = (row[i] + a) & 255
        elif f == 2: row[i] = (row[i] + b) & 255
        elif f == 3: row[i] = (row[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    if y % 4 == 0:
        for x in range(0, width, 4):
            colours.add(bytes(row[x * channels:x * channels + 3]))
    prev = row
print(f"screenshot {width}x{height}, {len(colours)} colours")
assert len(colours) > 20, "the screenshot is blank"
PY
echo "report check: ok"
