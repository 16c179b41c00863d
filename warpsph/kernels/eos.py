"""Equation of state (Eq. 5, Tait) and its inverse for the wall particles."""

import warp as wp

from . import REAL
from .types import FLUID, FluidParams


@wp.func
def tait_pressure(rho: REAL, p: FluidParams) -> REAL:
    """Eq. 5, Park & Zohdi 2019: p = rho0 c0^2 / gamma ((rho / rho0)^gamma - 1) + background pressure."""
    b = p.rho0 * p.c0 * p.c0 / p.gamma
    return b * (wp.pow(rho / p.rho0, p.gamma) - REAL(1.0)) + p.background_pressure


@wp.func
def tait_density(pressure: REAL, p: FluidParams) -> REAL:
    """Inverse of Eq. 5 (used for wall particles), clamped to rho >= 0.01 rho0 under strong tension."""
    b = p.rho0 * p.c0 * p.c0 / p.gamma
    ratio = wp.max((pressure - p.background_pressure) / b + REAL(1.0), REAL(1.0e-14))
    return p.rho0 * wp.pow(ratio, REAL(1.0) / p.gamma)


@wp.kernel(enable_backward=False)
def eos_pressure(rho: wp.array(dtype=REAL), kind: wp.array(dtype=wp.int32), p: FluidParams,
                 pressure: wp.array(dtype=REAL)):
    """Eq. 5 for every fluid particle (the initial fill of the pressure buffer)."""
    i = wp.tid()
    if kind[i] == FLUID:
        pressure[i] = tait_pressure(rho[i], p)
