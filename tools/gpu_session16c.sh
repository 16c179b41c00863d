#!/usr/bin/env bash
# Issue 11's second GPU call (<= $BUDGET s, default 540), after gpu_session16b.sh: the neighbour lists in the
# GPU layout (a column per particle, Solver.pair_columns) on SPHERIC Test 2 (dp = 0.02 / 0.01 / 0.006) and on the
# droplet at dx = 2.5 um (SPH only to 0.5 t_c, per-kernel times); the README's paper-resolution run on the
# particles in cell order (issue 9's end-to-end wall, FE on the device); the largest SPHERIC that fits (dp =
# 0.003, ~3.9e7 particles). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, spheric.jsonl, profiles.txt, runs.tar.gz, kernels.tar.gz.
# Ran at 8e1b40a; the column layout and its --pair-columns flag were removed at 6ed7e12 (measured no faster).
BUDGET_DEFAULT=540; . tools/gpu_lib.sh
B="--steps 100 --warmup 10"
spheric 60 --dp 0.02 $B --reuse-pairs on --pair-list-gib 16
profile cell-order+columns 100 --reuse-pairs on
profile cell-order 100 --reuse-pairs off
spheric 60 --dp 0.01 $B --reuse-pairs on --pair-list-gib 16
spheric 90 --dp 0.006 $B --reuse-pairs on --pair-list-gib 16
# the README's paper-resolution line (tools/gpu_runs.sh's p25), particles in cell order, FE on the device
l=$(left); [ "$l" -gt 160 ] && SKIP_SMOKE=1 DEADLINE=140 RUNS="p25:130:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 done at $(( $(date +%s) - t0 )) s"
spheric 170 --dp 0.003 --steps 10 --warmup 3
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
