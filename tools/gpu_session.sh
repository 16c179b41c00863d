#!/usr/bin/env bash
# One batched GPU session (see docs/performance.md): tests on CUDA, verification tables, benchmarks (8 files:
# the device tool returns at most 8).
# Run on the device machine after the PREFIX line of ../shared/gpu/PREFIX; results go to $OUT.
set -u
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv > "$OUT/gpu.txt" 2>&1
python3 -c "import warp as wp; wp.init(); print(wp.__version__)" >> "$OUT/gpu.txt" 2>&1
python3 tools/probe_warp.py cuda 2>&1 | tail -1 >> "$OUT/gpu.txt"; tail -1 "$OUT/gpu.txt"
stage=${1:-all}
if [ "$stage" = all ] || [ "$stage" = tests ]; then
  WARPSPH_TEST_DEVICE=cuda timeout 240 python3 -m pytest -q tests > "$OUT/tests_cuda.txt" 2>&1; echo "tests rc=$?"
  tail -5 "$OUT/tests_cuda.txt"
fi
if [ "$stage" = all ] || [ "$stage" = verify ]; then
  {
    timeout 120 python3 -m warpsph verify hydrostatic --device cuda --levels 10,20,40 --json
    timeout 120 python3 -m warpsph verify poiseuille --device cuda --levels 10,20,40,80 --json
    timeout 120 python3 -m warpsph verify dam_break --device cuda --levels 20,40,80 --json
    timeout 120 python3 -m warpsph verify dam_break --device cuda --levels 40 --precision float64 --json
    timeout 120 python3 -m warpsph verify poiseuille --device cuda --levels 10,20,40 --precision float64 --json
    timeout 60 python3 -m warpsph verify heat_laplacian --device cuda --precision float64 --json
    timeout 200 python3 -m warpsph verify heat_rod --device cuda --levels 80,160,320 --json
    timeout 200 python3 -m warpsph verify heat_contact --device cuda --levels 1,2,4 --json
  } > "$OUT/verify_cuda.json" 2> "$OUT/verify_cuda.err"; echo "verify rc=$?"; tail -3 "$OUT/verify_cuda.err"
fi
if [ "$stage" = all ] || [ "$stage" = bench ]; then
  timeout 300 python3 -m tools.bench_fluid --device cuda --resolution 62 --steps 200 > "$OUT/bench_fluid_3d.json" 2> "$OUT/bench.err"
  timeout 120 python3 -m tools.bench_fluid --device cuda --resolution 36 --steps 200 > "$OUT/bench_fluid_3d_200k.json" 2>> "$OUT/bench.err"
  timeout 200 python3 -m tools.bench_heat --device cuda --side 100 --steps 50 > "$OUT/bench_heat_3d.json" 2>> "$OUT/bench.err"
  echo "bench rc=$?"; cat "$OUT/bench_fluid_3d.json" "$OUT/bench_fluid_3d_200k.json" "$OUT/bench_heat_3d.json"
fi
