#!/usr/bin/env bash
# The session's last GPU call (<= $BUDGET s, default 540), on the defaults chosen from gpu_session16b-d.sh
# (particles in cell order, neighbour lists on every device): the README's paper-resolution run (FE on the device)
# on a cold and then a warm substrate cache (issue 9's end-to-end wall), SPHERIC dp = 0.01, and where the whole
# SPH-only run of that case spends its time (tools/profile_steps --sync, every step to t_end).
# After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Results under $OUT: card.txt, spheric.jsonl, profiles.txt, runs.tar.gz, kernels.tar.gz.
BUDGET_DEFAULT=540; . tools/gpu_lib.sh
SKIP_SMOKE=1 DEADLINE=160 RUNS="p25:90:dx=2.5e-6 p25warm:70:dx=2.5e-6" bash tools/gpu_runs.sh
echo "p25 runs done at $(( $(date +%s) - t0 )) s"
spheric 40 --dp 0.01 --steps 100 --warmup 10
l=$(left); [ "$l" -gt 50 ] && { echo "== whole run (SPH only, --sync)"; timeout $(( l - 15 )) python3 -m tools.profile_steps \
  droplet_impact --device cuda --sync --set dx=2.5e-6 --set patch_layers=6 --set solve_substrate=false \
  --set plots=false 2>&1 | grep -v "^Module \|^Warp CUDA\|^   \|^Warp 1"; echo "rc=${PIPESTATUS[0]}"; } >> "$OUT/profiles.txt"
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
