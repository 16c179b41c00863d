#!/usr/bin/env bash
# Session 12's GPU call, for a short device budget (<= $BUDGET s, default 420): the float64 checks on CUDA (issue 11),
# the paper case at dx = 2.5 um with the FE on the device (issue 9 <= 60 s, issue 10 item 6) given most of the
# budget, then SPHERIC Test 2 at dp = 0.02 (issue 11) and the pair lists off/on (issue 11) with what is left.
# After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"] (Poisson-disk samples in .gpu/cache).
# Results under $OUT: card.txt, float64.txt, runs.tar.gz, spheric.txt, pairs.txt, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-420} - ($(date +%s) - t0) )); }
stamp() { echo "rc=$1 at $(( $(date +%s) - t0 )) s" >> "$2"; }
timeout 60 python3 -m tools.check_float64_device --device cuda > "$OUT/float64.txt" 2>&1; stamp $? "$OUT/float64.txt"
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 90 )) RUNS="p25:$(( l - 90 )):dx=2.5e-6" bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 40 ] && timeout $(( l - 30 < 60 ? l - 30 : 60 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.02 --steps 200 --warmup 20 > "$OUT/spheric.txt" 2>&1
stamp $? "$OUT/spheric.txt"
l=$(left); [ "$l" -gt 25 ] && for r in off on; do timeout 12 python3 -m tools.bench_fluid --device cuda \
  --resolution 40 --steps 100 --reuse-pairs $r >> "$OUT/pairs.txt" 2>&1; stamp "$? ($r)" "$OUT/pairs.txt"; done
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
