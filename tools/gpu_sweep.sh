#!/usr/bin/env bash
# One GPU call for issues 14/15: a 3 x 3 process-window sweep (impact speed x fluid temperature) of the 3D droplet
# case on one GPU with one Dask worker, then the same points run one by one as separate `warpsph run` processes.
# Run from the repo root on the GPU machine after the PREFIX line of ../shared/gpu/PREFIX with carry [".gpu"];
# installs the Dask wheels carried in .gpu/wheels-sweep. $GRID_V / $GRID_T override the grid, $SETS adds --set
# flags, $DEADLINE (default 560 s) bounds the whole call. Results: $OUT/sweep.tar.gz (results.csv, maps, point
# summaries, timings.txt), $OUT/kernels.tar.gz.
set -u
t0=$(date +%s)
DEADLINE=${DEADLINE:-560}
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .gpu/wheels-sweep/*.whl || exit 1
export WARPSPH_CACHE=${WARPSPH_CACHE:-$PWD/.gpu/cache}
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernels}   # outside .gpu: kept on a warm machine between calls
mkdir -p "$WARP_CACHE_PATH" && { [ -d .gpu/kernels ] && cp -rn .gpu/kernels/. "$WARP_CACHE_PATH"/ 2>/dev/null; true; }
GRID_V=${GRID_V:-25,50,75}
GRID_T=${GRID_T:-40,70,100}
read -ra sets <<< "${SETS:---set fe_device=cuda --set plots=false --set substrate_snapshots=false}"
keep=/tmp/sweepkeep && mkdir -p $keep
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > $keep/timings.txt
git rev-parse HEAD >> $keep/timings.txt 2>/dev/null
pack() { tar czf "$OUT/sweep.tar.gz" -C $keep . ; }
s=$(date +%s.%N)
timeout $(( DEADLINE * 55 / 100 )) python3 -m warpsph sweep droplet_impact --grid impact_velocity=$GRID_V \
  --grid fluid_temperature=$GRID_T --device cuda "${sets[@]}" --no-progress --out /tmp/sw > $keep/sweep_console.txt 2>&1
rc=$?; echo "sweep rc=$rc wall_s=$(awk -v a="$s" -v b="$(date +%s.%N)" "BEGIN{print b - a}")" >> $keep/timings.txt
cp /tmp/sw/results.csv /tmp/sw/*.png $keep/ 2>/dev/null
mkdir -p $keep/points && for d in /tmp/sw/points/*/; do n=$(basename $d); mkdir -p $keep/points/$n
  cp $d/summary.json $d/point.json $keep/points/$n/ 2>/dev/null; done
pack
IFS=, read -ra vs <<< "$GRID_V"; IFS=, read -ra ts <<< "$GRID_T"
for v in "${vs[@]}"; do for T in "${ts[@]}"; do
  left=$(( DEADLINE - ($(date +%s) - t0) - 10 ))
  [ "$left" -lt 30 ] && { echo "one-by-one v=$v T=$T: skipped (${left}s left)" >> $keep/timings.txt; continue; }
  s=$(date +%s.%N)
  timeout $left python3 -m warpsph run droplet_impact --device cuda "${sets[@]}" --set impact_velocity=$v \
    --set fluid_temperature=$T --no-progress --out /tmp/one_${v}_$T > /tmp/one_${v}_$T.txt 2>&1
  rc=$?; echo "one v=$v T=$T rc=$rc wall_s=$(awk -v a="$s" -v b="$(date +%s.%N)" "BEGIN{print b - a}")" >> $keep/timings.txt
  cp /tmp/one_${v}_$T/summary.json $keep/one_${v}_$T.json 2>/dev/null
  pack
done; done
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> $keep/timings.txt
pack
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
