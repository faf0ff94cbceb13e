"""Assembly of a 1D unidirectional flow: a scikit-fem basis, the law, densities and pressure.

A :class:`FlowProblem` knows nothing of slopes or walls: :mod:`continuum.incline` and
:mod:`continuum.column` build one, :mod:`continuum.newton` and :mod:`continuum.transient` solve it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementLineP1, ElementLineP2, MeshLine

from continuum import forms
from continuum.stress import FlowStress


def lagrange_basis(mesh: MeshLine, order: int) -> Basis:
    """P1 or P2 Lagrange basis with a Gauss rule exact to degree ``2 order + 2``."""
    element = ElementLineP1() if order == 1 else ElementLineP2()
    return Basis(mesh, element, intorder=2 * order + 2)


@dataclass(frozen=True)
class FlowProblem:
    """``rho du/dt = d tau(du/dx, P(x))/dx + f`` on a line, ``u = 0`` on ``fixed`` dofs.

    ``inertial_density`` [kg/m^3] multiplies the acceleration, ``body_force`` [N/m^3] drives the
    flow, ``pressure`` [Pa] is a function of the coordinate [m] (evaluated at quadrature points).
    """

    basis: Basis
    stress: FlowStress
    inertial_density: float
    body_force: float
    pressure: Callable[[np.ndarray], np.ndarray]
    fixed: np.ndarray
    probe: int  #: dof whose velocity is reported (free surface, channel centre)
    length: float  #: extent of the domain [m] (for depth or width averages)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    #: cache entries that do not depend on the driving (body force, pressure)
    _GEOMETRIC = ("M", "free", "wts", "bstart", "bend")

    def with_driving(
        self, body_force: float, pressure: Callable[[np.ndarray], np.ndarray]
    ) -> FlowProblem:
        """The same mesh, basis and law under another driving (e.g. a new slope).

        Keeps what does not depend on the driving (mass matrix, weights, dof sets), so that it is
        cheap to call between time steps.
        """
        keep = {k: v for k, v in self._cache.items() if k in self._GEOMETRIC}
        return dataclasses.replace(self, body_force=float(body_force), pressure=pressure, _cache=keep)

    # -- things assembled once --------------------------------------------------------------
    @property
    def quadrature_pressure(self) -> np.ndarray:
        """P at the quadrature points, shape (elements, points)."""
        if "P" not in self._cache:
            x = np.asarray(self.basis.global_coordinates())[0]
            self._cache["P"] = np.asarray(self.pressure(x), dtype=float)
        return self._cache["P"]

    @property
    def mass(self) -> sp.csr_matrix:
        """The inertia matrix (:func:`continuum.forms.inertia`)."""
        if "M" not in self._cache:
            rho = np.full(self.quadrature_pressure.shape, self.inertial_density)
            self._cache["M"] = forms.inertia.assemble(self.basis, rho=rho).tocsr()
        return self._cache["M"]

    @property
    def load(self) -> np.ndarray:
        """The body-force vector (:func:`continuum.forms.body_force`)."""
        if "F" not in self._cache:
            f = np.full(self.quadrature_pressure.shape, self.body_force)
            self._cache["F"] = forms.body_force.assemble(self.basis, f=f)
        return self._cache["F"]

    @property
    def free(self) -> np.ndarray:
        """Dofs without a Dirichlet condition."""
        if "free" not in self._cache:
            self._cache["free"] = np.setdiff1d(np.arange(self.basis.N), self.fixed)
        return self._cache["free"]

    @property
    def weights(self) -> np.ndarray:
        """``int phi_i dx`` for every dof: ``weights @ u`` is the integral of u."""
        if "wts" not in self._cache:
            ones = np.ones(self.quadrature_pressure.shape)
            self._cache["wts"] = forms.body_force.assemble(self.basis, f=ones)
        return self._cache["wts"]

    # -- things assembled at every Newton iterate -------------------------------------------
    def shear_rate(self, u: np.ndarray) -> np.ndarray:
        """``du/dx`` at the quadrature points [1/s]."""
        return self.basis.interpolate(u).grad[0]

    def internal_force(self, u: np.ndarray) -> np.ndarray:
        """The stress vector (:func:`continuum.forms.internal_stress`) at velocity ``u``."""
        tau = self.stress.stress(self.shear_rate(u), self.quadrature_pressure)
        return forms.internal_stress.assemble(self.basis, tau=tau)

    def tangent(self, u: np.ndarray) -> sp.csr_matrix:
        """The stress tangent (:func:`continuum.forms.stress_tangent`) at velocity ``u``."""
        dtau = self.stress.tangent(self.shear_rate(u), self.quadrature_pressure)
        return forms.stress_tangent.assemble(self.basis, dtau=dtau).tocsr()

    def jacobian(self, u: np.ndarray, mass_coefficient: float = 0.0) -> sp.csr_matrix:
        """``mass_coefficient M + tangent(u)``: the Newton matrix of a time step (or a steady state)."""
        K = self.tangent(u)
        return K + self.mass * mass_coefficient if mass_coefficient else K

    def boundary_shear_rate(self, u: np.ndarray, at_start: bool) -> float:
        """``du/dx`` [1/s] at the first (``at_start``) or last mesh point, one-sided in its element."""
        mesh = self.basis.mesh
        key = "bstart" if at_start else "bend"
        if key not in self._cache:
            ref = np.array([[0.0 if at_start else 1.0]])
            self._cache[key] = Basis(mesh, self.basis.elem, quadrature=(ref, np.array([1.0])))
        end = self._cache[key]
        element = int(np.argmin(mesh.p[0, mesh.t[0]])) if at_start else int(np.argmax(mesh.p[0, mesh.t[1]]))
        return float(end.interpolate(u).grad[0][element, 0])

    def reaction(self, u: np.ndarray, acceleration: np.ndarray | None = None) -> float:
        """The consistent stress on the fixed boundary [Pa]: ``-sum`` of the fixed dofs' residual.

        Testing the weak form with ``v = 1`` shows that it equals ``int f - int rho du/dt``.
        """
        r = self.internal_force(u) - self.load
        if acceleration is not None:
            r = r + self.mass @ acceleration
        return float(-r[self.fixed].sum())

    # -- diagnostics ------------------------------------------------------------------------
    def mean(self, u: np.ndarray) -> float:
        """The average of u over the domain."""
        return float(self.weights @ u) / self.length

    def max_number(self, u: np.ndarray) -> float:
        """The largest inertial (viscous) number of the state at the quadrature points."""
        x, _ = self.stress.numbers(self.shear_rate(u), self.quadrature_pressure)
        return float(np.max(x))

    def max_friction(self, u: np.ndarray) -> float:
        """The largest friction coefficient of the law over the loaded part of the state.

        Points where the pressure is below half its maximum are left out: at a free surface
        ``P -> 0`` and the law's friction at the discrete shear rate there says nothing about the
        flow (in a steady incline the friction is ``tan(zeta)`` at every depth, so the loaded
        half of the layer carries the same information). With a uniform pressure (the column)
        every point counts.
        """
        p = self.quadrature_pressure
        loaded = p >= 0.5 * np.max(p)
        mu = self.stress.friction(self.shear_rate(u), p)
        return float(np.max(mu[loaded]))
