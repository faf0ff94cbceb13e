"""1D flow solvers of the law with scikit-fem: inclined plane, vertical column, window check.

Public API (SI units throughout)::

    solve_incline_steady(params, slope_deg, depth, n_elements=200, order=2, ...) -> InclineSolution
    solve_incline_transient(params, slope_deg, depth, t_end, dt, scheme="bdf2", ...) -> InclineTransient
    solve_column_steady(params, half_width, wall_pressure, ...) -> ColumnSolution
    solve_column_transient(params, half_width, wall_pressure, t_end, dt, ...) -> ColumnTransient
    arrest_time(params, slope_deg, depth, ...) -> float    (yield-stress laws only)
    window_scan(params, slopes_deg, depth=0.01, ...) -> WindowResult
    column_window_scan(params, ratios, half_width=0.01, ...) -> WindowResult
    closed_forms.bagnold_profile / column_profile / newtonian_creep_profile

Layout: :mod:`~continuum.mesh` (graded MeshLine), :mod:`~continuum.stress` (law + yield
regularization), :mod:`~continuum.forms` (weak forms), :mod:`~continuum.problem` (assembly),
:mod:`~continuum.newton` (damped Newton), :mod:`~continuum.steady`, :mod:`~continuum.transient`
(BDF1/BDF2), :mod:`~continuum.incline`, :mod:`~continuum.column`, :mod:`~continuum.window`,
:mod:`~continuum.closed_forms`.
"""

from continuum import closed_forms
from continuum.arrest import arrest_time
from continuum.column import (
    ColumnSolution,
    ColumnTransient,
    driving_ratio,
    solve_column_steady,
    solve_column_transient,
    wall_pressure_for_ratio,
)
from continuum.incline import (
    InclineSolution,
    InclineTransient,
    solve_incline_steady,
    solve_incline_transient,
    startup_time,
)
from continuum.newton import ConvergenceError, NewtonSettings
from continuum.stress import DEFAULT_REGULARIZATION
from continuum.transient import TimeSeries
from continuum.window import WindowResult, WindowSettings, column_window_scan, window_scan

__all__ = [
    "DEFAULT_REGULARIZATION",
    "ColumnSolution",
    "ColumnTransient",
    "ConvergenceError",
    "InclineSolution",
    "InclineTransient",
    "NewtonSettings",
    "TimeSeries",
    "WindowResult",
    "WindowSettings",
    "arrest_time",
    "closed_forms",
    "column_window_scan",
    "driving_ratio",
    "solve_column_steady",
    "solve_column_transient",
    "solve_incline_steady",
    "solve_incline_transient",
    "startup_time",
    "wall_pressure_for_ratio",
    "window_scan",
]
