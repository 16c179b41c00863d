#!/usr/bin/env bash
# Issue 11's third GPU call (<= $BUDGET s, default 540), after gpu_session16c.sh, with every module compiled there
# (.gpu/kernels): the droplet at dx = 2.5 um (SPH only to 0.5 t_c, per-kernel times; tools/profile_steps now counts
# each kernel's first launch apart) in build order / cell order, without and with the neighbour lists (a column or
# a row per particle); the README's paper-resolution run (FE on the device) without and with the lists
# (WARPSPH_REUSE_PAIRS), the second on a warm substrate cache; SPHERIC dp = 0.02 with the lists in both layouts.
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
B="--steps 100 --warmup 10"
profile build-order 60 --set cell_order=false --reuse-pairs off
profile cell-order 60 --reuse-pairs off
profile cell-order+columns 60 --reuse-pairs on --pair-columns on
profile cell-order+rows 60 --reuse-pairs on --pair-columns off
spheric 40 --dp 0.02 $B --reuse-pairs on --pair-columns on
spheric 40 --dp 0.02 $B --reuse-pairs on --pair-columns off
# the README's paper-resolution line (tools/gpu_runs.sh's p25): lists off (the default), then on
l=$(left); [ "$l" -gt 110 ] && WARPSPH_REUSE_PAIRS=off SKIP_SMOKE=1 DEADLINE=100 RUNS="p25:90:dx=2.5e-6" bash tools/gpu_runs.sh
mv /tmp/gpuruns/keep/p25 /tmp/gpuruns/keep/p25_lists_off 2>/dev/null
l=$(left); [ "$l" -gt 100 ] && WARPSPH_REUSE_PAIRS=on SKIP_SMOKE=1 DEADLINE=$(( l - 10 < 100 ? l - 10 : 100 )) \
  RUNS="p25:90:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 runs done at $(( $(date +%s) - t0 )) s"
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
