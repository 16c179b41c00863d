"""Experiment: packing pre-run for the hydrostatic tank (noise seed + damping), then drift from the packed state."""
import sys, time, json
import numpy as np
from cases import hydrostatic
from warpsph.model import FLUID
from warpsph.scene import make_params
from warpsph.simulation import Simulation
from warpsph.geometry import hydrostatic_density

amp, tau, t_pack, steps, every = (float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]))
extra = sys.argv[6:]
params = make_params(hydrostatic.Params, strings=extra)
scene = hydrostatic.build(params, "cpu")
m = scene.model
fl = m.kind.numpy() == FLUID
dx, H = params.dx, params.depth
rng = np.random.default_rng(1)
x = m.particles.positions.copy()
if amp > 0:
    x[fl, :2] += amp * dx * rng.uniform(-1, 1, (fl.sum(), 2))
    x[fl, 0] = np.clip(x[fl, 0], 0.05*dx, params.width-0.05*dx)
    x[fl, 1] = np.clip(x[fl, 1], 0.05*dx, H)
class Done(Exception): pass
ref = {}
def init(sim, state, diag):
    if sim.steps == 0 and not ref.get("init"):
        ref["init"] = 1
        xs = state.x.numpy(); xs[:] = x.astype(xs.dtype); state.x.assign(xs)
        rho = state.rho.numpy(); rho[fl] = hydrostatic_density(x[fl], m.fluid, hydrostatic.GRAVITY, H); state.rho.assign(rho)
def damp(sim, state, diag):
    if state.time < t_pack and sim.steps > 0:
        dt = state.time - damp.last
        state.v.assign(state.v.numpy() * np.exp(-dt / tau))
    damp.last = state.time
    if state.time >= t_pack and "x" not in ref:
        ref["x"] = state.x.numpy().astype(np.float64)[fl]; ref["step"] = sim.steps
        print(f"packed at step {sim.steps} t {state.time:.3f}", flush=True)
damp.last = 0.0
x00 = x[fl].astype(np.float64)
def mon(sim, state, diag):
    if sim.steps % every == 0:
        xs = state.x.numpy().astype(np.float64)[fl]
        v = state.v.numpy().astype(np.float64)[fl]
        p = sim.solver.pressure_of(state)[fl]
        pr = 1000*9.81*(H - xs[:,1])
        e = np.sqrt(np.mean((p-pr)**2)/np.mean(pr**2))
        d0 = np.linalg.norm(xs - x00, axis=1).max()/dx
        dp = np.linalg.norm(xs - ref["x"], axis=1).max()/dx if "x" in ref else float("nan")
        ek = 0.5*np.sum(m.mass.numpy()[fl]*np.sum(v**2,1))
        print(f"step {sim.steps} t {state.time:.3f} p_l2 {e:.4f} drift0 {d0:.3f} drift_pack {dp:.3f} Ek {ek:.3g}", flush=True)
    if sim.steps >= steps: raise Done
sim = Simulation(m, 1e9, scene.time_stepping, None, monitors=(init, damp, mon))
w = time.perf_counter()
try: sim.run()
except Done: pass
print("wall", time.perf_counter()-w)
