"""Time the parts of one step of the droplet impact case (before contact): fluid step, heat step and each heat
pass, with a device synchronization around 5 repetitions.

    python3 -m tools.profile_droplet --device cpu --set operator=corrected
"""

import argparse
import json
import time


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--device", default=None)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    import warp as wp

    from cases import droplet_impact
    from warpsph.scene import make_params
    from warpsph.solver import Solver

    params = make_params(droplet_impact.Params, strings=args.set)
    t0 = time.perf_counter()
    scene = droplet_impact.build(params, args.device)
    build_s = time.perf_counter() - t0
    m = scene.model
    state, spare = m.initial_state(), m.empty_state()
    solver = Solver(m)
    solver.initialize(state)
    dt = 0.1 * m.h / (m.fluid.sound_speed + params.impact_velocity)

    def timed(f):
        f()
        wp.synchronize()
        start = time.perf_counter()
        for _ in range(args.repeat):
            f()
        wp.synchronize()
        return 1e3 * (time.perf_counter() - start) / args.repeat

    out = {"device": m.device, "particles": m.n, "operator": params.operator, "build_s": build_s,
           "ms_step": timed(lambda: solver.step(state, spare, dt)),
           "ms_fluid": timed(lambda: solver._fluid_step(state, spare, dt)),
           "ms_heat": timed(lambda: solver._heat_step(state, spare, dt)),
           "ms_diagnostics": timed(lambda: solver.diagnostics(spare))}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
