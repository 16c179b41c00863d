#!/usr/bin/env bash
# GPU session for issue 9 (substrate solve on the device). Run from the repo root on the GPU machine after the
# PREFIX line of ../shared/gpu/PREFIX; results under $OUT. Stages (space-separated in $STAGES):
#   bench    tools/bench_solid on the droplet mesh, host and device side by side ($DXS, $HOST_MAX)
#   coupled  the paper-resolution impact end to end with the FE on the GPU at 8 output times, twice: cold, then
#            with the assembly and AMG hierarchy from the on-disk cache ($COUPLED_SET: extra --set flags)
set -u
export WARPSPH_CACHE=${WARPSPH_CACHE:-$PWD/.gpu/cache}   # carried Poisson-disk samples; substrates go below it
nvidia-smi --query-gpu=name,memory.total --format=csv,noheader > "$OUT/card.txt"
for stage in ${STAGES:-bench}; do
  case "$stage" in
    bench)
      timeout "${BENCH_LIMIT:-300}" python3 -m tools.bench_solid --mesh droplet --dx "${DXS:-8e-6}" --device cuda \
        --host-max "${HOST_MAX:-6e5}" > "$OUT/bench_solid_droplet.json" 2> "$OUT/bench_solid.log"
      ;;
    coupled)  # lattice-tied FE mesh: cold (assembly, set-up, kernel compile), then from the caches; graded mesh
      for pass in ${COUPLED_PASSES:-cold:260:lattice cached:120:lattice graded:150:graded}; do
        IFS=: read -r name limit mesh <<< "$pass"
        /usr/bin/time -f "elapsed_s=%e max_rss_kb=%M" timeout "$limit" python3 -m warpsph run droplet_impact \
          --device cuda --set dx=2.5e-6 --set patch_layers=6 --set patch_width=4e-4 --set outputs=8 \
          --set fe_device=cuda --set fe_mesh=$mesh --set plots=false --set substrate_snapshots=false \
          ${COUPLED_SET:-} --out /tmp/coupled_$name > "/tmp/coupled_$name.out" 2>&1
        echo "rc=$?" >> "/tmp/coupled_$name.out"
        tr '\r' '\n' < "/tmp/coupled_$name.out" | grep -v "steps/s" | tail -c 5000 > "$OUT/coupled_$name.log"
        cp /tmp/coupled_$name/droplet_impact.json "$OUT/coupled_$name.json" 2>/dev/null
      done
      ;;
  esac
done
tail -c 1500 "$OUT"/*.log
