#!/usr/bin/env bash
# The interactive value-map page (hopnav export --out map.html) in headless Chromium (WebGL
# through SwiftShader), from a file:// URL with every host name unresolvable (no network): the
# page's own scripted check (#selftest) reports what it loaded — face count, fields, rings, paths —
# whether the WebGL canvas's own pixels vary and change when the field is switched, whether a click
# finds a facet, and every error it logged. Also a simplified page (--page-faces) and bad input.
# Usage: web_page.sh HOPNAV PYTHON [CHROMIUM]
set -euo pipefail
hopnav=$1 python=$2 chromium=${3:-$(command -v chromium || true)}
if [[ -z $chromium || ! -x $chromium ]]; then
  echo "chromium not found (Debian package chromium; scripts/install_deps.sh installs it)"
  exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$hopnav" generate --kind contact-binary --faces 1280 --seed 3 --out "$dir/body.obj" 2>/dev/null
"$hopnav" preprocess "$dir/body.obj" --units m --density 1900 --period-hours 12 --eigenfunctions 16 --out "$dir/body.h5" 2>/dev/null
# Sites at two vertices of the generated body (OBJ "v x y z" lines 50 and 500).
read -r sx sy sz < <(awk '$1 == "v" { if (++n == 50) { print $2, $3, $4; exit } }' "$dir/body.obj")
read -r gx gy gz < <(awk '$1 == "v" { if (++n == 500) { print $2, $3, $4; exit } }' "$dir/body.obj")
cat > "$dir/s.toml" <<TOML
[scenarios.page]
start_m = [$sx, $sy, $sz]
goals = [{ centre_m = [$gx, $gy, $gz], radius_m = 25.0 }]
features = "geodesic-sites+slope"
TOML
"$hopnav" sample "$dir/body.h5" --n 3000 --seed 1 --out "$dir/samples.h5" --quiet 2>/dev/null
"$hopnav" train "$dir/body.h5" "$dir/samples.h5" --scenario "$dir/s.toml:page" --validation-runs 0 --learners robust --ridge 0.01 \
  --quiet --out "$dir/policy.h5" > /dev/null 2>&1
"$hopnav" simulate "$dir/body.obj" --units m --density 1900 --period-hours 12 --from "$sx,$sy,$sz" --hop 45,0.05 --runs 3 \
  --out "$dir/paths.csv" > /dev/null 2>&1
"$hopnav" export "$dir/body.h5" --policy "$dir/policy.h5" --sites "$dir/s.toml:page" --paths "$dir/paths.csv" --out "$dir/map.html" 2> "$dir/export.log"
grep -q "map.html: 1280 faces, 8 fields, 2 rings, 3 paths" "$dir/export.log" || { cat "$dir/export.log"; exit 1; }
! grep -qE '<script[^>]+src=|<link[^>]+href=' "$dir/map.html"  # nothing fetched at view time
"$hopnav" export "$dir/body.h5" --page-faces 500 --out "$dir/small.html" 2> "$dir/small.log"
grep -q "small.html: [0-9]* faces (simplified from 1280), 3 fields" "$dir/small.log" || { cat "$dir/small.log"; exit 1; }

selftest() {  # page → the JSON its #selftest left in the DOM
  timeout 120 "$chromium" --headless=new --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader --disable-extensions \
    --host-resolver-rules="MAP * ~NOTFOUND" --window-size=900,700 --virtual-time-budget=30000 --user-data-dir="$dir/profile" \
    --dump-dom "file://$1#selftest" 2> "$dir/chromium.log" > "$dir/dom.html" || { tail -20 "$dir/chromium.log"; exit 1; }
  "$python" - "$dir/dom.html" <<'PY'
import html, re, sys
m = re.search(r'<pre id="selftest"[^>]*>(.*?)</pre>', open(sys.argv[1], encoding="utf-8").read(), re.S)
assert m and m.group(1).strip(), "the page's self-test did not run (no JSON in <pre id=selftest>)"
print(html.unescape(m.group(1)))
PY
}
selftest "$dir/map.html" > "$dir/full.json"
selftest "$dir/small.html" > "$dir/small.json"
"$python" - "$dir/full.json" "$dir/small.json" <<'PY'
import json, sys
full, small = (json.load(open(p)) for p in sys.argv[1:3])
print("full page:", {k: v for k, v in full.items() if k != "clicked_text"})
print("simplified page:", {k: v for k, v in small.items() if k != "clicked_text"})
assert full["errors"] == [] and small["errors"] == [], (full["errors"], small["errors"])
assert full["faces"] == 1280 and full["fields"] == ["value", "time", "action", "psi", "speed", "slope", "geopotential", "roughness"]
assert full["rings"] == 2 and full["paths"] == 3
# The WebGL canvas's own pixels: a shaded, coloured surface (many colours in every field, a
# thousand and more where the field varies), and switching the field recolours a large part of it
# (of the 900 x 557 canvas, the body covers about a third); every switch took (selector and label).
canvas = full["canvas"][0] * full["canvas"][1]
assert min(full["distinct_colours"]) > 20 and max(full["distinct_colours"]) > 1000, full["distinct_colours"]
assert max(full["changed_pixels"]) > 0.05 * canvas, full["changed_pixels"]
assert all(full["switched"]) and len(full["switched"]) == 8
assert full["clicked_face"] >= 0 and "value V = max_a Q" in full["clicked_text"] and "slope [deg]" in full["clicked_text"]
assert 300 <= small["faces"] <= 700 and small["fields"] == ["slope", "geopotential", "roughness"] and all(small["switched"])
assert max(small["distinct_colours"]) > 1000 and max(small["changed_pixels"]) > 0.05 * canvas
print("value-map page in headless Chromium: ok")
PY
# Bad input: one line, non-zero exit, no output written.
if "$hopnav" export "$dir/body.h5" --sites "$dir/s.toml:page" --out "$dir/x.glb" 2> "$dir/err.txt"; then exit 1; fi
grep -q "^hopnav: error: --sites" "$dir/err.txt"
if "$hopnav" export "$dir/body.h5" --paths "$dir/missing.csv" --out "$dir/x.html" 2> "$dir/err.txt"; then exit 1; fi
grep -q "missing.csv" "$dir/err.txt" && [[ ! -e $dir/x.html ]]
echo "ok"
