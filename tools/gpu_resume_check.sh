#!/usr/bin/env bash
# Issue 12 item 6 on a GPU: a run that spans several calls. The 2D droplet on CUDA (FE on the device) run whole
# (A), and the same run stopped twice by SIGTERM (as a call's time limit or a batch system would) and resumed
# each time with `warpsph resume` (B), then A and B compared: steps, peak von Mises, peak surface temperature,
# fluid lost. Each SIGTERM is sent once the run has written a (new) periodic checkpoint (--checkpoint-every 1 s)
# and stepped a second beyond it, so it lands mid-run however fast the card is (session 15's first try, timed
# from A's wall, let B finish before its first signal). CUDA sums in atomics are not ordered, so B is compared
# with A to a tolerance, not bit for bit. About 1 min on an H100 or H200 (kernels compiled). After the PREFIX
# line of ../shared/gpu/PREFIX, carry [".gpu"]. Result: $OUT/resume.txt (or /tmp/resume.txt without $OUT).
set -u
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernels} WARPSPH_CACHE=${WARPSPH_CACHE:-$PWD/.gpu/cache}
res=${OUT:-/tmp}/resume.txt
d=$(mktemp -d /tmp/resume.XXXX)
DEVICE=${DEVICE:-cuda}   # DEVICE=cpu tries the script here (the FE then on the host)
common=(--device "$DEVICE" --set dim=2 --set dx=${DX:-3.125e-6} --set plots=false --no-progress)
[ "$DEVICE" = cpu ] || common+=(--set fe_device=cuda)
ck=$d/B/checkpoint.npz
# run "$@" in the background; SIGTERM it 1 s after $ck is newer than it was at the start; print its exit status
stop_after_new_checkpoint() {
  local before; before=$(stat -c %Y.%N "$ck" 2>/dev/null || echo none)
  "$@" > "$d/segment.out" 2>&1 &
  local pid=$!
  while kill -0 $pid 2>/dev/null; do
    now=$(stat -c %Y.%N "$ck" 2>/dev/null || echo none)
    if [ "$now" != none ] && [ "$now" != "$before" ]; then sleep 1; kill -TERM $pid 2>/dev/null; break; fi
    sleep 0.1
  done
  wait $pid; local rc=$?
  tail -n 2 "$d/segment.out"; echo "rc=$rc"
}
{
  echo "== A: whole"
  s0=$(date +%s)
  python3 -m warpsph run droplet_impact "${common[@]}" --out "$d/A" 2>&1 | tail -n 1
  echo "A: $(( $(date +%s) - s0 )) s"
  echo "== B: stopped by SIGTERM 1 s after its first checkpoint, resumed, stopped 1 s after the next, resumed to the end"
  stop_after_new_checkpoint python3 -m warpsph run droplet_impact "${common[@]}" --checkpoint-every 1 --out "$d/B"
  stop_after_new_checkpoint python3 -m warpsph resume "$d/B" --no-progress --checkpoint-every 1
  python3 -m warpsph resume "$d/B" --no-progress 2>&1 | tail -n 2
  echo "rc=${PIPESTATUS[0]}"
  python3 - "$d/A" "$d/B" <<'PY'
import json, sys
a, b = (json.load(open(f"{d}/summary.json")) for d in sys.argv[1:3])
print("status", a["status"], b["status"], "| steps", a["steps"], b["steps"], "| B's last segment from step",
      b.get("steps_before_resume"), "t =", b.get("resumed_at_s"))
for key in ("peak_von_mises_pa", "final_peak_surface_temperature_c", "fluid_lost_mass_fraction", "final_wetted_diameter_m"):
    va, vb = a.get(key), b.get(key)
    if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
        print(f"{key}: A {va:.9g}  B {vb:.9g}  rel {abs(vb - va) / max(abs(va), 1e-300):.2e}")
    else:
        print(f"{key}: A {va!r}  B {vb!r}")
print("B run.log:", [l.strip()[24:140] for l in open(f"{sys.argv[2]}/run.log") if "resum" in l or "interrupt" in l or "stopp" in l])
PY
} > "$res" 2>&1
cat "$res"
