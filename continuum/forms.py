"""Weak forms of the 1D unidirectional flows, one per physical term.

Momentum balance across the layer (coordinate ``x`` = z for the incline, y for the column)::

    rho du/dt = d tau/dx + f,       tau = tau(du/dx, P(x))

tested with ``v`` vanishing on the no-slip boundaries; the stress-free surface (incline) and
the symmetry plane need no boundary term. The coefficients (``rho``, ``f``, and ``tau`` and its
tangent at the current iterate) arrive at the quadrature points through ``w``.
"""

from __future__ import annotations

from skfem import BilinearForm, LinearForm


@BilinearForm
def inertia(u, v, w):
    """``rho u v``: the mass of the moving material [kg/m^3] (grains, plus entrained fluid)."""
    return w["rho"] * u * v


@LinearForm
def body_force(v, w):
    """``f v``: the driving body force along the flow [N/m^3] (weight, or buoyant weight)."""
    return w["f"] * v


@LinearForm
def internal_stress(v, w):
    """``tau dv/dx``: the shear stress of the law at the current shear rate [Pa]."""
    return w["tau"] * v.grad[0]


@BilinearForm
def stress_tangent(u, v, w):
    """``(d tau/d gdot) du/dx dv/dx``: the Newton tangent of :func:`internal_stress`."""
    return w["dtau"] * u.grad[0] * v.grad[0]
