"""The vertical column (chute): flow between two rough walls 2W apart, 1D across the width.

Model (docs/equations.md, section "Vertical column"), y in [-W, W], gravity along the channel::

    rho_m du/dt = d tau/dy + rho_b g,   P = P_w (uniform),   u(-W) = u(W) = 0

with the densities of :mod:`continuum.incline` (buoyant ``rho_b`` drives, ``rho_m`` accelerates).
In a steady state ``tau(y) = -rho_b g y`` (symmetry), so ``|tau|/P_w = rho_b g |y|/P_w``: a central
plug where this is below mu1 and shear zones at the walls. The window is set by the driving
ratio ``rho_b g W/P_w`` against mu1 and mu2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from constitutive.params import LawParameters
from continuum import _checks as chk
from continuum import mesh as meshes
from continuum import steady
from continuum.incline import (
    GRAVITY,
    InitialState,
    buoyant_density,
    inertial_density,
    initial_velocity,
    profiles,
)
from continuum.newton import NewtonSettings
from continuum.problem import FlowProblem, lagrange_basis
from continuum.stress import DEFAULT_REGULARIZATION, FlowStress
from continuum.transient import Monitor, TimeSeries, integrate


def driving_ratio(
    params: LawParameters, half_width: float, wall_pressure: float, gravity: float = GRAVITY
) -> float:
    """``rho_b g W/P_w`` [-]: the column's analogue of tan(zeta)."""
    return buoyant_density(params) * gravity * half_width / wall_pressure


def wall_pressure_for_ratio(
    params: LawParameters, half_width: float, ratio: float, gravity: float = GRAVITY
) -> float:
    """The wall pressure [Pa] that gives the driving ratio ``ratio``."""
    chk.positive("ratio", ratio)
    return buoyant_density(params) * gravity * half_width / ratio


@dataclass(frozen=True)
class ColumnSolution:
    """A state of the column, SI units; profiles at the quadrature points (``y``)."""

    params: LawParameters
    half_width: float  #: W [m]
    wall_pressure: float  #: P_w [Pa]
    driving_ratio: float  #: rho_b g W/P_w [-]
    y_nodes: np.ndarray
    u_nodes: np.ndarray
    y: np.ndarray
    u: np.ndarray
    shear_rate: np.ndarray
    number: np.ndarray  #: I (dry) or J (suspension)
    Wi: np.ndarray
    mu: np.ndarray
    centre_velocity: float  #: u(0) [m/s]
    mean_velocity: float  #: width average [m/s]
    flux: float  #: int u dy [m^2/s]
    wall_stress: float  #: |tau| at the walls from the law [Pa]
    wall_reaction: float  #: consistent total wall force per unit area of both walls [Pa]
    weight: float  #: rho_b g 2W [Pa], the driving force per unit wall area (both walls)
    plug_half_width: float  #: largest |y| where I (or J) <= plug_number [m] (0 without yield stress)
    newton_iterations: int


def column_problem(
    params: LawParameters,
    half_width: float,
    wall_pressure: float,
    n_elements: int = 200,
    order: int = 2,
    grading: float = 1.0,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
) -> FlowProblem:
    """The :class:`~continuum.problem.FlowProblem` of the column (``grading`` toward both walls)."""
    W = chk.positive("half_width", half_width)
    pw = chk.positive("wall_pressure", wall_pressure)
    g = chk.positive("gravity", gravity)
    chk.positive("grain_diameter", params.grain_diameter)
    k = chk.order(order)
    basis = lagrange_basis(meshes.interval(-W, W, n_elements, grading, toward="both"), k)
    walls = basis.get_dofs(lambda x: np.isclose(np.abs(x[0]), W)).all()
    centre = int(np.argmin(np.abs(basis.doflocs[0])))
    return FlowProblem(
        basis=basis,
        stress=FlowStress(params, regularization),
        inertial_density=inertial_density(params),
        body_force=buoyant_density(params) * g,
        pressure=lambda y: np.full_like(y, pw),
        fixed=np.asarray(walls),
        probe=centre,
        length=2.0 * W,
    )


def _solution(
    params: LawParameters, problem: FlowProblem, u: np.ndarray, wall_pressure: float, gravity: float,
    iterations: int, plug_number: float, acceleration: np.ndarray | None = None,
) -> ColumnSolution:
    prof = profiles(problem, u)
    b = problem.basis
    order = np.argsort(b.doflocs[0], kind="stable")
    W = 0.5 * problem.length
    rate = problem.boundary_shear_rate(u, at_start=False)
    wall = abs(float(problem.stress.stress(np.array([rate]), np.array([wall_pressure]))[0]))
    sheared = np.abs(prof.x)[prof.number > plug_number]
    plug = float(sheared.min()) if sheared.size else W
    if not params.has_yield_stress:
        plug = 0.0  # no yield stress, no plug: the centre creeps
    return ColumnSolution(
        params=params, half_width=W, wall_pressure=wall_pressure,
        driving_ratio=driving_ratio(params, W, wall_pressure, gravity),
        y_nodes=b.doflocs[0][order], u_nodes=u[order], y=prof.x, u=prof.u,
        shear_rate=prof.shear_rate, number=prof.number, Wi=prof.Wi, mu=prof.mu,
        centre_velocity=float(u[problem.probe]), mean_velocity=problem.mean(u),
        flux=float(problem.weights @ u), wall_stress=wall,
        wall_reaction=problem.reaction(u, acceleration), weight=problem.body_force * problem.length,
        plug_half_width=min(plug, W), newton_iterations=iterations,
    )


def solve_column_steady(
    params: LawParameters,
    half_width: float,
    wall_pressure: float,
    n_elements: int = 200,
    order: int = 2,
    grading: float = 1.0,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
    plug_number: float | None = None,
    newton_settings: NewtonSettings | None = None,
) -> ColumnSolution:
    """Steady flow in a column of half-width ``half_width`` [m] at wall pressure [Pa], by Newton.

    ``plug_number`` (default ``1000 * regularization``) is the I (or J) below which a point counts
    as part of the plug in ``plug_half_width``. Raises ``ValueError`` when the driving ratio is
    at or above mu2 (no steady state).
    """
    problem = column_problem(
        params, half_width, wall_pressure, n_elements, order, grading, regularization, gravity
    )
    ratio = driving_ratio(params, half_width, wall_pressure, gravity)
    if ratio >= params.mu2:
        raise ValueError(
            f"driving ratio rho_b*g*W/P_w={ratio:.6g} is at or above mu2={params.mu2:.6g}: "
            "no steady state exists (the column accelerates); run a transient (solve_column_transient)"
        )
    u, its = steady.solve_steady(problem, None, newton_settings, math.sqrt(gravity * half_width))
    plug = 1e3 * regularization if plug_number is None else plug_number
    return _solution(params, problem, u, wall_pressure, gravity, its, plug)


@dataclass(frozen=True)
class ColumnTransient:
    """A transient of the column: the time series and the final state."""

    series: TimeSeries
    final: ColumnSolution
    time_unit: float  #: sqrt(W/g) [s]


def solve_column_transient(
    params: LawParameters,
    half_width: float,
    wall_pressure: float,
    t_end: float,
    dt: float,
    scheme: str = "bdf2",
    initial: InitialState = "rest",
    n_elements: int = 60,
    order: int = 2,
    grading: float = 1.0,
    regularization: float = DEFAULT_REGULARIZATION,
    gravity: float = GRAVITY,
    dt_max: float | None = None,
    growth: float = 1.1,
    monitor: Monitor | None = None,
    newton_settings: NewtonSettings | None = None,
) -> ColumnTransient:
    """Time-dependent column flow from ``initial`` (default: rest) up to ``t_end`` [s]."""
    problem = column_problem(
        params, half_width, wall_pressure, n_elements, order, grading, regularization, gravity
    )
    u0 = initial_velocity(problem, initial)
    series = integrate(
        problem, u0, dt, t_end, scheme, dt_max, growth, monitor, newton_settings,
        math.sqrt(gravity * half_width),
    )
    final = _solution(params, problem, series.final_state, wall_pressure, gravity,
                      int(series.newton_iterations.sum()), 1e3 * regularization, series.final_acceleration)
    return ColumnTransient(series, final, math.sqrt(half_width / gravity))
