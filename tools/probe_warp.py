"""Probe which Warp language features this warp-lang version supports (run on the GPU machine's 1.5.1)."""

import json
import sys

import warp as wp

wp.init()
device = sys.argv[1] if len(sys.argv) > 1 else "cuda"
vec6 = wp.types.vector(length=6, dtype=wp.float32)
mat66 = wp.types.matrix(shape=(6, 6), dtype=wp.float32)
out = {"warp": wp.__version__}


def check(name, fn):
    try:
        out[name] = fn()
    except Exception as e:  # noqa: BLE001 - we want to know what failed
        out[name] = f"FAILED: {type(e).__name__}: {str(e)[:200]}"


def closure():
    def make(flag):
        @wp.kernel
        def k(a: wp.array(dtype=float)):
            i = wp.tid()
            if wp.static(flag):
                a[i] = 1.0
            else:
                a[i] = 2.0
        return k

    k1, k2 = make(True), make(False)
    a = wp.zeros(4, dtype=float, device=device)
    b = wp.zeros(4, dtype=float, device=device)
    wp.launch(k1, dim=4, inputs=[a], device=device)
    wp.launch(k2, dim=4, inputs=[b], device=device)
    return [float(a.numpy()[0]), float(b.numpy()[0])]


@wp.kernel
def comp_assign(a: wp.array(dtype=wp.mat33)):
    m = wp.mat33()
    m[1, 2] = 3.0
    v = wp.vec3()
    v[0] = 2.0
    a[0] = m + wp.outer(v, v)


def component_assign():
    a = wp.zeros(1, dtype=wp.mat33, device=device)
    wp.launch(comp_assign, dim=1, inputs=[a], device=device)
    return a.numpy()[0].tolist()


@wp.kernel
def mat6(a: wp.array(dtype=float)):
    I6 = wp.identity(n=6, dtype=wp.float32)
    e = I6[2]
    M = I6 * 2.0 + wp.outer(e, e)
    col = M * e
    a[0] = col[2] + wp.dot(M[2], e)


def mat66_ops():
    a = wp.zeros(1, dtype=float, device=device)
    wp.launch(mat6, dim=1, inputs=[a], device=device)
    return float(a.numpy()[0])


check("closure_static", closure)
check("component_assign", component_assign)
check("mat66_ops", mat66_ops)
print(json.dumps(out))
