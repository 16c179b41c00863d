"""Experiment: delta-SPH on during the first T_SWITCH s, then off (artificial viscosity throughout)."""
import sys, time, json, argparse
import numpy as np
from tools import hydrostatic_long as hl
from cases import hydrostatic
from warpsph.model import FLUID
from warpsph.scene import make_params
from warpsph.simulation import Simulation
t_switch, av, steps, every = float(sys.argv[1]), sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
ns = argparse.Namespace(numerics=[f"artificial_viscosity={av}"], fluid=[], stepping=[], periodic_x=False, stagger_top=False, hex=False, device="cpu")
params = make_params(hydrostatic.Params, strings=sys.argv[5:])
scene = hl._build(params, ns)
m = scene.model
fl = m.kind.numpy() == FLUID
x0 = m.particles.positions[fl].copy(); dx, H = params.dx, params.depth
class Done(Exception): pass
late = []; refs = []
def mon(sim, state, diag):
    if state.time >= t_switch and float(m.params.delta) != 0.0:
        m.params.delta = m.kernels.REAL(0.0); print("delta off at", state.time, flush=True)
    if sim.steps % every == 0:
        x = state.x.numpy().astype(np.float64)[fl]; p = sim.solver.pressure_of(state)[fl]
        pr = 1000*9.81*(H - x[:,1]); v = state.v.numpy().astype(np.float64)[fl]
        if sim.steps >= 0.75*steps: late.append(p); refs.append(pr)
        e = np.sqrt(np.mean((p-pr)**2)/np.mean(pr**2)); d = np.linalg.norm(x-x0,axis=1).max()/dx
        print(f"step {sim.steps} t {state.time:.2f} p_l2(y(t)) {e:.4f} drift {d:.3f} Ek {0.5*np.sum(m.mass.numpy()[fl]*np.sum(v**2,1)):.3g}", flush=True)
    if sim.steps >= steps: raise Done
sim = Simulation(m, 1e9, scene.time_stepping, None, monitors=scene.monitors + (mon,))
w = time.perf_counter()
try: sim.run()
except Done: pass
pm, rm = np.mean(late,0), np.mean(refs,0)
print("time-averaged p L2 (y(t))", np.sqrt(np.mean((pm-rm)**2)/np.mean(rm**2)), "wall", time.perf_counter()-w)
