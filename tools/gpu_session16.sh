#!/usr/bin/env bash
# The next session's GPU call (<= $BUDGET s, default 560), what session 15 left: the README's paper-resolution
# command on the default mesh of 120715b (lateral max(2 dx, D / 10) = 10 um, 373,977 dofs; device CG iterations
# and the whole wall, issue 9), SPHERIC Test 2 at dp = 0.01 m (issue 11), then the 1.25 um level without the
# contact-heat model with what is left (issue 10 item 6, ~390 s on an H200). bench_solid at 1e7 dofs (issue 9's
# Show) needs a call of its own: its host assembly and AMG set-up alone would take ~5 min (3e6: 93 s on the H100
# machine's host). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]
# (Poisson-disk samples and compiled kernels in .gpu). Results under $OUT: card.txt, runs.tar.gz, spheric.txt,
# kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-560} - ($(date +%s) - t0) )); }
stamp() { echo "rc=$1 at $(( $(date +%s) - t0 )) s" >> "$2"; }
SKIP_SMOKE=1 DEADLINE=150 RUNS="p25:140:dx=2.5e-6" bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 100 ] && timeout $(( l - 60 < 90 ? l - 60 : 90 )) python3 -m tools.bench_spheric --device cuda \
  --dp 0.01 --steps 100 --warmup 10 > /tmp/spheric.txt 2>&1
stamp $? /tmp/spheric.txt; grep -v "^Module " /tmp/spheric.txt > "$OUT/spheric.txt"
G=fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10,fe_surface_spacing=3.125e-7
l=$(left); [ "$l" -gt 120 ] && SKIP_SMOKE=1 DEADLINE=$(( l - 10 )) RUNS="p125gn:$(( l - 25 )):dx=1.25e-6,contact_heat=none,$G" \
  bash tools/gpu_runs.sh
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
