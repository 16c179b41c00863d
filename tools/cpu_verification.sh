#!/usr/bin/env bash
# Regenerate the CPU verification tables in docs/results/ (about 10 minutes on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p docs/results
run() { name=$1; shift; echo "== $name" >&2; python3 -m warpsph verify "$@" --device cpu --json > "docs/results/$name.json"; }
run hydrostatic_cpu hydrostatic
run poiseuille_cpu poiseuille --levels 10,20,40
run poiseuille_cpu_f64 poiseuille --levels 10,20,40 --precision float64
run dam_break_cpu dam_break --levels 10,20,40
run heat_laplacian_cpu heat_laplacian --precision float64
run heat_rod_cpu heat_rod --levels 40,80,160
run heat_contact_cpu heat_contact --levels 1,2,4
run fem_cpu fem
