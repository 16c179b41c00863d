"""Does an FE solve overlap the SPH stepping on the CPU? Thread against forked process (issue 9 item 5).

    python3 -m tools.bench_fe_overlap [STEPS]

Builds the droplet impact's 3D CPU scene with the 0.4 mm patch of the earlier timings, steps it into contact,
then times STEPS SPH steps alone, one FE solve alone (its loads plus a thermal layer, cold start), and both at
once with the solve in a thread and in a forked process (what ``warpsph.fe_worker`` does). The CPU may be
shared: the load average is printed before and after.
"""

import multiprocessing as mp
import os
import sys
import threading
import time

import numpy as np


def main(n_steps: int = 60):
    import warp as wp

    wp.config.quiet = True
    from cases import droplet_impact
    from warpsph import fe_worker
    from warpsph.scene import make_params
    from warpsph.simulation import Simulation

    scene = droplet_impact.build(make_params(droplet_impact.Params, {"plots": False, "patch_width": 4e-4}), "cpu")
    sim = Simulation(scene.model, scene.t_end, scene.time_stepping, scene.output_interval)
    solver, states = sim.solver, [sim.state, scene.model.empty_state()]
    solver.initialize(states[0])
    coupling = scene.extra["coupling"]
    sub = coupling.substrate

    def steps(n):
        t0 = time.perf_counter()
        for _ in range(n):
            solver.step(states[0], states[1], 2e-9)
            states.reverse()
            solver.diagnostics(states[0])
        return time.perf_counter() - t0

    steps(30)  # into contact
    forces, rise = coupling.nodal_loads(solver, states[0])
    rise = rise + 5.0 * np.exp(sub.mesh.nodes[:, -1] / 1e-5)
    job = fe_worker.Job(0, 0.0, None, forces, rise)

    def solve_once():
        sub._u[:] = 0.0  # cold start every time
        t0 = time.perf_counter()
        fe_worker._solve(sub, job)
        return time.perf_counter() - t0

    print("load average", os.getloadavg())
    alone = steps(n_steps)
    fe = solve_once()
    print(f"SPH alone: {n_steps} steps {alone:.2f} s; FE solve alone {fe:.2f} s; one after the other {alone + fe:.2f} s")
    out = {}
    thread = threading.Thread(target=lambda: out.update(t=solve_once()))
    t0 = time.perf_counter()
    thread.start()
    sph = steps(n_steps)
    thread.join()
    print(f"thread:  SPH {sph:.2f} s, FE {out['t']:.2f} s, both {time.perf_counter() - t0:.2f} s")
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    t0 = time.perf_counter()
    proc = ctx.Process(target=lambda: queue.put(solve_once()))
    proc.start()
    sph = steps(n_steps)
    fe = queue.get()
    proc.join()
    print(f"process: SPH {sph:.2f} s, FE {fe:.2f} s, both {time.perf_counter() - t0:.2f} s")
    print("load average", os.getloadavg())


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 60)
