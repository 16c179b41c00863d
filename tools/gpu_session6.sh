#!/usr/bin/env bash
# Session 6's first GPU call (one call, <= 590 s): the paper-resolution coupled droplet case with the FE on the
# device (issue 9, issue 10 item 6), SPHERIC Test 2 ms/step (issue 11), the droplet-mesh solve benchmark with
# --device cuda (issue 9), the dx = 5 um level with dense solves (issue 9 item 6, issue 10 item 6).
# Run from the repo root after the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, runs.tar.gz, kernels.tar.gz (from tools/gpu_runs.sh), spheric.txt, solid.txt,
# pairs.txt (the pair lists on CUDA, off then on: session 10).
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
timeout 100 python3 -m tools.check_float64_device --device cuda > "$OUT/float64.txt" 2>&1; echo "rc=$?" >> "$OUT/float64.txt"
left() { echo $(( ${BUDGET:-580} - ($(date +%s) - t0) )); }
l=$(left); DEADLINE=$(( l - 40 < 300 ? l - 40 : 300 )) RUNS="p25:290:dx=2.5e-6" bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 40 ] && timeout $(( l < 90 ? l - 10 : 90 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.02 --steps 200 --warmup 20 > "$OUT/spheric.txt" 2>&1
echo "rc=$? at $(( $(date +%s) - t0 )) s" >> "$OUT/spheric.txt"
skip=1; [ -f "$OUT/smoke_failed.txt" ] && skip=
l=$(left); [ "$l" -gt 60 ] && SKIP_SMOKE=$skip DEADLINE=$(( l - 70 > 100 ? 100 : l - 70 )) \
  RUNS="p50:100:dx=5e-6,solve_every=40,solve_every_until=0.1" bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 30 ] && timeout $(( l - 10 )) python3 -m tools.bench_solid --mesh droplet --dx 5e-6,2.5e-6 \
  --device cuda --host-max 1e6 > "$OUT/solid.txt" 2>&1
echo "rc=$? at $(( $(date +%s) - t0 )) s" >> "$OUT/solid.txt"
# session 10: the pair lists (Solver.reuse_pairs, off on CUDA by default) timed on the GPU, 3D dam break ~2.6e5
l=$(left); [ "$l" -gt 50 ] && for r in off on; do timeout 25 python3 -m tools.bench_fluid --device cuda \
  --resolution 40 --steps 100 --reuse-pairs $r >> "$OUT/pairs.txt" 2>&1; echo "rc=$? ($r)" >> "$OUT/pairs.txt"; done
