"""Schematic mode-coupling (MCT) solver with ITT stress and pressure (paper section II, appendix D).

Problem, kernel and scheme are separate (as in ModeCouplingTheory.jl):

- :mod:`~constitutive.mct.equation`: the memory equation eqMCT (coefficients, initial values);
- :mod:`~constitutive.mct.kernels`: F1, sheared F12 (Lorentzian/Gaussian advection), exponential;
- :mod:`~constitutive.mct.time_doubling`: the Fuchs-Goetze-Hofacker-Latz (1991) scheme (numba);
- :mod:`~constitutive.mct.granular`: (phi, eps) -> v1, v2, nu, omega2, A(eps) (eqA), phi_g(eps);
- :mod:`~constitutive.mct.itt`: ITT stress and pressure (eqRheo, eqF), mu, flow curves, the
  power balance (eqPowBal) and the Bagnold state;
- :mod:`~constitutive.mct.f12`: closed forms of the F12 model (glass line, plateau, exponents).

One call: ``solve(MemoryEquation(...), TimeDoublingSolver(...))`` or ``solve_correlator(v1, v2, ...)``.
"""

from constitutive.mct.correlator import solve, solve_correlator
from constitutive.mct.equation import MemoryEquation
from constitutive.mct.f12 import glass_line, mct_exponents, nonergodicity_parameter
from constitutive.mct.granular import (
    GranularMapping,
    glass_transition_packing_fraction,
    granular_parameters,
    stokes_damping,
    vertex_prefactor,
)
from constitutive.mct.itt import (
    FlowCurve,
    ITTModel,
    bagnold_state,
    dissipation_rate,
    driven_peclet,
    enskog_pressure,
    flow_curve,
    itt_integrals,
    power_balance_residual,
    structural_relaxation_rate,
)
from constitutive.mct.kernels import ExponentialKernel, F1Kernel, F12Kernel, ShearedF12Kernel
from constitutive.mct.solution import CorrelatorSolution
from constitutive.mct.time_doubling import ConvergenceError, TimeDoublingSolver

__all__ = [
    "ConvergenceError",
    "CorrelatorSolution",
    "ExponentialKernel",
    "F1Kernel",
    "F12Kernel",
    "FlowCurve",
    "GranularMapping",
    "ITTModel",
    "MemoryEquation",
    "ShearedF12Kernel",
    "TimeDoublingSolver",
    "bagnold_state",
    "dissipation_rate",
    "driven_peclet",
    "enskog_pressure",
    "flow_curve",
    "glass_line",
    "glass_transition_packing_fraction",
    "granular_parameters",
    "itt_integrals",
    "mct_exponents",
    "nonergodicity_parameter",
    "power_balance_residual",
    "solve",
    "solve_correlator",
    "stokes_damping",
    "structural_relaxation_rate",
    "vertex_prefactor",
]
