"""``SlopeSchedule.fmu``: the slope of a tilting plane as a function of time (pythonfmu slave).

A trapezoid in time: ``slope_start`` for ``t_hold``, a linear ramp to ``slope_peak`` over ``t_up``,
``slope_peak`` for ``t_peak``, a linear ramp to ``slope_end`` over ``t_down``, then ``slope_end``.
The output ``slope`` [deg] is the schedule at the FMU's time (after ``fmi2DoStep(t, h)``: at
``t + h``). This file imports only pythonfmu (the build copies it into the FMU as it is);
:func:`slope_at` is the one formula of the schedule, used by the master-side scenario too.
"""

from __future__ import annotations

from typing import Any

from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment

#: Parameters of the schedule with their default values (slopes [deg], durations [s]).
SCHEDULE_PARAMETERS: dict[str, float] = {
    "slope_start": 21.5, "slope_peak": 34.0, "slope_end": 19.0,
    "t_hold": 2.0, "t_up": 8.0, "t_peak": 3.0, "t_down": 8.0,
}


def slope_at(t: float, slope_start: float, slope_peak: float, slope_end: float,
             t_hold: float, t_up: float, t_peak: float, t_down: float) -> float:
    """The slope [deg] of the trapezoidal schedule at time ``t`` [s] (module docstring)."""
    if t < t_hold:
        return slope_start
    t -= t_hold
    if t < t_up:
        return slope_start + (slope_peak - slope_start) * t / t_up
    t -= t_up
    if t < t_peak:
        return slope_peak
    t -= t_peak
    if t < t_down:
        return slope_peak + (slope_end - slope_peak) * t / t_down
    return slope_end


class SlopeSchedule(Fmi2Slave):
    """A tilting plane's slope schedule: output ``slope`` [deg] of time."""

    author = "granular-rheology developers"
    description = "Trapezoidal slope schedule of a tilting plane (deg over time)"
    license = "BSD-3-Clause"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=30.0, step_size=0.01)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._time = 0.0
        for name, value in SCHEDULE_PARAMETERS.items():
            setattr(self, name, value)
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.slope = self._slope()
        self.register_variable(Real("slope", causality=Fmi2Causality.output, initial=Fmi2Initial.exact,
                                    getter=lambda: self._slope()))

    def _slope(self) -> float:
        try:
            return float(slope_at(self._time, *(float(getattr(self, n)) for n in SCHEDULE_PARAMETERS)))
        except (TypeError, ValueError, ZeroDivisionError):
            return float("nan")

    def do_step(self, current_time: float, step_size: float) -> bool:
        self._time = current_time + step_size
        return True

    def _get_fmu_state(self) -> dict[str, Any]:
        return {"time": self._time, **{n: getattr(self, n) for n in SCHEDULE_PARAMETERS}}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        self._time = float(state.get("time", self._time))
        for name in SCHEDULE_PARAMETERS:
            setattr(self, name, float(state.get(name, getattr(self, name))))
