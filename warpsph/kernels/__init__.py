"""Warp functions and kernels of the SPH step (Park & Zohdi 2019, Sections 2.1, 3.1-3.2, 4).

The package is written once against a scalar type ``REAL`` and loaded once per floating-point precision by
:func:`warpsph.precision.load_kernels`, which creates the package ``warpsph._kernels_<precision>`` with ``REAL``
(``wp.float32`` or ``wp.float64``) set before running this file; its submodules read it with
``from . import REAL``. Use ``load_kernels``, not ``import warpsph.kernels`` (which gives a third, float32 copy).

Conventions (SI units throughout):

* Positions are 3-vectors in 2D and 3D; a 2D scene has z = 0 everywhere and ``dim = 2``.
* ``h`` is the kernel's **support radius** (the paper's h = 3 dx): W(r) = 0 for r >= h.
* For particle i and neighbour j: r_ij = x_i - x_j, r = |r_ij|, e_ij = r_ij / r,
  grad_w = grad_i W_ij = W'(r) e_ij (W' <= 0), V_j = m_j / rho_j.

Modules: ``types`` (scalar, vector, parameter and particle-field structs), ``kernel_fn`` (Wendland kernel, Eqs.
22-23 renormalization, periodic images), ``eos`` (Eq. 5), ``momentum`` (Eqs. 14, 17, 18, Monaghan artificial
viscosity), ``continuity`` (Eqs. 19-21, Molteni & Colagrossi diffusion), ``walls`` (Adami et al. 2012),
``surface_tension`` (Eq. 10, adhesion), ``passes`` (the one neighbour loop, :func:`passes.neighbour_pass`, and the
Eq. 38 mass), ``fluid`` (the two fluid passes), ``integrate`` (kick-drift, monitor), ``heat`` (Eqs. 28-33),
``heat_passes`` (the two heat passes), ``heat_skip`` (which particles they skip), ``contact`` (contact heat
model), ``heat_contact_rates`` (heat_rates and contact_heat_rates fused), ``order`` (gathers by index, the
fluid's re-sorting into cell order). docs/architecture.md has the
equation -> function table.
"""

import warp as wp

REAL = globals().get("REAL", wp.float32)  # set by warpsph.precision.load_kernels

from .types import *  # noqa: E402,F401,F403
from .kernel_fn import *  # noqa: E402,F401,F403
from .eos import *  # noqa: E402,F401,F403
from .momentum import *  # noqa: E402,F401,F403
from .continuity import *  # noqa: E402,F401,F403
from .walls import *  # noqa: E402,F401,F403
from .surface_tension import *  # noqa: E402,F401,F403
from .passes import *  # noqa: E402,F401,F403
from .fluid import *  # noqa: E402,F401,F403
from .integrate import *  # noqa: E402,F401,F403
from .order import *  # noqa: E402,F401,F403
from .heat import *  # noqa: E402,F401,F403
from .heat_passes import *  # noqa: E402,F401,F403
from .heat_skip import *  # noqa: E402,F401,F403
from .contact import *  # noqa: E402,F401,F403
from .heat_contact_rates import *  # noqa: E402,F401,F403
