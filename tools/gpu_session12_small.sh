#!/usr/bin/env bash
# Session 12's GPU call when less than ~300 s of device time is left (no room for the paper case): the float64
# checks on CUDA (issue 11), the droplet-mesh solve at dx = 5 um on host and device side by side (issue 9: the
# CUDA V-cycle against pyamg, iterations and answer), SPHERIC Test 2 at dp = 0.02 (issue 11), the pair lists off/on
# (issue 11). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT: float64.txt,
# solid.txt, spheric.txt, pairs.txt, card.txt.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/card.txt"
t0=$(date +%s)
left() { echo $(( ${BUDGET:-240} - ($(date +%s) - t0) )); }
stamp() { echo "rc=$1 at $(( $(date +%s) - t0 )) s" >> "$2"; }
timeout 60 python3 -m tools.check_float64_device --device cuda > "$OUT/float64.txt" 2>&1; stamp $? "$OUT/float64.txt"
l=$(left); [ "$l" -gt 60 ] && timeout $(( l - 50 < 90 ? l - 50 : 90 )) python3 -m tools.bench_solid --mesh droplet \
  --dx 5e-6 --device cuda --host-max 1e6 > "$OUT/solid.txt" 2>&1
stamp $? "$OUT/solid.txt"
l=$(left); [ "$l" -gt 35 ] && timeout $(( l - 25 < 50 ? l - 25 : 50 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.02 --steps 200 --warmup 20 > "$OUT/spheric.txt" 2>&1
stamp $? "$OUT/spheric.txt"
l=$(left); [ "$l" -gt 22 ] && for r in off on; do timeout 10 python3 -m tools.bench_fluid --device cuda \
  --resolution 40 --steps 100 --reuse-pairs $r >> "$OUT/pairs.txt" 2>&1; stamp "$? ($r)" "$OUT/pairs.txt"; done
true
