#!/usr/bin/env bash
# Session 15's third GPU call (<= $BUDGET s, default 520): the resolution study's runs without the contact-heat
# model on the G mesh (dx = 5 and 2.5 um, contact_heat=none; issue 10 item 6: with and without), the low-speed
# 8 m/s, 70 deg point at D / dx = 32 with wall=limited (issue 10 item 4; session 13's call was cut before it),
# then bench_solid on CUDA at 3e6 dofs (issue 9) if enough is left. After the PREFIX line of
# ../shared/gpu/PREFIX, carry [".gpu"] (Poisson-disk samples and compiled kernels in .gpu). Results under $OUT:
# card.txt, runs.tar.gz, lowspeed.txt, solid.txt, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-520} - ($(date +%s) - t0) )); }
stamp() { echo "rc=$1 at $(( $(date +%s) - t0 )) s" >> "$2"; }
G=fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10,fe_surface_spacing=3.125e-7
SKIP_SMOKE=1 DEADLINE=220 RUNS="p50gn:75:dx=5e-6,contact_heat=none,$G p25gn:140:dx=2.5e-6,contact_heat=none,$G" \
  bash tools/gpu_runs.sh
l=$(left); [ "$l" -gt 60 ] && timeout $(( l - 30 < 150 ? l - 30 : 150 )) python3 -m tools.low_speed_spread \
  --out /tmp/lowspeed --points 8:70 --set dx=3.125e-6 --set wall=limited > /tmp/lowspeed.txt 2>&1
stamp $? /tmp/lowspeed.txt; cp /tmp/lowspeed.txt "$OUT/lowspeed.txt"; cat /tmp/lowspeed/low_speed_spread.json >> "$OUT/lowspeed.txt" 2>/dev/null
tar czf "$OUT/lowspeed_run.tar.gz" -C /tmp/lowspeed --exclude='*.vtu' --exclude='*.npz' --exclude='*.vtk' . 2>/dev/null
l=$(left)
if [ "$l" -gt 150 ]; then
  timeout -k 5 $(( l - 20 )) python3 -m tools.bench_solid --mesh box --sizes 3e6 --device cuda --host-max 1e6 \
    --direct-max 0 > /tmp/solid.txt 2>&1
  stamp $? /tmp/solid.txt; grep -v "^Module " /tmp/solid.txt > "$OUT/solid.txt"
fi
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
