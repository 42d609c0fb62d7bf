#!/usr/bin/env bash
# How fast hv serve shows a view (docs/PERFORMANCE.md, "hv serve"): a store as hv demo
# makes it (4 cameras, 320 x 240, 24 frames), views at 640 x 480 through cam0 and through
# a virtual camera, each frame once cold and then warm, and a drag (the same frame, a new
# virtual camera each time); side by side, the same view by `hv run` of a one-frame job
# (what a user had before: a process, the store opened, the frame read, rendered, written).
#   bench/serve_views.sh [BUILD_DIR]    (needs curl)
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
hv="$build/hv"
work=$(mktemp -d /tmp/hv-serve-bench-XXXXXX)
trap 'kill $pid 2>/dev/null || true; rm -rf "$work"' EXIT
cd "$work"
"$hv" synth -q capture
"$hv" ingest -q capture/capture.toml store
"$hv" serve store --mem 1G > serve.log 2>&1 & pid=$!
for _ in $(seq 100); do grep -q token= serve.log && break; sleep 0.1; done
url=$(grep -o 'http://[^ ]*' serve.log); base=${url%%/\?*}; token=${url##*token=}
view() {  # frame, view JSON[, extra JSON members] -> "server_ms client_ms"
  local t0 t1 ms
  t0=$(date +%s%N)
  ms=$(curl -s -D - -o /dev/null -H "X-HV-Token: $token" -X POST \
    -d "{\"frame\":$1,\"view\":$2${3:+,$3}}" "$base/api/view" | tr -d '\r' | awk -F': ' '/X-HV-Render-Ms/{print $2}')
  t1=$(date +%s%N)
  echo "$ms $(( (t1 - t0) / 1000000 ))"
}
median() { sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
cam='{"camera":"cam0","width":640,"height":480}'
virt() {  # a virtual camera at angle $1 degrees about the room's centre ($2: size scale, 1)
  python3 - "$1" "${2:-1}" <<'PY'
import json, math, sys
s = float(sys.argv[2]); w, h = round(640 * s), round(480 * s)
a = math.radians(float(sys.argv[1])); eye = [3.5 * math.sin(a), 1.8, -1 + 3.5 * math.cos(a)]; tgt = [0, 1, -1]
f = [t - e for t, e in zip(tgt, eye)]; n = math.sqrt(sum(x * x for x in f)); f = [x / n for x in f]
r = [f[1] * 0 - f[2] * 1, f[2] * 0 - f[0] * 0, f[0] * 1 - f[1] * 0]; n = math.sqrt(sum(x * x for x in r)); r = [x / n for x in r]
d = [f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]]
rt = [] 
for row in (r, d, f): rt += row + [-sum(x * e for x, e in zip(row, eye))]
fp = (w / 2) / math.tan(math.radians(30))
print(json.dumps({"K": [fp, 0, (w - 1) / 2, 0, fp, (h - 1) / 2, 0, 0, 1], "world_to_camera": rt, "width": w, "height": h}))
PY
}
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(date -u +%F)"
for name in cam0 virtual; do
  for pass in cold warm; do
    : > times
    for f in $(seq 0 23); do
      if [ $name = cam0 ]; then view "$f" "$cam" >> times; else view "$f" "$(virt 20)" >> times; fi
    done
    echo "scrub $name ($pass, 24 frames): server median $(cut -d' ' -f1 times | median) ms, request median $(cut -d' ' -f2 times | median) ms"
  done
done
: > times
for f in $(seq 0 23); do view "$f" "$(virt 20 0.5)" '"draft":true' >> times; done
echo "scrub virtual, half-size drafts as the page asks while the slider moves (24 frames): server median $(cut -d' ' -f1 times | median) ms, request median $(cut -d' ' -f2 times | median) ms"
: > times
for a in $(seq 0 3 69); do view 12 "$(virt "$a")" >> times; done
echo "drag (frame 12, 24 virtual cameras): server median $(cut -d' ' -f1 times | median) ms, request median $(cut -d' ' -f2 times | median) ms"
kill $pid; wait $pid 2>/dev/null || true
cat > one.toml <<TOML
[job]
store = "store"
frames = [12, 12]
[[step]]
op = "ops.slice"
[[step]]
op = "render.splat"
camera = "cam0"
width = 640
height = 480
exr = false
output = "one/f-{frame}"
TOML
: > times
for i in 1 2 3 4 5; do
  rm -rf one one.toml.*journal
  t0=$(date +%s%N); "$hv" run -q one.toml; t1=$(date +%s%N)
  echo $(( (t1 - t0) / 1000000 )) >> times
done
echo "the same view by hv run of a one-frame job: median $(median < times) ms (5 runs)"
