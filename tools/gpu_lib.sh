# Shared set-up of the session GPU calls (tools/gpu_session16b.sh onwards), sourced from the repo root on the GPU
# machine after the PREFIX line: the compiled kernels seeded from .gpu/kernels, card.txt, a budget clock
# (left: seconds of $BUDGET left), and two helpers that skip what the budget cannot hold:
#   spheric LIMIT ARGS...       one tools.bench_spheric variant on CUDA, its JSON line (or its failure) into spheric.jsonl
#   profile NAME LIMIT ARGS...  tools.profile_steps of the droplet at dx = 2.5 um (SPH only, to 0.5 t_c, --sync) into
#                               profiles.txt
#   reorder_ab DP END_TIME      SPHERIC at DP to END_TIME through Simulation.run (tools.profile_steps, no sync),
#                               re-sorted every 20 steps and never, into profiles.txt (the last fifth's ms/step)
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache
mkdir -p $WARP_CACHE_PATH && { [ -d .gpu/kernels ] && cp -rn .gpu/kernels/. "$WARP_CACHE_PATH"/ 2>/dev/null; true; }
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader > "$OUT/card.txt"
t0=$(date +%s)
left() { echo $(( ${BUDGET:-${BUDGET_DEFAULT:-540}} - ($(date +%s) - t0) )); }
spheric() {  # spheric LIMIT ARGS...: one bench_spheric variant, its JSON line (or its failure) into spheric.jsonl
  local lim=$1; shift
  local l; l=$(left); [ "$l" -lt $(( lim + 30 )) ] && { echo "{\"skipped\": \"$*\"}" >> "$OUT/spheric.jsonl"; return; }
  timeout "$lim" python3 -m tools.bench_spheric --device cuda "$@" > /tmp/sph.out 2> /tmp/sph.err
  local rc=$?
  if [ $rc -eq 0 ]; then tail -n 1 /tmp/sph.out >> "$OUT/spheric.jsonl"
  else echo "{\"failed\": \"$*\", \"rc\": $rc, \"tail\": $(tail -c 400 /tmp/sph.err | python3 -c 'import json,sys; print(json.dumps(sys.stdin.read()))')}" >> "$OUT/spheric.jsonl"; fi
  echo "spheric $* rc=$rc at $(( $(date +%s) - t0 )) s"
}
profile() {  # profile NAME LIMIT ARGS...: tools.profile_steps of the droplet at dx = 2.5 um, SPH only
  local name=$1 lim=$2; shift 2
  local l; l=$(left); [ "$l" -lt $(( lim + 20 )) ] && { echo "== $name skipped" >> "$OUT/profiles.txt"; return; }
  { echo "== $name: $*"; timeout "$lim" python3 -m tools.profile_steps droplet_impact --device cuda --sync \
      --set dx=2.5e-6 --set patch_layers=6 --set solve_substrate=false --set plots=false --set end_time=0.5 "$@" \
      2>&1 | grep -v "^Module \|^Warp CUDA\|^   \|^Warp 1"; echo "rc=${PIPESTATUS[0]} at $(( $(date +%s) - t0 )) s"; } \
    >> "$OUT/profiles.txt"
  echo "profile $name done at $(( $(date +%s) - t0 )) s"
}
reorder_ab() {
  local dp=$1 end=$2 k l lim
  for k in 20 0; do
    l=$(left); [ "$l" -lt 40 ] && { echo "== reorder_interval=$k skipped" >> "$OUT/profiles.txt"; continue; }
    lim=$(( k > 0 ? l / 2 : l - 15 ))
    { echo "== spheric dp=$dp to $end s, reorder_interval=$k (limit ${lim} s)"; timeout "$lim" python3 -m \
        tools.profile_steps spheric_dambreak --device cuda --set dp=$dp --set end_time=$end --set reorder_interval=$k \
        2>&1 | grep -v "^Module \|^Warp CUDA\|^   \|^Warp 1"; echo "rc=${PIPESTATUS[0]} at $(( $(date +%s) - t0 )) s"; } \
      >> "$OUT/profiles.txt"
  done
}
