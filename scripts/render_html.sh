#!/usr/bin/env bash
# Renders the `recommend --html` report of problems/upper-stage-1500kg.json with headless
# Chromium to docs/report.png and checks that the page is not blank.
#
# Not part of .ci/run (CI has only the Rust toolchain): it installs Debian's chromium (and
# a font) with apt-get when missing, so it needs root and Debian's package archive.
#
# Usage: scripts/render_html.sh [OUT.png]   (default docs/report.png)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-docs/report.png}"

if ! command -v chromium >/dev/null 2>&1; then
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
fi
# A font with the report's symbols (γ, ζ, ω, ≤, −, …); chromium alone may bring none.
if ! fc-list 2>/dev/null | grep -qi dejavu; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y fonts-dejavu-core
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
html="$work/report.html"

cargo build --release --quiet
./target/release/vmitune recommend --problem problems/upper-stage-1500kg.json \
    --grid 12 --samples 100 --quiet --html "$html" >/dev/null

# The page must be self-contained: no URL but the SVG namespace.
if grep -o 'https\?://[^"]*' "$html" | grep -v '^http://www.w3.org/2000/svg$' | grep -q .; then
    echo "render_html: the report refers to something outside itself" >&2
    exit 1
fi

mkdir -p "$(dirname "$out")"
rm -f "$out"
chromium --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run \
    --user-data-dir="$work/profile" --hide-scrollbars \
    --screenshot="$out" --window-size=1200,2400 "file://$html" 2>"$work/chromium.log" || {
    cat "$work/chromium.log" >&2
    exit 1
}

python3 - "$out" <<'PY'
import sys, zlib, struct

path = sys.argv[1]
data = open(path, "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, w, h, ct = 8, b"", 0, 0, 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, ct = struct.unpack(">IIBB", body[:10])
        assert depth == 8, "unexpected bit depth"
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
bpp = {2: 3, 6: 4}.get(ct)
assert bpp, f"unexpected colour type {ct}"
raw = zlib.decompress(idat)
stride = w * bpp
prev = bytearray(stride)
colours = set()
for y in range(h):
    f = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if f == 1:
            line[i] = (line[i] + a) & 255
        elif f == 2:
            line[i] = (line[i] + b) & 255
        elif f == 3:
            line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    if y % 4 == 0:
        for x in range(0, w, 2):
            colours.add(bytes(line[x * bpp:x * bpp + 3]))
    prev = line
print(f"render_html: {path}: {w}x{h}, {len(colours)} distinct colours (sampled)")
assert w >= 1000 and h >= 2000, "screenshot too small"
assert len(colours) > 10, "the page looks blank"
PY
echo "render_html: wrote $out"
