"""Schematic memory kernels ``K(t) = K(Phi(t), t)``, each a small frozen dataclass.

A kernel knows its physics (``evaluate``) and how to hand itself to the time-doubling scheme
(``form``: the canonical ``e(t) * (c0 + c1*Phi + c2*Phi^2)`` of
:class:`constitutive.mct.time_doubling.KernelForm`). A new kernel of that shape needs no edit of
the solver.

Kernels here are the full memory term of the equation (the ``Omega^2 * m`` of eqMCT, or the
``K`` of the Brownian equation), so their couplings include every prefactor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from constitutive import _checks as chk
from constitutive.mct.time_doubling import (
    ENVELOPE_CONSTANT,
    ENVELOPE_EXPONENTIAL,
    ENVELOPE_GAUSSIAN,
    ENVELOPE_LORENTZIAN,
    KernelForm,
)

ADVECTION_FORMS = ("lorentzian", "gaussian")


def lorentzian_advection(x: ArrayLike, gamma_c: float) -> np.ndarray | float:
    """Lorentzian advection factor ``h(x) = 1/(1 + (x/gamma_c)^2)`` of the accumulated strain ``x``.

    Fuchs & Cates, Faraday Discuss. 123, 267 (2003) (the F12(gdot) model); docs/equations.md.
    """
    g = float(chk.positive("gamma_c", gamma_c))
    xx = np.asarray(x, dtype=float) / g
    return chk.scalar_or_array(1.0 / (1.0 + xx * xx))


def gaussian_advection(x: ArrayLike, gamma_c: float) -> np.ndarray | float:
    """Gaussian advection factor ``h(x) = exp(-(x/gamma_c)^2)`` (the paper's toy model, after eqVint)."""
    g = float(chk.positive("gamma_c", gamma_c))
    xx = np.asarray(x, dtype=float) / g
    return chk.scalar_or_array(np.exp(-xx * xx))


def _check_advection(advection: str) -> int:
    if advection == "lorentzian":
        return ENVELOPE_LORENTZIAN
    if advection == "gaussian":
        return ENVELOPE_GAUSSIAN
    raise ValueError(f"advection must be one of {ADVECTION_FORMS}, got {advection!r}")


@dataclass(frozen=True)
class F1Kernel:
    """Schematic F1 kernel ``K = v1 * Phi`` (Leutheusser 1984); glass transition at ``v1 = 1``."""

    v1: float

    def __post_init__(self) -> None:
        chk.nonnegative("v1", self.v1)
        chk.finite("v1", self.v1)

    def evaluate(self, phi: ArrayLike, t: ArrayLike = 0.0) -> np.ndarray | float:
        """``K(Phi)``; ``t`` is ignored (no explicit time dependence)."""
        return chk.scalar_or_array(self.v1 * np.asarray(phi, dtype=float))

    def form(self) -> KernelForm:
        """Canonical form for the time-doubling scheme."""
        return KernelForm(0.0, float(self.v1), 0.0)


@dataclass(frozen=True)
class ShearedF12Kernel:
    """Sheared F12 kernel ``K = prefactor * (v1*Phi + v2*Phi^2) * h(shear_rate * t)`` (docs/equations.md).

    With ``prefactor = Omega^2`` and ``v1, v2`` the effective couplings (``A(eps)`` included) this
    is ``Omega^2 * m`` of eqMCT in the schematic form; ``shear_rate = 0`` gives the quiescent F12
    model (Goetze 1984) whose glass line is ``v1 = (2 lam - 1)/lam^2, v2 = 1/lam^2``.
    ``h`` is :func:`lorentzian_advection` or :func:`gaussian_advection` with strain scale
    ``gamma_c``; the shear rate is in the same reduced units as the time.
    """

    v1: float
    v2: float
    shear_rate: float = 0.0
    gamma_c: float = 0.1
    advection: str = "lorentzian"
    prefactor: float = 1.0

    def __post_init__(self) -> None:
        for name in ("v1", "v2", "shear_rate"):
            chk.nonnegative(name, getattr(self, name))
            chk.finite(name, getattr(self, name))
        chk.positive("gamma_c", self.gamma_c)
        chk.positive("prefactor", self.prefactor)
        _check_advection(self.advection)

    def advection_factor(self, t: ArrayLike) -> np.ndarray | float:
        """``h(shear_rate * t)``."""
        x = self.shear_rate * np.asarray(t, dtype=float)
        if self.advection == "lorentzian":
            return lorentzian_advection(x, self.gamma_c)
        return gaussian_advection(x, self.gamma_c)

    def evaluate(self, phi: ArrayLike, t: ArrayLike = 0.0) -> np.ndarray | float:
        """``K(Phi, t)``."""
        p = np.asarray(phi, dtype=float)
        out = self.prefactor * (self.v1 * p + self.v2 * p * p) * self.advection_factor(t)
        return chk.scalar_or_array(np.asarray(out))

    def form(self) -> KernelForm:
        """Canonical form; the envelope scale is ``gamma_c / shear_rate`` (inf when unsheared)."""
        if self.shear_rate == 0.0:
            code, scale = ENVELOPE_CONSTANT, math.inf
        else:
            code, scale = _check_advection(self.advection), self.gamma_c / self.shear_rate
        return KernelForm(0.0, self.prefactor * self.v1, self.prefactor * self.v2, envelope=code, scale=scale)


def F12Kernel(v1: float, v2: float, prefactor: float = 1.0) -> ShearedF12Kernel:
    """The quiescent F12 kernel ``prefactor * (v1*Phi + v2*Phi^2)`` (Goetze 1984)."""
    return ShearedF12Kernel(v1, v2, 0.0, prefactor=prefactor)


@dataclass(frozen=True)
class ExponentialKernel:
    """Exponentially decaying kernel ``K(t) = strength * exp(-t/tau)``, independent of Phi.

    The memory equation is then linear and solvable by Laplace transform (a closed-form check).
    """

    strength: float
    tau: float

    def __post_init__(self) -> None:
        chk.nonnegative("strength", self.strength)
        chk.finite("strength", self.strength)
        chk.positive("tau", self.tau)

    def evaluate(self, phi: ArrayLike, t: ArrayLike = 0.0) -> np.ndarray | float:
        """``K(t)``; ``phi`` only sets the output shape."""
        tt = np.broadcast_to(np.asarray(t, dtype=float), np.shape(phi))
        return chk.scalar_or_array(self.strength * np.exp(-tt / self.tau))

    def form(self) -> KernelForm:
        """Canonical form with the exponential envelope."""
        return KernelForm(float(self.strength), 0.0, 0.0, ENVELOPE_EXPONENTIAL, float(self.tau))
