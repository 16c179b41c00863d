#!/usr/bin/env bash
# The next session's first GPU call (<= $BUDGET s, default 560), from what session 13's call showed (H100: the
# paper case at dx = 2.5 um needs ~137 s of set-up and ~125 s of stepping with 7 in-line device solves, and
# was cut before its last solve at a 260 s limit): the paper case alone with most of the budget (issue 9: the
# <= 60 s target, per-solve device times at 3,403,125 dofs; issue 10 item 6: the 2.5 um level), then
# bench_solid on CUDA at dx = 5 um (issue 9) with what is left. Second call: tools/gpu_session13.sh (the
# resolution study on one graded mesh). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]
# (Poisson-disk samples in .gpu/cache). Results under $OUT: card.txt, runs.tar.gz, solid.txt, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-560} - ($(date +%s) - t0) )); }
# fe_mesh=lattice: the mesh of session 13's p25 (3,403,125 dofs), whose set-up and stepping it measured; the
# default graded mesh with its refined top (session 14) is the resolution study's (tools/gpu_session13.sh)
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 110 )) RUNS="p25:$(( l - 120 )):dx=2.5e-6,fe_mesh=lattice" bash tools/gpu_runs.sh
l=$(left)
if [ "$l" -gt 50 ]; then  # the tool's output to /tmp first: a killed tool's children must not write into $OUT
  timeout -k 5 $(( l - 25 )) python3 -m tools.bench_solid --mesh droplet --dx 5e-6 --device cuda --host-max 1e6 \
    > /tmp/solid.txt 2>&1
  echo "rc=$? at $(( $(date +%s) - t0 )) s" >> /tmp/solid.txt
  grep -v "^Module " /tmp/solid.txt > "$OUT/solid.txt"
fi
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
