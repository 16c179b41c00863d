#!/usr/bin/env bash
# Session 11's GPU call (one call, <= $BUDGET s, default 570): the float64 checks on CUDA (issue 11), the paper
# case at dx = 2.5 um with the FE on the device (issue 9 <= 60 s, issue 10 item 6), the low-speed spread points at
# D/dx = 32 with wall=limited (issue 10 item 4 at GPU resolution), SPHERIC Test 2 at dp = 0.02 (issue 11), the
# droplet-mesh solve benchmark on CUDA (issue 9), the pair lists off/on on CUDA. After the PREFIX line of
# ../shared/gpu/PREFIX, carry [".gpu"] (Poisson-disk samples for dx = 2.5, 3.125, 5 um in .gpu/cache).
# Results under $OUT (8 files at most): card.txt, float64.txt, runs.tar.gz, kernels.tar.gz, lowspeed.txt,
# spheric.txt, solid.txt, pairs.txt.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-570} - ($(date +%s) - t0) )); }
stamp() { echo "rc=$1 at $(( $(date +%s) - t0 )) s" >> "$2"; }
timeout 90 python3 -m tools.check_float64_device --device cuda > "$OUT/float64.txt" 2>&1; stamp $? "$OUT/float64.txt"
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 200 < 260 ? l - 200 : 260 )) RUNS="p25:250:dx=2.5e-6" bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 60 ] && timeout $(( l - 50 < 130 ? l - 50 : 130 )) python3 -m tools.low_speed_spread \
  --out /tmp/lowspeed --set dx=3.125e-6 --set wall=limited > "$OUT/lowspeed.txt" 2>&1
stamp $? "$OUT/lowspeed.txt"; cat /tmp/lowspeed/low_speed_spread.json >> "$OUT/lowspeed.txt" 2>/dev/null
l=$(left); [ "$l" -gt 40 ] && timeout $(( l - 20 < 70 ? l - 20 : 70 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.02 --steps 200 --warmup 20 > "$OUT/spheric.txt" 2>&1
stamp $? "$OUT/spheric.txt"
l=$(left); [ "$l" -gt 80 ] && timeout $(( l - 55 )) python3 -m tools.bench_solid --mesh droplet --dx 5e-6,2.5e-6 \
  --device cuda --host-max 1e6 > "$OUT/solid.txt" 2>&1
stamp $? "$OUT/solid.txt"
l=$(left); [ "$l" -gt 45 ] && for r in off on; do timeout 20 python3 -m tools.bench_fluid --device cuda \
  --resolution 40 --steps 100 --reuse-pairs $r >> "$OUT/pairs.txt" 2>&1; stamp "$? ($r)" "$OUT/pairs.txt"; done
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
