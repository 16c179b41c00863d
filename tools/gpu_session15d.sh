#!/usr/bin/env bash
# Session 15's last GPU call: the README's paper-resolution command on the new default FE mesh (graded, lateral
# 2 dx, the top refined automatically; 1,231,713 dofs at dx = 2.5 um), the FE on the device: whole wall time from
# process start (issue 9's end-to-end figure). Kernels from .gpu/kernels (the previous call's). After the PREFIX
# line of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT: card.txt, runs.tar.gz, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache
SKIP_SMOKE=1 DEADLINE=${DEADLINE:-190} RUNS="p25d:180:dx=2.5e-6" bash tools/gpu_runs.sh
