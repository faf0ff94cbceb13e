"""The memory equation: its coefficients, initial values and kernel (eqMCT, schematic form).

    alpha*Phi'' + beta*Phi' + gamma*Phi + int_0^t K(t - s) Phi'(s) ds = 0,  Phi(0) = 1, Phi'(0) = 0

Brownian (overdamped) dynamics: ``alpha = 0, beta = nu, gamma = omega2``; Newtonian/granular
dynamics (eqMCT): ``alpha = 1, beta = nu, gamma = omega2``. Time is reduced by the collision
frequency ``omega_c`` in the granular case (``nu`` and ``omega2`` in units of ``omega_c`` and
``omega_c^2``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from constitutive import _checks as chk
from constitutive.mct.time_doubling import KernelForm

DYNAMICS = ("brownian", "newtonian")


class Kernel(Protocol):
    """What the solver needs from a kernel: its canonical form."""

    def form(self) -> KernelForm:  # pragma: no cover - protocol
        """Canonical ``e(t) * (c0 + c1 Phi + c2 Phi^2)``."""
        ...


@dataclass(frozen=True)
class MemoryEquation:
    """Coefficients and kernel of the memory equation (eqMCT); ``Phi(0) = 1, Phi'(0) = 0``.

    ``alpha >= 0``; ``beta >= 0`` and ``beta > 0`` when ``alpha = 0``; ``gamma > 0``.
    """

    alpha: float
    beta: float
    gamma: float
    kernel: Kernel

    def __post_init__(self) -> None:
        chk.nonnegative("alpha", self.alpha)
        chk.finite("alpha", self.alpha)
        chk.nonnegative("beta (nu)", self.beta)
        chk.finite("beta (nu)", self.beta)
        chk.positive("gamma (omega2)", self.gamma)
        if self.alpha == 0.0 and self.beta == 0.0:
            raise ValueError("nu (beta) must be > 0 for Brownian dynamics (alpha = 0), got 0.0")
        if not hasattr(self.kernel, "form"):
            raise ValueError(f"kernel must provide form(), got {self.kernel!r}")

    @classmethod
    def of_dynamics(cls, dynamics: str, nu: float, omega2: float, kernel: Kernel) -> MemoryEquation:
        """``"brownian"``: ``alpha=0, beta=nu, gamma=omega2``; ``"newtonian"``: ``alpha=1``."""
        if dynamics == "brownian":
            return cls(0.0, nu, omega2, kernel)
        if dynamics == "newtonian":
            return cls(1.0, nu, omega2, kernel)
        raise ValueError(f"dynamics must be one of {DYNAMICS}, got {dynamics!r}")
