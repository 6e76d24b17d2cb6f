#!/usr/bin/env bash
# Looks at a report as a person would: opens REPORT_DIR/index.html in headless Chromium, takes a
# screenshot, and checks that the page is self-contained and that the screenshot is not blank.
# usage: scripts/check_report.sh REPORT_DIR|index.html [SCREENSHOT.png] [WIDTHxHEIGHT]
set -euo pipefail

if [ $# -lt 1 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  echo "usage: $0 REPORT_DIR|index.html [SCREENSHOT.png] [WIDTHxHEIGHT (default 1400x2400)]" >&2
  exit 2
fi
html="$1"
[ -d "$html" ] && html="$html/index.html"
[ -f "$html" ] || { echo "check_report: no such file: $html" >&2; exit 1; }
html="$(cd "$(dirname "$html")" && pwd)/$(basename "$html")"
shot="${2:-$(dirname "$html")/screenshot.png}"
size="${3:-1400x2400}"

browser=""
for b in chromium chromium-browser google-chrome; do
  if command -v "$b" >/dev/null; then browser="$b"; break; fi
done
if [ -z "$browser" ]; then
  echo "check_report: no chromium found (scripts/install-deps.sh installs Debian's chromium)" >&2
  exit 1
fi

# the page itself: inline plots and stills, nothing fetched from elsewhere
# grep exits 1 on no match: count with || true so that zero is a count, not a failure
svgs=$({ grep -o '<svg' "$html" || true; } | wc -l)
imgs=$({ grep -o '<img src="data:image/png;base64,' "$html" || true; } | wc -l)
external=$({ grep -Eo '(src|href)="(https?:|//)[^"]*' "$html" || true; } | wc -l)
echo "check_report: $html: $(wc -c <"$html") bytes, $svgs inline SVG plots, $imgs inline PNG stills, $external external references"
if [ "$external" -ne 0 ]; then
  echo "check_report: FAILED: the report refers to external files" >&2
  exit 1
fi

rm -f "$shot"
# root has no user namespace sandbox in containers; the page is a local file we wrote
timeout 180 "$browser" --headless --no-sandbox --disable-gpu --hide-scrollbars \
  --window-size="${size/x/,}" --screenshot="$shot" "file://$html" >/dev/null 2>&1 || true
if [ ! -s "$shot" ]; then
  echo "check_report: FAILED: $browser wrote no screenshot" >&2
  exit 1
fi

# the screenshot: a decodable PNG of the requested size, not one colour, with content on it
python3 - "$shot" "$size" <<'EOF'
import struct, sys, zlib

path, size = sys.argv[1], sys.argv[2]
want_w, want_h = (int(v) for v in size.split("x"))
data = open(path, "rb").read()
if data[:8] != b"\x89PNG\r\n\x1a\n":
    sys.exit(f"check_report: FAILED: {path} is not a PNG")
pos, idat, width, height, depth, colour = 8, b"", 0, 0, 0, 0
while pos < len(data):
    length, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + length]
    if kind == b"IHDR":
        width, height, depth, colour = struct.unpack(">IIBB", body[:10])
    elif kind == b"IDAT":
        idat += body
    pos += 12 + length
channels = {2: 3, 6: 4}.get(colour)
if depth != 8 or channels is None:
    sys.exit(f"check_report: FAILED: unexpected PNG format (depth {depth}, colour type {colour})")
raw = zlib.decompress(idat)
stride = width * channels
rows, prev, i = [], bytearray(stride), 0
for _ in range(height):
    kind, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
    i += 1 + stride
    for x in range(stride):
        a = line[x - channels] if x >= channels else 0
        b = prev[x]
        c = prev[x - channels] if x >= channels else 0
        if kind == 1: line[x] = (line[x] + a) & 255
        elif kind == 2: line[x] = (line[x] + b) & 255
        elif kind == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif kind == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(bytes(line))
    prev = line
colours, ink, total = set(), 0, 0
for y in range(0, height, 2):
    row = rows[y]
    for x in range(0, width, 2):
        px = row[x * channels:x * channels + 3]
        colours.add(px)
        total += 1
        if sum(px) < 600:  # darker than near-white: text, lines, plots, stills
            ink += 1
orange = sum(1 for c in colours if c[0] > 180 and c[0] - c[2] > 100)
print(f"check_report: {path}: {len(data)} bytes, {width} x {height} px, {len(colours)} colours, "
      f"{100 * ink / total:.1f} % non-white, {orange} orange shades")
problems = []
if (width, height) != (want_w, want_h): problems.append(f"size is not {want_w} x {want_h}")
if len(data) < 20000: problems.append("file under 20 kB")
if len(colours) < 50: problems.append("fewer than 50 colours (blank or flat page)")
if ink < 0.02 * total: problems.append("under 2 % of the page has content")
if problems:
    sys.exit("check_report: FAILED: " + "; ".join(problems))
print("check_report: OK")
EOF
