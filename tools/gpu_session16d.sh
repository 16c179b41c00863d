#!/usr/bin/env bash
# Issue 11's third GPU call (<= $BUDGET s, default 540), after gpu_session16c.sh, with every module compiled there
# (.gpu/kernels): the droplet at dx = 2.5 um (SPH only to 0.5 t_c, per-kernel times; tools/profile_steps now counts
# each kernel's first launch apart) in build order / cell order, without and with the neighbour lists (a column or
# a row per particle); the README's paper-resolution run (FE on the device) without and with the lists
# (WARPSPH_REUSE_PAIRS), the second on a warm substrate cache; SPHERIC dp = 0.02 with the lists in both layouts.
# After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, spheric.jsonl, profiles.txt, runs.tar.gz, kernels.tar.gz.
# Ran at 4024bfa; the column layout and its --pair-columns flag were removed at 6ed7e12 (measured no faster).
BUDGET_DEFAULT=540; . tools/gpu_lib.sh
B="--steps 100 --warmup 10"
profile build-order 60 --set cell_order=false --reuse-pairs off
profile cell-order 60 --reuse-pairs off
profile cell-order+columns 60 --reuse-pairs on --pair-columns on
profile cell-order+rows 60 --reuse-pairs on --pair-columns off
spheric 40 --dp 0.02 $B --reuse-pairs on --pair-columns on
spheric 40 --dp 0.02 $B --reuse-pairs on --pair-columns off
# the README's paper-resolution line (tools/gpu_runs.sh's p25): lists off (the default), then on
l=$(left); [ "$l" -gt 110 ] && WARPSPH_REUSE_PAIRS=off SKIP_SMOKE=1 DEADLINE=100 RUNS="p25:90:dx=2.5e-6" bash tools/gpu_runs.sh
mv /tmp/gpuruns/keep/p25 /tmp/gpuruns/keep/p25_lists_off 2>/dev/null
l=$(left); [ "$l" -gt 100 ] && WARPSPH_REUSE_PAIRS=on SKIP_SMOKE=1 DEADLINE=$(( l - 10 < 100 ? l - 10 : 100 )) \
  RUNS="p25:90:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 runs done at $(( $(date +%s) - t0 )) s"
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
