#!/usr/bin/env bash
# The device smoother of 5db7b68+ (Chebyshev degree 4 on [0.02, 1.1] rho, solid.substrate.DEVICE_SMOOTHER) on the
# README's paper-resolution run (issue 9: <= 25 device CG iterations per output, the end-to-end wall), a first
# and a second run of the geometry (<= $BUDGET s, default 170). After the PREFIX line of ../shared/gpu/PREFIX,
# carry [".gpu"]. Results under $OUT: card.txt, runs.tar.gz, kernels.tar.gz.
set -u
SKIP_SMOKE=1 DEADLINE=${BUDGET:-170} RUNS="p25:90:dx=2.5e-6 p25warm:70:dx=2.5e-6" bash tools/gpu_runs.sh
