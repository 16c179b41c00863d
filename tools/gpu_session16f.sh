#!/usr/bin/env bash
# The re-sorting of the fluid into cell order during a run (Numerics.reorder_interval; SPHERIC's default 20) on
# the GPU (<= $BUDGET s, default 330): SPHERIC Test 2 at dp = 0.02 to t = 1.5 s (the column has hit the obstacle
# and the far wall, the water mixed), through Simulation.run (tools/profile_steps, no per-launch sync), re-sorted
# every 20 steps and never; the ms/step of the run's last fifth is the number to compare. After the PREFIX line
# of ../shared/gpu/PREFIX, carry [".gpu"]. Results under $OUT: card.txt, profiles.txt, kernels.tar.gz.
BUDGET_DEFAULT=330; . tools/gpu_lib.sh
# on CUDA: the 2D dam break re-sorted every 3 steps against the unsorted run (float64, 36 steps, as
# tests/test_reorder.py on the CPU)
timeout 90 python3 - >> "$OUT/profiles.txt" 2>&1 <<'PY'
import os, numpy as np, warp as wp
DEV = os.environ.get("CHECK_DEVICE", "cuda")
from warpsph.app import build_case
from warpsph.solver import Solver, TimeStepping
def run(k):
    m = build_case("dam_break", DEV, dim=2, resolution=10, precision="float64", reorder_interval=k).model
    s = Solver(m); a, b = m.initial_state(), m.empty_state(); s.initialize(a)
    dt = s.stable_dt(s.diagnostics(a), TimeStepping())
    for step in range(1, 37):
        s.step(a, b, dt); a, b = b, a
        if k and step % k == 0:
            s.reorder(a, b)
    return s, a
p, s0 = run(0); q, s1 = run(3)
back = np.argsort(q.order.numpy())
err = {f: float(np.abs(getattr(s1, f).numpy()[back] - getattr(s0, f).numpy()).max() / np.abs(getattr(s0, f).numpy()).max())
       for f in ("x", "v", "rho")}
print(DEV, "reorder check: relative max differences", err, "moved:", int((q.order.numpy() != np.arange(q.model.n)).sum()),
      "ok" if max(err.values()) < 1e-9 else "FAILED")
PY
reorder_ab 0.02 1.5
nvidia-smi --query-gpu=name,memory.used --format=csv,noheader >> "$OUT/card.txt"
tar czf "$OUT/kernels.tar.gz" -C "$WARP_CACHE_PATH" .
