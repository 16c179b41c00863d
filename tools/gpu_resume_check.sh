#!/usr/bin/env bash
# Issue 12 item 6 on a GPU: a run that spans several calls. The 2D droplet on CUDA (FE on the device) run whole
# (A), and the same run stopped twice by SIGTERM (as a call's time limit or a batch system would) and resumed
# each time with `warpsph resume` (B), then A and B compared: steps, peak von Mises, peak surface temperature,
# fluid lost. CUDA sums in atomics are not ordered, so B is compared with A to a tolerance, not bit for bit.
# About 1-2 min on an H100 (kernels compiled). After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"].
# Result: $OUT/resume.txt (or /tmp/resume.txt without $OUT).
set -u
export WARP_CACHE_PATH=${WARP_CACHE_PATH:-/tmp/warp-kernels} WARPSPH_CACHE=${WARPSPH_CACHE:-$PWD/.gpu/cache}
res=${OUT:-/tmp}/resume.txt
d=$(mktemp -d /tmp/resume.XXXX)
DEVICE=${DEVICE:-cuda}   # DEVICE=cpu tries the script here (the FE then on the host)
common=(--device "$DEVICE" --set dim=2 --set dx=${DX:-6.25e-6} --set end_time=1.0 --set plots=false --no-progress)
[ "$DEVICE" = cpu ] || common+=(--set fe_device=cuda)
{
  echo "== A: whole"
  s0=$(date +%s)
  python3 -m warpsph run droplet_impact "${common[@]}" --out "$d/A" 2>&1 | tail -n 1
  wall=$(( $(date +%s) - s0 )); t1=$(( wall * 6 / 10 > 4 ? wall * 6 / 10 : 4 )); t2=$(( wall * 4 / 10 > 4 ? wall * 4 / 10 : 4 ))
  echo "A: ${wall} s; B: SIGTERM after ${t1} s, resumed, SIGTERM after ${t2} s, resumed to the end"
  timeout -s TERM $t1 python3 -m warpsph run droplet_impact "${common[@]}" --checkpoint-every 1 --out "$d/B" 2>&1 | tail -n 2
  echo "rc=${PIPESTATUS[0]}"
  timeout -s TERM $t2 python3 -m warpsph resume "$d/B" --no-progress --checkpoint-every 1 2>&1 | tail -n 2
  echo "rc=${PIPESTATUS[0]}"
  python3 -m warpsph resume "$d/B" --no-progress 2>&1 | tail -n 2
  echo "rc=${PIPESTATUS[0]}"
  python3 - "$d/A" "$d/B" <<'PY'
import json, sys
a, b = (json.load(open(f"{d}/summary.json")) for d in sys.argv[1:3])
print("status", a["status"], b["status"], "| steps", a["steps"], b["steps"], "| before resume", b.get("steps_before_resume"))
for key in ("peak_von_mises_pa", "final_peak_surface_temperature_c", "fluid_lost_mass_fraction"):
    va, vb = a.get(key), b.get(key)
    if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
        print(f"{key}: A {va:.9g}  B {vb:.9g}  rel {abs(vb - va) / max(abs(va), 1e-300):.2e}")
    else:
        print(f"{key}: A {va!r}  B {vb!r}")
print("B run.log:", [l.strip()[:90] for l in open(f"{sys.argv[2]}/run.log") if "resumed" in l or "interrupted" in l])
PY
} > "$res" 2>&1
cat "$res"
