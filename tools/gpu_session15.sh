#!/usr/bin/env bash
# Session 15's first GPU call (<= $BUDGET s, default 560): issue 12 item 6 (a GPU run stopped twice by SIGTERM and
# resumed, against the whole run: tools/gpu_resume_check.sh), then the resolution study of the paper's case on
# one FE mesh at every level (issue 10 item 6; tools/gpu_session13.sh's G mesh: graded, 10 um lateral, aspect
# <= 10, top refined to 0.31 um) at dx = 5 and 2.5 um with the FE on the device (issue 9: its iterations on the
# refined mesh, which has no column smoother on the device), then bench_solid on CUDA (box meshes 1e5, 1e6
# dofs: per-solve device times) if anything is left. After the PREFIX line of ../shared/gpu/PREFIX, carry
# [".gpu"] (Poisson-disk samples in .gpu/cache). Results under $OUT: card.txt, resume.txt, runs.tar.gz,
# solid.txt, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-560} - ($(date +%s) - t0) )); }
timeout -k 5 160 bash tools/gpu_resume_check.sh > /dev/null 2>&1; echo "resume check ended at $(( $(date +%s) - t0 )) s" >> "$OUT/resume.txt"
G=fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10,fe_surface_spacing=3.125e-7
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 15 )) RUNS="p50g:80:dx=5e-6,$G p25g:$(( l - 110 )):dx=2.5e-6,$G" bash tools/gpu_runs.sh
l=$(left)
if [ "$l" -gt 50 ]; then  # the tool's output to /tmp first: a killed tool's children must not write into $OUT
  timeout -k 5 $(( l - 25 )) python3 -m tools.bench_solid --mesh box --sizes 1e5,1e6 --device cuda \
    --host-max 1e6 --direct-max 0 > /tmp/solid.txt 2>&1
  echo "rc=$? at $(( $(date +%s) - t0 )) s" >> /tmp/solid.txt
  grep -v "^Module " /tmp/solid.txt > "$OUT/solid.txt"
fi
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
