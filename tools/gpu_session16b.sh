#!/usr/bin/env bash
# Issue 11's throughput A/B in one GPU call (<= $BUDGET s, default 540): particles stored in cell order
# (`cell_order`, the cases' parameter), the rates pass replaying the moments pass's neighbours (`--reuse-pairs`)
# and the hash-grid cell size (`--cell-ratio`), on SPHERIC Test 2 (tools/bench_spheric, dp = 0.02 / 0.01 /
# 0.006) and on the paper's droplet at dx = 2.5 um (tools/profile_steps, SPH only, per-kernel times with a
# synchronization after every launch). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, spheric.jsonl (one JSON line per variant), profiles.txt, kernels.tar.gz.
BUDGET_DEFAULT=540; . tools/gpu_lib.sh
B="--steps 100 --warmup 10"
# SPHERIC dp = 0.02 (252,696 particles): the build order, then cell order, with and without the pair lists,
# two cell sizes
spheric 60 --dp 0.02 $B --set cell_order=false --reuse-pairs off
spheric 60 --dp 0.02 $B --reuse-pairs off
spheric 90 --dp 0.02 $B --reuse-pairs on --pair-list-gib 16
spheric 60 --dp 0.02 $B --reuse-pairs off --cell-ratio 0.5
spheric 60 --dp 0.02 $B --reuse-pairs on --pair-list-gib 16 --cell-ratio 0.5
# the droplet at dx = 2.5 um (417,564 particles), SPH only to 0.5 t_c: build order, cell order, pair lists
profile build-order 100 --set cell_order=false --reuse-pairs off
profile cell-order 100 --reuse-pairs off
profile cell-order+pairs 100 --reuse-pairs on
# SPHERIC dp = 0.01 (1,315,860) and 0.006 (~5e6)
spheric 60 --dp 0.01 $B --reuse-pairs off
spheric 60 --dp 0.01 $B --reuse-pairs on --pair-list-gib 16
spheric 90 --dp 0.006 $B --reuse-pairs off
spheric 90 --dp 0.006 $B --reuse-pairs on --pair-list-gib 16
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
