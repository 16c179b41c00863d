#!/usr/bin/env bash
# Session 6's short GPU call (<= $BUDGET s, default 300): the float64 checks on CUDA (solve6 fix), SPHERIC Test 2
# ms/step at dp = 0.02 (issue 11), then the dx = 5 um droplet level with the FE on the device (issue 9/10) with what
# is left. After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-300} - ($(date +%s) - t0) )); }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/card.txt"
timeout 90 python3 -m tools.check_float64_device --device cuda > "$OUT/float64.txt" 2>&1; echo "rc=$? at $(( $(date +%s) - t0 )) s" >> "$OUT/float64.txt"
l=$(left); [ "$l" -gt 40 ] && timeout $(( l < 90 ? l - 10 : 90 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.02 --steps 200 --warmup 20 > "$OUT/spheric.txt" 2>&1
echo "rc=$? at $(( $(date +%s) - t0 )) s" >> "$OUT/spheric.txt"
l=$(left); [ "$l" -gt 60 ] && SKIP_SMOKE=1 DEADLINE=$(( l - 10 )) RUNS="p50:$(( l - 20 )):dx=5e-6" bash tools/gpu_runs.sh
