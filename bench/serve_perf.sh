#!/usr/bin/env bash
# Issue 9's performance points, measured (never asserted in a test), in one table:
#   1. frames/s a fast WebSocket client receives on loopback from a live simulation at the mock
#      experiment's size (about 83 k particles: the demo's stage 0 cells plus a grid of 64-particle
#      cells, to --stream-cells in all), alone and with a slow second client (one frame a second),
#      and the simulation's steps/s in both phases (bench_serve: the real server in-process);
#   2. the render time of a --render-cells (about 100 k particles) frame in headless Chromium with
#      SwiftShader: median and p90 of the 3D view's data-render-ms over --frames frames;
#   3. the time from opening the page on a state with a large voxel cloud (a demo project with a
#      --cloud-size³ phantom, downsampled 1.2: about 1 M voxels at 288, 91 k at 128) to
#      boodle:cloud-shown: cold (a new server loads the scan; medians of --repeats - 1 loads in
#      a new tab of the running browser, the browser's very first page apart) and warm.
# (2) and (3): bench/ui_perf.mjs with playwright-core from ui/node_modules and /usr/bin/chromium.
#
#   bench/serve_perf.sh [--build build/release] [--work /tmp/boodle-serve-perf] [--seconds 10]
#       [--stream-cells 1300] [--render-cells 1560] [--frames 50] [--cloud-size 288]
#       [--demo-size 128] [--substeps 1] [--threads 0] [--repeats 5]
# --demo-size: the phantom of the simulations' demo project (its stage 0 cells are the state's).
# Needs: the release build (boodle, bench_serve), ui/dist (cd ui && npm run build). The demo
# projects are built once under --work and reused by reruns.
set -euo pipefail
cd "$(dirname "$0")/.."
build=build/release work=/tmp/boodle-serve-perf seconds=10 stream_cells=1300 render_cells=1560
frames=50 cloud_size=288 demo_size=128 substeps=1 threads=0 repeats=5
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="$2" ;; --work) work="$2" ;; --seconds) seconds="$2" ;;
    --stream-cells) stream_cells="$2" ;; --render-cells) render_cells="$2" ;;
    --frames) frames="$2" ;; --cloud-size) cloud_size="$2" ;; --demo-size) demo_size="$2" ;;
    --substeps) substeps="$2" ;;
    --threads) threads="$2" ;; --repeats) repeats="$2" ;;
    *) echo "serve_perf.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift 2
done
boodle="$build/apps/boodle/boodle" bench="$build/bench/bench_serve"
for f in "$boodle" "$bench" ui/dist/index.html; do
  [ -e "$f" ] || { echo "serve_perf.sh: missing $f (scripts/build release; cd ui && npm run build)" >&2; exit 1; }
done
mkdir -p "$work"
log="$work/log.txt"
: >"$log"

# The demo project (stage 0 with its cells) for the simulations, and one with a large cloud.
"$boodle" demo-project --out "$work/demo" --stages 1 --size "$demo_size" >>"$log" 2>&1
"$boodle" demo-project --out "$work/cloud" --stages 1 --size "$cloud_size" --downsample 1.2 >>"$log" 2>&1
state_cells=$("$boodle" cells list --project "$work/demo/project" --series phantom --index 0 --json |
  node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{const j=JSON.parse(s);console.log((j.cells??j).length)})')

# A scene adding a block of 64-particle cells (10 x 10 x k, far from the specimen) to the state's,
# beside the demo project: the server reads scenes only from inside its allowed roots (the
# project's parent folder).
scene_for() {  # total cells → scene file
  local k=$(( ($1 - state_cells + 99) / 100 )) file="$work/demo/scene-$1.json"
  [ "$k" -ge 1 ] || k=1
  cat >"$file" <<EOF
{"boodle_scene": 1, "name": "serve-perf", "substeps": $substeps, "damping_per_s": 5,
 "max_cells": 8000,
 "cell_types": [{"name": "bench", "particles": 64, "radius_um": 5, "stiffness": 0.3, "max_clusters": 6}],
 "populate": [{"type": "bench", "shape": "grid", "origin_um": [-4000, -4000, -4000],
               "spacing_um": 9.6, "counts": [10, 10, $k], "jitter_um": 0.3}]}
EOF
  echo "$file"
}

stream=$("$bench" --project "$work/demo/project" --scene "$(scene_for "$stream_cells")" \
  --seconds "$seconds" --threads "$threads" 2>>"$log")
ui=$(node bench/ui_perf.mjs --boodle "$boodle" --project "$work/cloud/project" --repeats "$repeats" \
  2>>"$log")
render=$(node bench/ui_perf.mjs --boodle "$boodle" --project "$work/demo/project" \
  --scene "$(scene_for "$render_cells")" --frames "$frames" 2>>"$log")
val() { printf '%s\n%s\n%s\n' "$stream" "$ui" "$render" | awk -F'\t' -v k="$1" '$1 == k {print $2}'; }

printf '\nboodle serve: streaming and UI (%s, commit %s, %s cores)\n' "$(uname -n)" \
  "$(git rev-parse --short HEAD 2>/dev/null || echo '?')" "$(nproc)"
printf 'command: bench/serve_perf.sh --seconds %s --stream-cells %s --render-cells %s --frames %s --cloud-size %s --demo-size %s --substeps %s --threads %s --repeats %s\n\n' \
  "$seconds" "$stream_cells" "$render_cells" "$frames" "$cloud_size" "$demo_size" "$substeps" "$threads" "$repeats"
row() { printf '%-58s %12s  %s\n' "$1" "$2" "$3"; }
row "measure" "measured" "goal"
row "stream: world ($(val cells) cells, $(val particles) particles, $substeps substeps)" "" ""
row "  frames/s, fast client alone" "$(val frames_per_s)" ">= 30"
row "  simulation steps/s, fast client alone" "$(val steps_per_s)" "(bounds frames/s)"
row "  frames/s, fast client + slow client" "$(val frames_per_s_slow)" ">= 30"
row "  simulation steps/s, + slow client" "$(val steps_per_s_slow)" "= alone"
row "  frames/s the slow client read" "$(val slow_client_frames_per_s)" "~1"
row "render: $(val render_particles) particles, $(val render_frames) frames, SwiftShader" "" ""
row "  data-render-ms, median" "$(val render_median_ms)" "<= 50 ms"
row "  data-render-ms, p90" "$(val render_p90_ms)" "<= 50 ms"
row "cloud: $(val cloud_voxels) voxels (phantom ${cloud_size}^3, downsample 1.2)" "" ""
row "  open page -> boodle:cloud-shown, browser's first page" "$(val cloud_shown_first_ms) ms" "(Chromium starting)"
row "  open page -> boodle:cloud-shown, cold (scan loaded)" "$(val cloud_shown_cold_ms) ms" "<= 2000 ms"
row "    slowest of the $(( $(val cloud_repeats) - 1 )) cold loads" "$(val cloud_shown_cold_max_ms) ms" ""
row "  open page -> boodle:cloud-shown, warm (scan cached)" "$(val cloud_shown_warm_ms) ms" "<= 2000 ms"
echo "(log: $log)"
