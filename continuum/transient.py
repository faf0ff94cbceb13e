"""Implicit time stepping of a :class:`~continuum.problem.FlowProblem`: BDF1 and BDF2.

Each step solves ``M (c0 u^{n+1} + c1 u^n + c2 u^{n-1})/dt + A(u^{n+1}) = F`` by the damped,
checked Newton iteration of :mod:`continuum.newton`. BDF1 is backward Euler
(``c = (1, -1, 0)``); BDF2 uses the variable-step coefficients with ``w = dt_n/dt_{n-1}``:
``c0 = (1 + 2w)/(1 + w)``, ``c1 = -(1 + w)``, ``c2 = w^2/(1 + w)`` (its first step is BDF1).
A step whose Newton fails is retried with half the time step (at most ``max_halvings`` times).
With ``dt_max > dt`` the step grows by ``growth`` after every step that converged in a few
iterations (geometric, i.e. ``dt ~ (growth - 1) t``: the natural clock of slow flows).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from continuum import _checks as chk
from continuum import newton
from continuum.problem import FlowProblem


@dataclass(frozen=True)
class TimeSeries:
    """The record of a transient, SI units: one entry per accepted time level (t = 0 first)."""

    t: np.ndarray  #: time [s]
    probe_velocity: np.ndarray  #: velocity of the probe dof (free surface, centre) [m/s]
    mean_velocity: np.ndarray  #: domain average of u [m/s]
    max_number: np.ndarray  #: largest I (or J) of the state [-]
    newton_iterations: np.ndarray  #: Newton iterations of each step (0 for t = 0)
    final_state: np.ndarray  #: the last velocity dof vector [m/s]
    final_acceleration: np.ndarray  #: du/dt of the last step [m/s^2]
    stop_reason: str  #: "t_end" or the reason returned by the monitor


#: A monitor sees (t, u, record-so-far) after every step and returns a reason to stop, or None.
Monitor = Callable[[float, np.ndarray, dict], str | None]


def integrate(
    problem: FlowProblem,
    u0: np.ndarray,
    dt: float,
    t_end: float,
    scheme: str = "bdf2",
    dt_max: float | None = None,
    growth: float = 1.1,
    monitor: Monitor | None = None,
    settings: newton.NewtonSettings | None = None,
    velocity_scale: float = 1.0,
    max_halvings: int = 12,
) -> TimeSeries:
    """Integrate from the velocity ``u0`` (its no-slip values are set to 0) to ``t_end`` [s].

    ``dt`` [s] is the (first) time step; ``dt_max`` enables growing steps. Raises ``ValueError``
    for a bad ``dt``, ``t_end`` or ``scheme``, :class:`~continuum.newton.ConvergenceError` when a
    step fails even after ``max_halvings`` halvings.
    """
    settings = newton.NewtonSettings() if settings is None else settings
    dt = chk.positive("dt", dt)
    t_end = chk.positive("t_end", t_end)
    chk.scheme(scheme)
    if dt_max is not None and chk.positive("dt_max", dt_max) < dt:
        raise ValueError(f"dt_max must be >= dt, got dt_max={dt_max!r} < dt={dt!r}")
    if not growth >= 1.0:
        raise ValueError(f"growth must be >= 1, got {growth!r}")
    u = np.array(u0, dtype=float)
    if u.shape != (problem.basis.N,):
        raise ValueError(f"u0 must have {problem.basis.N} dofs, got shape {u.shape}")
    u[problem.fixed] = 0.0
    M, F, free = problem.mass, problem.load, problem.free
    scale = float(np.linalg.norm(F[free]))
    record: dict[str, list] = {
        "t": [0.0], "probe": [float(u[problem.probe])], "mean": [problem.mean(u)],
        "xmax": [problem.max_number(u)], "its": [0],
    }
    u_prev: np.ndarray | None = None
    dt_prev = dt
    t = 0.0
    accel = np.zeros_like(u)
    reason = "t_end"
    while t < t_end * (1.0 - 1e-12):
        step = min(dt, t_end - t)
        for _ in range(max_halvings + 1):
            if scheme == "bdf2" and u_prev is not None:
                w = step / dt_prev
                c0, c1, c2 = (1 + 2 * w) / (1 + w), -(1 + w), w * w / (1 + w)
            else:
                c0, c1, c2 = 1.0, -1.0, 0.0
            history = c1 * u + (c2 * u_prev if c2 else 0.0)
            inertia_scale = scale + float(np.linalg.norm((M @ u)[free])) * c0 / step

            def residual(v: np.ndarray, c0=c0, history=history, step=step) -> np.ndarray:
                return M @ (c0 * v + history) / step + problem.internal_force(v) - F

            def jacobian(v: np.ndarray, c0=c0, step=step):
                return M * (c0 / step) + problem.tangent(v)

            try:
                guess = u if u_prev is None else u + (u - u_prev) * (step / dt_prev)
                guess[problem.fixed] = 0.0
                u_new, report = newton.solve(
                    residual, jacobian, guess, free, inertia_scale, velocity_scale, settings
                )
                break
            except newton.ConvergenceError:
                step *= 0.5
        else:
            raise newton.ConvergenceError(
                f"time step failed at t={t:.6g} s even after {max_halvings} halvings of dt"
            )
        accel = (c0 * u_new + history) / step
        u_prev, u, dt_prev = u, u_new, step
        t += step
        record["t"].append(t)
        record["probe"].append(float(u[problem.probe]))
        record["mean"].append(problem.mean(u))
        record["xmax"].append(problem.max_number(u))
        record["its"].append(report.iterations)
        if dt_max is not None and report.iterations <= 6:
            dt = min(dt_max, step * growth)
        else:
            dt = step if dt_max is not None else dt
        if monitor is not None:
            why = monitor(t, u, record)
            if why:
                reason = why
                break
    return TimeSeries(
        t=np.array(record["t"]), probe_velocity=np.array(record["probe"]),
        mean_velocity=np.array(record["mean"]), max_number=np.array(record["xmax"]),
        newton_iterations=np.array(record["its"]), final_state=u, final_acceleration=accel,
        stop_reason=reason,
    )
