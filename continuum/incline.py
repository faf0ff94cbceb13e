"""The inclined plane: a layer of depth h on a rough base at slope zeta, 1D across the depth.

Model (docs/equations.md, section "Continuum model"), z in [0, h] from the base::

    rho_m du/dt = d tau/dz + rho_b g sin(zeta),   P(z) = rho_b g cos(zeta) (h - z)
    tau = mu(I or J, Wi) P sign(du/dz),   u(0) = 0,   tau(h) = 0

with the buoyant bulk density ``rho_b = (rho_p - rho_f) phi`` and the inertial density of grains
plus entrained fluid ``rho_m = rho_p phi + rho_f (1 - phi)``. For dry grains (``rho_f = 0``) both
are ``rho_p phi``. For a submerged layer this is the model of Cassar, Nicolas & Pouliquen (Phys.
Fluids 17, 103301, 2005): the interstitial fluid moves with the grains, its pressure is
hydrostatic, so the buoyant weight of the grains both drives the flow (the fluid's hydrostatic
gradient along the slope cancels ``rho_f g sin(zeta)`` of the mixture's weight) and sets the
granular pressure that confines it; the shear stress is the granular one, ``mu(J) P`` with the
viscous number ``J = eta_f gdot/P`` for the suspension law (Boyer et al. 2011).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from constitutive.params import LawParameters
from continuum import _checks as chk
from continuum import mesh as meshes
from continuum import steady
from continuum.newton import NewtonSettings
from continuum.problem import FlowProblem, lagrange_basis
from continuum.stress import DEFAULT_REGULARIZATION, FlowStress
from continuum.transient import Monitor, TimeSeries, integrate

#: Standard gravity [m/s^2].
GRAVITY = 9.81


def buoyant_density(params: LawParameters) -> float:
    """``(rho_p - rho_f) phi`` [kg/m^3]: the density that drives and confines the layer."""
    return (params.grain_density - params.fluid_density) * params.packing_fraction


def inertial_density(params: LawParameters) -> float:
    """``rho_p phi + rho_f (1 - phi)`` [kg/m^3]: grains plus entrained fluid."""
    phi = params.packing_fraction
    return params.grain_density * phi + params.fluid_density * (1.0 - phi)


@dataclass(frozen=True)
class Profiles:
    """A state of a 1D flow sampled at the quadrature points (sorted), SI units."""

    x: np.ndarray  #: coordinate [m] (z for the incline, y for the column)
    u: np.ndarray  #: velocity [m/s]
    shear_rate: np.ndarray  #: du/dx [1/s]
    pressure: np.ndarray  #: P [Pa]
    number: np.ndarray  #: the law's I (dry) or J (suspension) [-]
    Wi: np.ndarray  #: Weissenberg number gdot/Gamma (inf when Gamma = 0) [-]
    mu: np.ndarray  #: friction of the law at that state [-]


def profiles(problem: FlowProblem, u: np.ndarray) -> Profiles:
    """Sample a state of ``problem`` at its quadrature points."""
    b = problem.basis
    x = np.asarray(b.global_coordinates())[0].ravel()
    field = b.interpolate(u)
    vel = np.asarray(field).ravel()
    g = field.grad[0].ravel()
    P = problem.quadrature_pressure.ravel()
    num, wi = problem.stress.numbers(g, P)
    mu = problem.stress.friction(g, P)
    order = np.argsort(x, kind="stable")
    return Profiles(x[order], vel[order], g[order], P[order], num[order], wi[order], mu[order])


@dataclass(frozen=True)
class InclineSolution:
    """A state of the inclined layer, SI units.

    Profiles are given at the quadrature points (``z``), nodal values at ``z_nodes``. The
    ``basal_stress`` is the law's stress at the base shear rate; ``basal_reaction`` is the
    variationally consistent reaction (``int f - rho_m du/dt``), and ``weight_component``
    ``rho_b g sin(zeta) h`` the driving force per unit area.
    """

    params: LawParameters
    slope_deg: float
    depth: float  #: h [m]
    z_nodes: np.ndarray
    u_nodes: np.ndarray
    z: np.ndarray
    u: np.ndarray
    shear_rate: np.ndarray
    pressure: np.ndarray
    number: np.ndarray  #: I (dry) or J (suspension)
    Wi: np.ndarray
    mu: np.ndarray
    surface_velocity: float  #: u(h) [m/s]
    mean_velocity: float  #: depth average [m/s]
    flux: float  #: int_0^h u dz [m^2/s]
    basal_stress: float  #: tau(0) from the law [Pa]
    basal_reaction: float  #: consistent reaction at the base [Pa]
    weight_component: float  #: rho_b g sin(zeta) h [Pa]
    newton_iterations: int

    @property
    def I(self) -> np.ndarray:  # noqa: E743
        """The inertial number profile (dry law); raises for a suspension law."""
        if self.params.law != "dry":
            raise ValueError(f"I is defined for law='dry', got law={self.params.law!r}: use J")
        return self.number

    @property
    def J(self) -> np.ndarray:
        """The viscous number profile (suspension law); raises for a dry law."""
        if self.params.law != "suspension":
            raise ValueError(f"J is defined for law='suspension', got law={self.params.law!r}: use I")
        return self.number


def incline_problem(
    params: LawParameters,
    slope_deg: float,
    depth: float,
    n_elements: int = 200,
    order: int = 2,
    grading: float | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
) -> FlowProblem:
    """The :class:`~continuum.problem.FlowProblem` of the inclined layer.

    ``grading`` is the exponent of the mesh refined toward the free surface (default
    :func:`continuum.mesh.recommended_grading` of ``order``; 1 gives a uniform mesh).
    """
    zeta = math.radians(chk.slope("slope_deg", slope_deg))
    h = chk.positive("depth", depth)
    g = chk.positive("gravity", gravity)
    chk.positive("grain_diameter", params.grain_diameter)
    k = chk.order(order)
    beta = meshes.recommended_grading(k) if grading is None else grading
    basis = lagrange_basis(meshes.interval(0.0, h, n_elements, beta, toward="end"), k)
    rho_b = buoyant_density(params)
    confinement = rho_b * g * math.cos(zeta)
    base = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    surface = int(basis.get_dofs(lambda x: np.isclose(x[0], h)).all()[0])
    return FlowProblem(
        basis=basis,
        stress=FlowStress(params, regularization),
        inertial_density=inertial_density(params),
        body_force=rho_b * g * math.sin(zeta),
        pressure=lambda z: confinement * np.maximum(h - z, 0.0),
        fixed=np.asarray(base),
        probe=surface,
        length=h,
    )


def velocity_scale(depth: float, gravity: float = GRAVITY) -> float:
    """``sqrt(g h)`` [m/s], the velocity unit of the tolerances."""
    return math.sqrt(gravity * depth)


def _solution(
    params: LawParameters, slope_deg: float, problem: FlowProblem, u: np.ndarray, iterations: int,
    acceleration: np.ndarray | None = None,
) -> InclineSolution:
    """Package a state of the incline problem (``acceleration`` du/dt for a transient state)."""
    prof = profiles(problem, u)
    b = problem.basis
    order = np.argsort(b.doflocs[0], kind="stable")
    base_rate = problem.boundary_shear_rate(u, at_start=True)
    p0 = float(problem.pressure(np.array([0.0]))[0])
    basal = float(problem.stress.stress(np.array([base_rate]), np.array([p0]))[0])
    return InclineSolution(
        params=params, slope_deg=float(slope_deg), depth=problem.length,
        z_nodes=b.doflocs[0][order], u_nodes=u[order],
        z=prof.x, u=prof.u, shear_rate=prof.shear_rate, pressure=prof.pressure, number=prof.number,
        Wi=prof.Wi, mu=prof.mu,
        surface_velocity=float(u[problem.probe]), mean_velocity=problem.mean(u),
        flux=float(problem.weights @ u), basal_stress=basal,
        basal_reaction=problem.reaction(u, acceleration),
        weight_component=problem.body_force * problem.length, newton_iterations=iterations,
    )


def solve_incline_steady(
    params: LawParameters,
    slope_deg: float,
    depth: float,
    n_elements: int = 200,
    order: int = 2,
    grading: float | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
    newton_settings: NewtonSettings | None = None,
) -> InclineSolution:
    """Steady flow of a layer of ``depth`` [m] at ``slope_deg`` [deg], by Newton.

    Raises ``ValueError`` for bad input and when no steady state exists (``tan(zeta) >= mu2``:
    the layer accelerates), :class:`~continuum.newton.ConvergenceError` if Newton fails. Below
    ``delta_S`` a yield-stress law gives the regularized rest state (``I ~ delta``).
    """
    problem = incline_problem(params, slope_deg, depth, n_elements, order, grading, regularization, gravity)
    if math.tan(math.radians(slope_deg)) >= params.mu2:
        raise ValueError(
            f"slope_deg={slope_deg!r} is at or above delta_D={params.delta_D_deg:.4f} deg: "
            "no steady state exists (the layer accelerates); run a transient "
            "(solve_incline_transient, or --transient T on the command line)"
        )
    u, its = steady.solve_steady(problem, None, newton_settings, velocity_scale(depth, gravity))
    return _solution(params, slope_deg, problem, u, its)


InitialState = str | Callable[[np.ndarray], np.ndarray] | np.ndarray


def initial_velocity(problem: FlowProblem, initial: InitialState) -> np.ndarray:
    """Dof vector of an initial state: ``"rest"``, a function of the coordinate [m], or dofs."""
    if isinstance(initial, str):
        if initial != "rest":
            raise ValueError(f"initial must be 'rest', a function of z or a dof vector, got {initial!r}")
        return np.zeros(problem.basis.N)
    if callable(initial):
        return np.asarray(initial(problem.basis.doflocs[0]), dtype=float)
    u = np.asarray(initial, dtype=float)
    if u.shape != (problem.basis.N,):
        raise ValueError(f"initial must have {problem.basis.N} dofs, got shape {u.shape}")
    return u


@dataclass(frozen=True)
class InclineTransient:
    """A transient of the inclined layer: the time series and the final state."""

    series: TimeSeries
    final: InclineSolution
    time_unit: float  #: sqrt(h/g) [s]


def solve_incline_transient(
    params: LawParameters,
    slope_deg: float,
    depth: float,
    t_end: float,
    dt: float,
    scheme: str = "bdf2",
    initial: InitialState = "rest",
    n_elements: int = 50,
    order: int = 2,
    grading: float | None = None,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
    dt_max: float | None = None,
    growth: float = 1.1,
    monitor: Monitor | None = None,
    newton_settings: NewtonSettings | None = None,
) -> InclineTransient:
    """Time-dependent flow of the layer from ``initial`` (default: rest) up to ``t_end`` [s].

    ``dt`` [s] is the time step (the first one when ``dt_max`` lets it grow); ``scheme`` is
    ``"bdf1"`` or ``"bdf2"``. Any slope in (0, 90) deg is allowed (above delta_D the layer
    accelerates).
    """
    problem = incline_problem(params, slope_deg, depth, n_elements, order, grading, regularization, gravity)
    u0 = initial_velocity(problem, initial)
    series = integrate(
        problem, u0, dt, t_end, scheme, dt_max, growth, monitor, newton_settings,
        velocity_scale(depth, gravity),
    )
    final = _solution(params, slope_deg, problem, series.final_state, int(series.newton_iterations.sum()),
                      series.final_acceleration)
    return InclineTransient(series, final, math.sqrt(depth / gravity))


def startup_time(series: TimeSeries, steady_velocity: float, fraction: float = 0.9) -> float:
    """First time [s] at which the probe velocity reaches ``fraction * steady_velocity``.

    Linear interpolation between time levels; raises ``ValueError`` if it is never reached.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    target = fraction * steady_velocity
    v = series.probe_velocity
    above = np.nonzero(v >= target)[0]
    if above.size == 0 or above[0] == 0:
        raise ValueError(
            f"steady_velocity={steady_velocity!r}: the probe never reaches {fraction} of it "
            f"(or starts above it)"
        )
    k = int(above[0])
    t0, t1, v0, v1 = series.t[k - 1], series.t[k], v[k - 1], v[k]
    return float(t0 + (target - v0) * (t1 - t0) / (v1 - v0))
