#!/usr/bin/env bash
# The session's last GPU call (<= $BUDGET s, default 540), on the defaults chosen from gpu_session16b-d.sh
# (particles in cell order, neighbour lists on every device): the README's paper-resolution run (FE on the device)
# on a cold and then a warm substrate cache (issue 9's end-to-end wall), SPHERIC dp = 0.01, and where the whole
# SPH-only run of that case spends its time (tools/profile_steps --sync, every step to t_end).
# After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, spheric.jsonl, profiles.txt, runs.tar.gz, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache
mkdir -p $WARP_CACHE_PATH && { [ -d .gpu/kernels ] && cp -rn .gpu/kernels/. "$WARP_CACHE_PATH"/ 2>/dev/null; true; }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/card.txt"
t0=$(date +%s)
left() { echo $(( ${BUDGET:-540} - ($(date +%s) - t0) )); }
spheric() {  # spheric LIMIT ARGS...: one bench_spheric variant, its JSON line (or its failure) into spheric.jsonl
  local lim=$1; shift
  local l; l=$(left); [ "$l" -lt $(( lim + 30 )) ] && { echo "{\"skipped\": \"$*\"}" >> "$OUT/spheric.jsonl"; return; }
  timeout "$lim" python3 -m tools.bench_spheric --device cuda "$@" > /tmp/sph.out 2> /tmp/sph.err
  local rc=$?
  if [ $rc -eq 0 ]; then tail -n 1 /tmp/sph.out >> "$OUT/spheric.jsonl"
  else echo "{\"failed\": \"$*\", \"rc\": $rc, \"tail\": $(tail -c 400 /tmp/sph.err | python3 -c 'import json,sys; print(json.dumps(sys.stdin.read()))')}" >> "$OUT/spheric.jsonl"; fi
  echo "spheric $* rc=$rc at $(( $(date +%s) - t0 )) s"
}
profile() {  # profile NAME LIMIT ARGS...: tools.profile_steps of the droplet at dx = 2.5 um, SPH only
  local name=$1 lim=$2; shift 2
  local l; l=$(left); [ "$l" -lt $(( lim + 20 )) ] && { echo "== $name skipped" >> "$OUT/profiles.txt"; return; }
  { echo "== $name: $*"; timeout "$lim" python3 -m tools.profile_steps droplet_impact --device cuda --sync \
      --set dx=2.5e-6 --set patch_layers=6 --set solve_substrate=false --set plots=false --set end_time=0.5 "$@" \
      2>&1 | grep -v "^Module \|^Warp CUDA\|^   \|^Warp 1"; echo "rc=${PIPESTATUS[0]} at $(( $(date +%s) - t0 )) s"; } \
    >> "$OUT/profiles.txt"
  echo "profile $name done at $(( $(date +%s) - t0 )) s"
}
SKIP_SMOKE=1 DEADLINE=160 RUNS="p25:90:dx=2.5e-6 p25warm:70:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 runs done at $(( $(date +%s) - t0 )) s"
spheric 40 --dp 0.01 --steps 100 --warmup 10
l=$(left); [ "$l" -gt 50 ] && { echo "== whole run (SPH only, --sync)"; timeout $(( l - 15 )) python3 -m tools.profile_steps \
  droplet_impact --device cuda --sync --set dx=2.5e-6 --set patch_layers=6 --set solve_substrate=false \
  --set plots=false 2>&1 | grep -v "^Module \|^Warp CUDA\|^   \|^Warp 1"; echo "rc=${PIPESTATUS[0]}"; } >> "$OUT/profiles.txt"
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
