import os
import sys

import warp as wp

wp.config.quiet = True
# the tests run on the CPU; WARPSPH_TEST_DEVICE=cuda runs the same tests on a GPU
DEVICE = os.environ.get("WARPSPH_TEST_DEVICE", "cpu")
sys.path.insert(0, os.path.dirname(__file__))


def stepped_solver(case, steps, device="cpu", **params):
    """(solver, state) after ``steps`` fixed steps (dt: the adaptive limit at the start) of registered ``case``
    built with ``params`` on ``device``."""
    from warpsph.app import build_case
    from warpsph.solver import Solver, TimeStepping

    m = build_case(case, device, **params).model
    solver = Solver(m)
    a, b = m.initial_state(), m.empty_state()
    solver.initialize(a)
    dt = solver.stable_dt(solver.diagnostics(a), TimeStepping())
    for _ in range(steps):
        solver.step(a, b, dt)
        a, b = b, a
    return solver, a
