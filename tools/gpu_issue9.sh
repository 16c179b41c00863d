#!/usr/bin/env bash
# GPU session for issue 9 (substrate solve on the device). Run from the repo root on the GPU machine after the
# PREFIX line of ../shared/gpu/PREFIX; results under $OUT.
#   stage bench: tools/bench_solid on the droplet mesh, host and device side by side
set -u
stage=${1:-bench}
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader > "$OUT/card.txt"
git log -1 --format=%H > "$OUT/commit.txt" 2>/dev/null || true
case "$stage" in
  bench)
    timeout 560 python3 -m tools.bench_solid --mesh droplet --dx "${DXS:-8e-6,4e-6,2.5e-6}" --device cuda \
      --host-max "${HOST_MAX:-6e5}" > "$OUT/bench_solid_droplet.json" 2> "$OUT/bench_solid.log"
    ;;
esac
tail -c 3000 "$OUT"/*.log
