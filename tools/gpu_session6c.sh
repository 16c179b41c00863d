#!/usr/bin/env bash
# Session 6's third GPU call (<= $BUDGET s, default 580): the paper-resolution case without the contact-heat model
# and on the decoupled graded FE mesh (issue 10 item 6, issue 9 item 3), then SPHERIC Test 2 at dp = 0.01
# (issue 11). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT: card.txt,
# runs.tar.gz, kernels.tar.gz, spheric01.txt.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-580} - ($(date +%s) - t0) )); }
SKIP_SMOKE=${SKIP_SMOKE:-} DEADLINE=$(( $(left) - 100 )) \
  RUNS="p25n:150:dx=2.5e-6,contact_heat=none p25g:250:dx=2.5e-6,fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10" \
  bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 40 ] && timeout $(( l - 10 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.01 --steps 100 --warmup 10 > "$OUT/spheric01.txt" 2>&1
echo "rc=$? at $(( $(date +%s) - t0 )) s" >> "$OUT/spheric01.txt"
