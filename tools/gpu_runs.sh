#!/usr/bin/env bash
# One GPU call of droplet-impact runs (issue 9: paper-resolution coupled case with the FE on the GPU; issue 10
# item 6: resolution study). Run from the repo root on the GPU machine after the PREFIX line of
# ../shared/gpu/PREFIX, with carry [".gpu"]. $RUNS: space-separated name:limit_s:key=value,key=value,...
# Each run: `python3 -m warpsph run droplet_impact --device cuda --set fe_device=cuda --set outputs=8
# --set patch_layers=6 --set plots=false --set substrate_snapshots=false` plus its own --set flags; assembly and
# AMG hierarchy are cached under $WARPSPH_CACHE/substrates, so a second run of one mesh skips both. Results:
# $DEADLINE (default 570 s) bounds all runs together. Results:
# $OUT/card.txt, $OUT/runs.tar.gz (each run's JSON, CSVs, run.log, console tail, time -v line).
set -u
export WARPSPH_CACHE=${WARPSPH_CACHE:-$PWD/.gpu/cache}
# compiled Warp kernels: seeded from .gpu/kernels (unpack a returned kernels.tar.gz there), so a fresh machine skips the compile
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernels}   # outside .gpu: kept on a warm machine between calls
mkdir -p "$WARP_CACHE_PATH" && { [ -d .gpu/kernels ] && cp -rn .gpu/kernels/. "$WARP_CACHE_PATH"/ 2>/dev/null; true; }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/card.txt"
git rev-parse HEAD >> "$OUT/card.txt" 2>/dev/null
mkdir -p /tmp/gpuruns
# smoke test of this tree's kernels on this card (2D droplet, 0.05 t_c, FE on the device); if it fails, the runs
# use the code of .gpu/fallback.tar.gz (SKIP_SMOKE=1 skips the test) (an earlier commit's warpsph/solid/cases/tools) and card.txt says so
if [ -z "${SKIP_SMOKE:-}" ] && ! timeout 120 python3 -m warpsph run droplet_impact --device cuda --set dim=2 --set end_time=0.05 \
    --set fe_device=cuda --set plots=false --no-progress --out /tmp/gpuruns/smoke > /tmp/gpuruns/smoke.out 2>&1; then
  tail -c 3000 /tmp/gpuruns/smoke.out > "$OUT/smoke_failed.txt"
  if [ -f .gpu/fallback.tar.gz ]; then
    mkdir -p /tmp/fallback && tar xzf .gpu/fallback.tar.gz -C /tmp/fallback && cp -r .gpu /tmp/fallback/ && cd /tmp/fallback
    export PYTHONPATH=/tmp/site:$PWD
    echo "smoke test failed: runs use .gpu/fallback.tar.gz" >> "$OUT/card.txt"
  fi
fi
t0=$(date +%s)
DEADLINE=${DEADLINE:-570}   # seconds for all runs together: each run's limit is cut to what is left of it
for spec in ${RUNS:?}; do
  IFS=: read -r name limit sets <<< "$spec"
  left=$(( DEADLINE - ($(date +%s) - t0) - 10 ))
  [ "$left" -lt 20 ] && { echo "$name: skipped, ${left}s left of DEADLINE=$DEADLINE"; continue; }
  [ "$limit" -gt "$left" ] && limit=$left
  args=()
  IFS=, read -ra kv <<< "$sets"
  for s in "${kv[@]}"; do [ -n "$s" ] && args+=(--set "$s"); done
  d=/tmp/gpuruns/$name
  start=$(date +%s.%N)
  /usr/bin/time -f "elapsed_s=%e max_rss_kb=%M" timeout -k 30 "$limit" python3 -m warpsph run droplet_impact \
    --device cuda --set fe_device=cuda --set outputs=8 --set patch_layers=6 --set plots=false \
    --set substrate_snapshots=false "${args[@]}" --no-progress --out "$d" > "/tmp/gpuruns/$name.out" 2>&1
  rc=$?; echo "rc=$rc wall_s=$(awk -v a="$start" -v b="$(date +%s.%N)" "BEGIN{print b - a}")" >> "/tmp/gpuruns/$name.out"
  mkdir -p "/tmp/gpuruns/keep/$name"
  cp "$d"/*.json "$d"/*.csv "$d"/run.log "/tmp/gpuruns/keep/$name/" 2>/dev/null
  tail -c 6000 "/tmp/gpuruns/$name.out" > "/tmp/gpuruns/keep/$name/console.txt"
  tail -n 2 "/tmp/gpuruns/$name.out"
  tar czf "$OUT/runs.tar.gz" -C /tmp/gpuruns/keep .   # after every run: a call cut short keeps what finished
done
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
