#!/usr/bin/env bash
# The next session's GPU call (<= $BUDGET s, default 560), what session 16 left: the device smoother of 5fcb465
# (Chebyshev degree 4 on [0.02, 1.1] rho) on the README's paper-resolution run, a first and a second run of the
# geometry (issue 9: <= 25 device CG iterations per output, the end-to-end wall; Warp cpu gave 23 cold / 16 warm),
# then the re-sorting during a run at a size beyond the H100's L2: SPHERIC dp = 0.01 to t = 0.5 s, every 20 steps
# and never (issue 11; the last fifth's ms/step). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, runs.tar.gz, profiles.txt, kernels.tar.gz.
BUDGET_DEFAULT=560; . tools/gpu_lib.sh
SKIP_SMOKE=1 DEADLINE=170 RUNS="p25:95:dx=2.5e-6 p25warm:70:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 runs done at $(( $(date +%s) - t0 )) s"
reorder_ab 0.01 0.5
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
