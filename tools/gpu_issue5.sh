#!/usr/bin/env bash
# GPU runs for the droplet impact (issue 5), after the PREFIX line of ../shared/gpu/PREFIX; results in $OUT
# (at most 8 files come back). Carry .gpu and .cache (Poisson-disk samples made beforehand on the CPU:
# WARPSPH_CACHE=.cache/warpsph python3 -c "from warpsph.geometry import poisson_disk_ball; ...").
#   bash tools/gpu_issue5.sh small      a small 3D impact (dx = 5 um), compiles the kernels
#   bash tools/gpu_issue5.sh cal        3D surface tension calibration, coupled tests on CUDA
#   bash tools/gpu_issue5.sh adaptive   paper resolution, adaptive dt
#   bash tools/gpu_issue5.sh fixed      paper resolution, the paper's dt = 2.5e-10 s
set -u
OUT=${OUT:-/tmp/out}
mkdir -p "$OUT"
export WARPSPH_CACHE=$PWD/.cache/warpsph
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader >> "$OUT/gpu.txt" 2>&1
PAPER="--set dx=2.5e-6 --set patch_layers=6"
case ${1:-cal} in
  small)
    timeout 110 python3 -m tools.droplet_runs --device cuda --out /tmp/small --modes adaptive --set dx=5e-6 \
      > "$OUT/small_3d.log" 2>&1; echo "small rc=$?"; tail -c 1500 "$OUT/small_3d.log"
    cp /tmp/small/adaptive.tar.gz "$OUT/small_3d.tar.gz" 2>/dev/null
    ;;
  cal)
    timeout 330 python3 -m tools.calibrate_surface_tension --dim 3 --radii 16,20 --seeds 3,4 --device cuda \
      > "$OUT/k3d.json" 2> "$OUT/k3d.err"; echo "cal rc=$?"; tail -2 "$OUT/k3d.err"
    WARPSPH_TEST_DEVICE=cuda timeout 120 python3 -m pytest -q tests/test_coupled.py \
      -k "term_matches or equal_and_opposite or shear_transfer" > "$OUT/tests_coupled_cuda.txt" 2>&1
    echo "tests rc=$?"; tail -3 "$OUT/tests_coupled_cuda.txt"
    ;;
  paper)  # both modes in one process (one FE assembly): adaptive with OUTPUTS (2) outputs, fixed with the end only
    timeout ${LIMIT:-560} python3 -m tools.droplet_runs --device cuda --out /tmp/runs --modes adaptive,fixed \
      --outputs-fixed 1 $PAPER --set outputs=${OUTPUTS:-2} --set fe_tolerance=1e-5 > "$OUT/paper.log" 2>&1; echo "paper rc=$?"; tail -c 3000 "$OUT/paper.log"
    cp /tmp/runs/*.tar.gz /tmp/runs/comparison.json "$OUT/" 2>/dev/null
    ;;
  particles)  # both time steps at the paper's resolution, particles only: the substrate loads are saved
    # (substrate_loads.npz in each tarball) and solved afterwards on a CPU by tools/solve_saved_loads.py
    timeout ${LIMIT:-400} python3 -m tools.droplet_runs --device cuda --out /tmp/runs --modes adaptive,fixed \
      --outputs-fixed 1 $PAPER --set outputs=${OUTPUTS:-4} --set solve_substrate=false > "$OUT/particles.log" 2>&1
    echo "particles rc=$?"; tail -c 3000 "$OUT/particles.log"
    cp /tmp/runs/*.tar.gz /tmp/runs/comparison.json "$OUT/" 2>/dev/null
    ;;
  adaptive|fixed)
    timeout ${LIMIT:-470} python3 -m tools.droplet_runs --device cuda --out /tmp/runs --modes "$1" $PAPER \
      > "$OUT/$1.log" 2>&1; echo "$1 rc=$?"; tail -c 3000 "$OUT/$1.log"
    cp /tmp/runs/"$1".tar.gz /tmp/runs/comparison.json "$OUT/" 2>/dev/null
    ;;
esac
ls -la "$OUT"
