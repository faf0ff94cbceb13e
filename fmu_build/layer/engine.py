"""The flowing layer as a co-simulation component: the ``continuum`` incline advanced in time.

This module knows nothing of FMI: :class:`Layer` holds the settings, the scikit-fem problem of
the inclined layer (docs/equations.md, section 'Continuum model'; :mod:`continuum.incline`) and an
explicit, serializable :class:`LayerState`; :meth:`Layer.advance` takes the layer from the
state's time to a later time at a slope held over that interval (a master's zero-order hold of
its input), with its own substeps:

* each substep is one variable-step BDF2 step of :mod:`continuum.transient` (BDF1 for the very
  first one), solved by the damped, checked Newton iteration of :mod:`continuum.newton`;
* the substep size is chosen by a local-error controller, not by the master: the BDF2 solution
  is compared with the extrapolation of the previous levels (quadratic once three levels exist),
  whose difference estimates the local error ``C h^3 u'''``; a step whose error exceeds
  ``tolerance * (sqrt(g h) + max|u|)`` is repeated with a smaller step, the next step grows by at
  most a factor 2 (the zero-stability limit of variable-step BDF2 is 1 + sqrt 2). A substep cut
  short by a communication point does not shrink the next one. Hence the trajectory does not
  depend on the master's step size beyond the tolerance;
* with ``fixed_substep > 0`` the controller is off: substeps of exactly that size, as
  :func:`continuum.solve_incline_transient` takes them (for comparisons with it).

A change of slope costs two vector scalings: the pressure at the quadrature points scales with
``cos(zeta)``, the body force with ``sin(zeta)``; basis, mass matrix and Dirichlet set are kept.

The flow state is decided from the layer's own record, instant by instant, with the classes and
the tests of :mod:`continuum.window` (arrested, creeping, steady, accelerating). The window
decides whether a run at a held slope still accelerates from the relative rate ``(dU/dt) t/U``
of the mean velocity U since the start of the run; a co-simulated layer has no such start (its
slope changes all the time), so the elapsed time is replaced by the layer's own relaxation time
``T = rho_m h/(d tau_b/dU)``, with the stiffness of the basal friction ``d tau_b/dU ~ (d tau/d
gdot)_b gdot_b/U`` (the profile keeps its shape). The relative rate over that time,

    r = rho_m h (dU/dt) / ((d tau/d gdot)_b gdot_b),

is the inertia of the layer over the friction's resistance to a change of its velocity: ``r ->
0`` at a steady state, ``r`` small while the layer follows a slowly changing slope, ``r -> inf``
in a runaway above delta_D (mu saturates at mu2, ``I dmu/dI -> 0``) and at a start from rest.
The layer is

* ``arrested``: a yield-stress law whose largest I is below ``arrest_fraction * x0`` (as the
  window's test);
* ``accelerating``: U grows (``U dU/dt > 0``) with ``r > runaway_ratio`` (default 1);
* ``creeping``: a law without yield stress whose friction is below mu1 over the loaded half of the
  layer (as the window's test);
* ``steady`` otherwise (flowing at, or relaxing toward, a steady state; a layer slowing down on
  its way to rest is counted here too, as the window counts a run that no longer accelerates).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from constitutive.params import LawParameters
from continuum import incline as inc
from continuum import newton, steady
from continuum.problem import FlowProblem
from continuum.stress import DEFAULT_REGULARIZATION

#: Flow-state codes of the ``flow_state`` output, in code order.
FLOW_STATES: tuple[str, ...] = ("arrested", "creeping", "steady", "accelerating")
INITIAL_STATES: tuple[str, ...] = ("rest", "steady")
#: Slope of the reference problem whose pressure and load are rescaled for every slope [deg].
_REFERENCE_SLOPE = 45.0
#: Largest ratio of two successive substeps (zero-stability of variable-step BDF2 needs < 1 + sqrt 2).
_MAX_RATIO = 2.0
#: Newton iterations counted for a failed solve (the iteration budget of NewtonSettings).
_FAILED_SOLVE_COST = newton.NewtonSettings().max_iterations
#: A substep may stretch by this fraction to land on the communication point (no sliver steps).
_STRETCH = 0.1


def _number(name: str, value: Any, low: float | None = None, strict: bool = True) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if low is not None and (x <= low if strict else x < low):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {low!r}, got {value!r}")
    return x


def check_slope(slope_deg: Any) -> float:
    """The slope [deg] as a float; ``ValueError`` naming it unless finite and in (-90, 90)."""
    x = _number("slope", slope_deg)
    if not -90.0 < x < 90.0:
        raise ValueError(f"slope must lie in (-90, 90) deg, got {slope_deg!r}")
    return x


@dataclass(frozen=True)
class LayerSettings:
    """Numerical and physical settings of the layer (SI units; times in seconds)."""

    depth: float = 0.01  #: h [m]
    n_elements: int = 12  #: elements across the depth (graded toward the surface)
    order: int = 2  #: Lagrange degree, 1 or 2
    tolerance: float = 1e-6  #: local error per substep, relative to sqrt(g h) + max|u| [-]
    max_substep: float = 0.05  #: largest substep [s]
    first_substep: float = 1e-4  #: first substep after a start or reset [s]
    fixed_substep: float = 0.0  #: > 0: substeps of exactly this size, no error control [s]
    initial: str = "rest"  #: "rest" or "steady" (the steady profile at the start slope)
    regularization: float = DEFAULT_REGULARIZATION  #: delta of the yield regularization [-]
    arrest_fraction: float = 3e-4  #: I/x0 below which a yield-stress layer is arrested [-]
    runaway_ratio: float = 1.0  #: r above which a growing layer is accelerating [-]
    gravity: float = inc.GRAVITY  #: [m/s^2]

    def __post_init__(self) -> None:
        _number("depth", self.depth, 0.0)
        if isinstance(self.n_elements, bool) or not isinstance(self.n_elements, (int, np.integer)) \
                or not 1 <= int(self.n_elements) <= 10_000:
            raise ValueError(f"n_elements must be an integer in [1, 10000], got {self.n_elements!r}")
        if isinstance(self.order, bool) or self.order not in (1, 2):
            raise ValueError(f"order must be 1 or 2, got {self.order!r}")
        tol = _number("tolerance", self.tolerance, 0.0)
        if tol >= 0.1:
            raise ValueError(f"tolerance must be < 0.1, got {self.tolerance!r}")
        _number("max_substep", self.max_substep, 0.0)
        _number("first_substep", self.first_substep, 0.0)
        _number("fixed_substep", self.fixed_substep, 0.0, strict=False)
        if self.initial not in INITIAL_STATES:
            raise ValueError(f"initial must be one of {INITIAL_STATES}, got {self.initial!r}")
        _number("regularization", self.regularization, 0.0)
        _number("arrest_fraction", self.arrest_fraction, 0.0)
        _number("runaway_ratio", self.runaway_ratio, 0.0)
        _number("gravity", self.gravity, 0.0)

    @property
    def velocity_scale(self) -> float:
        """``sqrt(g h)`` [m/s]."""
        return inc.velocity_scale(self.depth, self.gravity)

    @property
    def time_unit(self) -> float:
        """``sqrt(h/g)`` [s]."""
        return math.sqrt(self.depth / self.gravity)


@dataclass(frozen=True)
class LayerState:
    """Everything the layer's future depends on: a plain, JSON-serializable value.

    ``levels`` are the velocity dof vectors of the last (up to three) accepted substeps, newest
    first, ``steps`` the sizes of the substeps between them; ``next_substep`` the controller's
    proposal.
    """

    time: float
    slope: float  #: slope of the last interval [deg]
    levels: tuple[tuple[float, ...], ...]
    steps: tuple[float, ...]
    next_substep: float
    acceleration: tuple[float, ...]  #: du/dt of the last substep (dofs) [m/s^2]
    substeps: int = 0  #: accepted substeps so far
    newton_iterations: int = 0  #: Newton iterations so far

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (floats round-trip exactly through ``json``)."""
        return {f.name: _plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LayerState:
        """The state of :meth:`to_dict` (``ValueError`` if it is not one)."""
        try:
            return cls(
                time=float(data["time"]), slope=float(data["slope"]),
                levels=tuple(tuple(float(x) for x in lv) for lv in data["levels"]),
                steps=tuple(float(s) for s in data["steps"]), next_substep=float(data["next_substep"]),
                acceleration=tuple(float(x) for x in data["acceleration"]),
                substeps=int(data["substeps"]), newton_iterations=int(data["newton_iterations"]),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"not a layer state: {exc!r}") from None


def _plain(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


@dataclass(frozen=True)
class LayerOutputs:
    """What the layer reports at a time level (SI units)."""

    surface_velocity: float  #: u(h) [m/s]
    mean_velocity: float  #: depth average [m/s]
    flux: float  #: int_0^h u dz [m^2/s]
    basal_shear_stress: float  #: the law's stress at the base shear rate [Pa]
    max_inertial_number: float  #: largest I (dry) or J (suspension) at the quadrature points [-]
    flow_state: int  #: index into :data:`FLOW_STATES`
    mean_acceleration: float  #: dU/dt [m/s^2]


class Layer:
    """The inclined layer of ``params`` with ``settings``: problem, substep control, flow state."""

    def __init__(self, params: LawParameters, settings: LayerSettings = LayerSettings()) -> None:
        self.params = params
        self.settings = settings
        s = settings
        self._base = inc.incline_problem(params, _REFERENCE_SLOPE, s.depth, s.n_elements, s.order,
                                         None, s.regularization, s.gravity)
        base = self._base
        zeta = math.radians(_REFERENCE_SLOPE)
        self._unit_pressure = base.quadrature_pressure / math.cos(zeta)
        self._unit_load = base.load / math.sin(zeta)
        self._unit_force = base.body_force / math.sin(zeta)
        self._unit_base_pressure = float(base.pressure(np.array([0.0]))[0]) / math.cos(zeta)
        self._problems: dict[float, FlowProblem] = {}
        self._free = base.free
        self._fixed = base.fixed
        self._load_norm_unit = float(np.linalg.norm(self._unit_load[self._free]))
        self._arrest = s.arrest_fraction * params.x0

    # -- the problem at a slope -------------------------------------------------------------
    def problem(self, slope_deg: float) -> FlowProblem:
        """The incline problem at ``slope_deg``: the reference one with rescaled P and load."""
        slope_deg = check_slope(slope_deg)
        found = self._problems.get(slope_deg)
        if found is not None:
            return found
        zeta = math.radians(slope_deg)
        c, s = math.cos(zeta), math.sin(zeta)
        cache = {k: v for k, v in self._base._cache.items() if k not in ("P", "F")}
        cache["P"] = c * self._unit_pressure
        cache["F"] = s * self._unit_load
        h = self.settings.depth
        confinement = c * self._unit_base_pressure / h  # rho_b g cos(zeta)
        problem = dataclasses.replace(
            self._base, body_force=s * self._unit_force,
            pressure=lambda z, k=confinement: k * np.maximum(h - z, 0.0), _cache=cache,
        )
        if len(self._problems) > 64:
            self._problems.clear()
        self._problems[slope_deg] = problem
        return problem

    # -- states ----------------------------------------------------------------------------
    def initial_state(self, slope_deg: float) -> LayerState:
        """The state at t = 0: rest, or the steady profile at ``slope_deg`` (``settings.initial``).

        Raises ``ValueError`` for a bad slope or a steady start at or above delta_D (no steady
        state exists there), :class:`continuum.ConvergenceError` if the steady solve fails.
        """
        slope_deg = check_slope(slope_deg)
        s = self.settings
        n = self._base.basis.N
        u = np.zeros(n)
        if s.initial == "steady":
            if math.tan(math.radians(slope_deg)) >= self.params.mu2:
                raise ValueError(
                    f"initial='steady' needs a slope below delta_D={self.params.delta_D_deg:.4f} deg, "
                    f"got slope={slope_deg!r} deg (no steady state exists; start from 'rest')"
                )
            if slope_deg > 0.0:
                u, _ = steady.solve_steady(self.problem(slope_deg), None, None, s.velocity_scale)
        first = s.fixed_substep if s.fixed_substep > 0.0 else min(s.first_substep, s.max_substep)
        return LayerState(
            time=0.0, slope=slope_deg, levels=(tuple(u.tolist()),), steps=(), next_substep=first,
            acceleration=tuple(np.zeros(n).tolist()),
        )

    def outputs(self, state: LayerState) -> LayerOutputs:
        """The outputs of ``state``, its flow state included."""
        problem = self.problem(state.slope)
        u = np.asarray(state.levels[0])
        a = float(problem.weights @ np.asarray(state.acceleration)) / problem.length
        base_rate = np.array([problem.boundary_shear_rate(u, at_start=True)])
        p_base = np.array([math.cos(math.radians(state.slope)) * self._unit_base_pressure])
        tau_b = float(problem.stress.stress(base_rate, p_base)[0])
        resistance = float(problem.stress.tangent(base_rate, p_base)[0] * abs(base_rate[0]))
        return LayerOutputs(
            surface_velocity=float(u[problem.probe]), mean_velocity=problem.mean(u),
            flux=float(problem.weights @ u), basal_shear_stress=tau_b,
            max_inertial_number=problem.max_number(u),
            flow_state=self._flow_state(problem, u, a, resistance), mean_acceleration=a,
        )

    def _flow_state(self, problem: FlowProblem, u: np.ndarray, a: float, resistance: float) -> int:
        """The flow-state code (module docstring); ``resistance`` is ``(d tau/d gdot)_b |gdot_b|``."""
        if self.params.has_yield_stress and problem.max_number(u) < self._arrest:
            return FLOW_STATES.index("arrested")
        inertia = problem.inertial_density * problem.length * abs(a)
        if a * problem.mean(u) > 0.0 and inertia > self.settings.runaway_ratio * resistance:
            return FLOW_STATES.index("accelerating")
        if not self.params.has_yield_stress and problem.max_friction(u) < self.params.mu1:
            return FLOW_STATES.index("creeping")
        return FLOW_STATES.index("steady")

    # -- time stepping ---------------------------------------------------------------------
    def advance(self, state: LayerState, slope_deg: float, t_end: float) -> LayerState:
        """The state at ``t_end`` [s] with the slope held at ``slope_deg`` from ``state.time``.

        Raises ``ValueError`` for a bad slope or ``t_end < state.time``, and
        :class:`continuum.ConvergenceError` if a substep fails even at the smallest step; the
        given ``state`` is never modified (it is a value).
        """
        slope_deg = check_slope(slope_deg)
        t_end = _number("t_end", t_end)
        if t_end < state.time:
            raise ValueError(f"t_end must be >= the state's time {state.time!r}, got {t_end!r}")
        problem = self.problem(slope_deg)
        s = self.settings
        levels = [np.asarray(lv) for lv in state.levels]
        steps = list(state.steps)
        t = state.time
        proposal = state.next_substep
        accel = np.asarray(state.acceleration)
        count, iterations = state.substeps, state.newton_iterations
        scale = abs(math.sin(math.radians(slope_deg))) * self._load_norm_unit
        while t_end - t > 1e-12 * max(1.0, abs(t_end)):
            remaining = t_end - t
            h = proposal if remaining > proposal * (1.0 + _STRETCH) else remaining
            u_new, a_new, its, h, err = self._substep(problem, levels, steps, h, scale)
            if s.fixed_substep <= 0.0 and err > 1.0 and h > 1e-9 * s.max_substep:
                proposal = h * max(0.2, 0.9 * err ** (-1.0 / 3.0))
                iterations += its
                continue
            t = t_end if h == remaining else t + h
            steps = [h, *steps][:2]
            levels = [u_new, *levels][:3]
            accel = a_new
            count += 1
            iterations += its
            if s.fixed_substep > 0.0:
                proposal = s.fixed_substep
            elif h == remaining and h < proposal:
                proposal = proposal  # cut short by the communication point: keep the proposal
            else:
                factor = _MAX_RATIO if err == 0.0 else min(_MAX_RATIO, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
                proposal = min(s.max_substep, h * factor)
        return LayerState(
            time=t, slope=slope_deg, levels=tuple(tuple(lv.tolist()) for lv in levels),
            steps=tuple(steps), next_substep=proposal, acceleration=tuple(accel.tolist()),
            substeps=count, newton_iterations=iterations,
        )

    def _substep(
        self, problem: FlowProblem, levels: list[np.ndarray], steps: list[float], h: float, scale: float,
    ) -> tuple[np.ndarray, np.ndarray, int, float, float]:
        """One BDF2 step of size ``h`` (halved on Newton failure): (u, du/dt, iterations, h, error)."""
        s = self.settings
        M, free = problem.mass, self._free
        u = levels[0]
        u_prev = levels[1] if len(levels) > 1 else None
        dt_prev = steps[0] if steps else h
        spent = 0
        for _ in range(13):
            if u_prev is not None:
                w = h / dt_prev
                c0, c1, c2 = (1 + 2 * w) / (1 + w), -(1 + w), w * w / (1 + w)
            else:
                c0, c1, c2 = 1.0, -1.0, 0.0
            history = c1 * u + (c2 * u_prev if c2 else 0.0)
            inertia_scale = scale + float(np.linalg.norm((M @ u)[free])) * c0 / h

            def residual(v: np.ndarray, c0=c0, history=history, h=h) -> np.ndarray:
                return M @ (c0 * v + history) / h + problem.internal_force(v) - problem.load

            def jacobian(v: np.ndarray, c0=c0, h=h):
                return M * (c0 / h) + problem.tangent(v)

            guess = u.copy() if u_prev is None else u + (u - u_prev) * (h / dt_prev)
            guess[self._fixed] = 0.0
            try:
                u_new, report = newton.solve(residual, jacobian, guess, free, inertia_scale,
                                             s.velocity_scale)
            except newton.ConvergenceError:
                spent += _FAILED_SOLVE_COST
                h *= 0.5
                continue
            accel = (c0 * u_new + history) / h
            return u_new, accel, spent + report.iterations, h, self._error(levels, steps, u_new, h)
        raise newton.ConvergenceError(
            f"a substep of the layer failed even after 12 halvings (body force {problem.body_force!r} N/m^3)"
        )

    def _error(self, levels: list[np.ndarray], steps: list[float], u_new: np.ndarray, h: float) -> float:
        """The local error of a substep relative to the tolerance (<= 1: accept)."""
        s = self.settings
        if s.fixed_substep > 0.0 or len(levels) < 2:
            return 0.0
        u0, u1 = levels[0], levels[1]
        h1 = steps[0]
        if len(levels) >= 3:  # quadratic extrapolation through t_n, t_{n-1}, t_{n-2}
            u2, h2 = levels[2], steps[1]
            # Newton divided differences at t_n = 0, t_{n-1} = -h1, t_{n-2} = -h1 - h2
            d1 = (u0 - u1) / h1
            d2 = ((u0 - u1) / h1 - (u1 - u2) / h2) / (h1 + h2)
            pred = u0 + d1 * h + d2 * h * (h + h1)
            const = 2.0 / 11.0  # BDF2 error constant 2/9 over (1 + 2/9), uniform steps
        else:  # linear extrapolation: the estimate is of one order lower, hence conservative
            pred = u0 + (u0 - u1) * (h / h1)
            const = 0.5
        size = s.velocity_scale + float(np.max(np.abs(u_new)))
        return const * float(np.max(np.abs(u_new - pred))) / (s.tolerance * size)
