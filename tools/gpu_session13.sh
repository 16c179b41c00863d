#!/usr/bin/env bash
# Session 13's second GPU call (<= $BUDGET s, default 560), for when the first (tools/gpu_session11.sh: float64,
# the paper case at dx = 2.5 um, low-speed points at D/dx = 32, SPHERIC, solid, pairs) has run: the rest of the
# resolution study of the paper's case (issue 10 item 6) on one FE mesh for every level, the decoupled graded mesh
# with 10 um lateral elements over the patch (fe_mesh=graded, fe_lateral_spacing=1e-5, fe_max_aspect=10: the
# lattice-tied mesh's rim peaks are point loads on single nodes, which grow as the element shrinks, and its dofs
# grow x8 per halving): dx = 5 um with and without the contact-heat model, 2.5 um, then 1.25 um (Poisson-disk
# sample n268083 in .gpu/cache) with what is left (a run cut at its limit gets SIGTERM: it stops after the step,
# keeps its checkpoint and writes the summary so far).
# After the PREFIX line of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT: card.txt, runs.tar.gz,
# kernels.tar.gz.
set -u
export WARP_CACHE_PATH=/tmp/warp-kernels WARPSPH_CACHE=$PWD/.gpu/cache && mkdir -p $WARP_CACHE_PATH
t0=$(date +%s)
left() { echo $(( ${BUDGET:-560} - ($(date +%s) - t0) )); }
# the top refined to 0.31 um (fe_surface_spacing, session 14): the FE then resolves the alumina's heated layer
# (3.1 um at 1.75 t_c) at every level, so what changes between levels is the particles' answer alone
G=fe_mesh=graded,fe_lateral_spacing=1e-5,fe_max_aspect=10,fe_surface_spacing=3.125e-7
l=$(left); SKIP_SMOKE=1 DEADLINE=$(( l - 25 )) \
  RUNS="p50g:80:dx=5e-6,$G p50gn:80:dx=5e-6,contact_heat=none,$G p25g:150:dx=2.5e-6,$G p125g:$(( l - 60 )):dx=1.25e-6,$G" \
  bash tools/gpu_runs.sh
