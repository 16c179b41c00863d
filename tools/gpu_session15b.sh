#!/usr/bin/env bash
# Session 15's second GPU call (<= $BUDGET s, default 570): the resume check again (tools/gpu_resume_check.sh, its
# SIGTERMs now sent after a new checkpoint: the first call's timed signals came after B had finished), then the
# finest level of the resolution study on the G mesh of tools/gpu_session15.sh (dx = 1.25 um: 268,083 fluid and
# ~1.5e6 solid particles, 1,745,625 FE dofs, the device FE with the column smoother) with all that is left (cut
# at its limit, SIGTERM: it stops after the step and writes the summary so far). After the PREFIX line of
# ../shared/gpu/PREFIX, carry [".gpu"] (Poisson-disk sample n268083 in .gpu/cache). Results under $OUT:
# card.txt, resume.txt, runs.tar.gz, kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-570} - ($(date +%s) - t0) )); }
timeout -k 5 150 bash tools/gpu_resume_check.sh > /dev/null 2>&1; echo "resume check ended at $(( $(date +%s) - t0 )) s" >> "$OUT/resume.txt"
G=fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10,fe_surface_spacing=3.125e-7
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 10 )) RUNS="p125g:$(( l - 25 )):dx=1.25e-6,$G" bash tools/gpu_runs.sh
