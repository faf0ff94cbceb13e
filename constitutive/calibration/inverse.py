"""Inverse calibration: the schematic solver's parameters from a measured mu1, mu2, I0.

The unknowns are the stress and pressure vertices ``v_sigma``, ``v_P`` and the critical strain
``gamma_c`` of the advection factor (log-parametrised, so they stay positive). For a trial,
the forward calibration of the reference packing fraction alone (its Bagnold state and flow
curve, :mod:`constitutive.calibration.forward`) gives the eqmu3 constants ``mu1, mu2, I0``; a
bounded least-squares search makes them match the target within relative tolerance. The trials
of several starting points run on any executor (:mod:`constitutive.sweep`).

What is *fitted* (the three targets) and what the solver then *predicts* (``M`` and
``Gamma(phi)`` from the full forward calibration with the found parameters) are reported apart.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from constitutive import _checks as chk
from constitutive.calibration.forward import ForwardCalibration, ForwardSettings, forward_calibration
from constitutive.mct import ITTModel
from constitutive.params import GLASS_BEADS, LawParameters, json_safe
from constitutive.sweep import sweep_map

#: The unknowns of the inverse problem and their default starting values.
UNKNOWNS = ("v_sigma", "v_P", "gamma_c")
DEFAULT_STARTS: tuple[dict[str, float], ...] = (
    {k: float(getattr(ITTModel(), k)) for k in UNKNOWNS},  # the solver's own defaults
    {"v_sigma": 30.0, "v_P": 300.0, "gamma_c": 0.3},
)
_BAD = 10.0  # residual of a trial the solver could not evaluate


@dataclass(frozen=True)
class InverseResult:
    """Found solver parameters, the matched targets, and the full forward calibration with them."""

    target: dict[str, float]
    solver_parameters: dict[str, float]
    achieved: dict[str, float]
    relative_error: dict[str, float]
    evaluations: int
    forward: ForwardCalibration

    @property
    def max_relative_error(self) -> float:
        """Largest relative mismatch among the targets."""
        return max(abs(v) for v in self.relative_error.values())

    def law_parameters(self, base: LawParameters | None = None, pressure: float = 100.0) -> LawParameters:
        """The law with the solver's predictions (M, Gamma) and the matched mu1, mu2, I0."""
        return self.forward.law_parameters(base, pressure).replace(name="mct-inverse")

    def provenance(self, base: LawParameters | None = None, pressure: float = 100.0) -> dict[str, Any]:
        """JSON-ready report; says which numbers are fitted and which predicted."""
        fwd = self.forward.provenance(base, pressure)
        return json_safe({
            "kind": "inverse calibration of the schematic MCT solver to a measured mu(I)",
            "fitted": {
                "targets": self.target,
                "achieved": self.achieved,
                "relative_error": self.relative_error,
                "solver_parameters": self.solver_parameters,
            },
            "predicted": {
                "M": fwd["values"]["M"],
                "M_stderr": fwd["stderr"]["M"],
                "Gamma_of_phi": fwd["Gamma_of_phi"],
            },
            "evaluations": self.evaluations,
            "forward": fwd,
        })


def _reference_only(settings: ForwardSettings) -> ForwardSettings:
    return dataclasses.replace(settings, phis=(settings.reference_phi(),), phi_ref=None)


def _trial_law(theta: np.ndarray, settings: ForwardSettings) -> dict[str, float]:
    model = dict(settings.model) | {k: float(math.exp(v)) for k, v in zip(UNKNOWNS, theta, strict=True)}
    trial = dataclasses.replace(_reference_only(settings), model=model)
    fc = forward_calibration(trial, executor="serial", quiet=True)
    law = fc.reference.law
    if law.unidentifiable:
        raise ValueError(f"trial {model}: the flow curve does not identify {list(law.unidentifiable)}")
    return law.values


def _search(args: tuple[dict[str, float], dict[str, float], ForwardSettings, float]) -> dict[str, Any]:
    start, target, settings, rtol = args
    names = ("mu1", "mu2", "I0")
    count = 0

    def residual(theta: np.ndarray) -> np.ndarray:
        nonlocal count
        count += 1
        try:
            got = _trial_law(theta, settings)
        except (ValueError, RuntimeError):
            return np.full(3, _BAD)
        return np.array([got[k] / target[k] - 1.0 for k in names])

    x0 = np.log([start[k] for k in UNKNOWNS])
    lo, hi = np.log([1e-2, 0.0 + 1e-3, 1e-3]), np.log([1e5, 1e5, 10.0])
    sol = least_squares(residual, np.clip(x0, lo + 1e-9, hi - 1e-9), bounds=(lo, hi),
                        diff_step=1e-3, xtol=1e-10, ftol=1e-12, gtol=1e-12, max_nfev=200)
    return {"theta": sol.x.tolist(), "cost": float(sol.cost), "evaluations": count,
            "worst": float(np.max(np.abs(sol.fun))), "target_rtol": rtol}


def inverse_calibration(
    target: LawParameters | None = None,
    settings: ForwardSettings | None = None,
    starts: tuple[dict[str, float], ...] = DEFAULT_STARTS,
    rtol: float = 0.02,
    executor: Executor | str | None = None,
    quiet: bool | None = None,
) -> InverseResult:
    """Find ``v_sigma, v_P, gamma_c`` whose forward calibration gives the target mu1, mu2, I0.

    ``target`` defaults to the glass beads of Jop et al. (2006). Several starting points are
    searched in parallel on ``executor``; the best is kept. Raises ``RuntimeError`` when no search
    reaches ``rtol`` (relative) on every target: the schematic model cannot represent it.
    """
    target = target or GLASS_BEADS
    settings = settings or ForwardSettings()
    chk.positive("rtol", rtol)
    goal = {"mu1": target.mu1, "mu2": target.mu2, "I0": target.I0}
    if goal["mu1"] <= 0.0:
        raise ValueError(f"target mu1 must be > 0 for a relative match, got {goal['mu1']!r}")
    runs = sweep_map(_search, [(s, goal, settings, rtol) for s in starts], executor,
                     label="inverse calibration", quiet=quiet)
    best = min(runs, key=lambda r: r["cost"])
    found = {k: float(math.exp(v)) for k, v in zip(UNKNOWNS, best["theta"], strict=True)}
    model = dict(settings.model) | found
    full = forward_calibration(dataclasses.replace(settings, model=model), executor, quiet)
    law = full.reference.law
    if any(k not in law.values for k in goal):
        raise RuntimeError(f"inverse calibration: with {found} the flow curve does not identify "
                           f"{list(law.unidentifiable)}")
    achieved = {k: law.values[k] for k in goal}
    err = {k: achieved[k] / goal[k] - 1.0 for k in goal}
    result = InverseResult(goal, found, achieved, err, sum(r["evaluations"] for r in runs), full)
    if result.max_relative_error > rtol:
        raise RuntimeError(
            f"inverse calibration reached only {result.max_relative_error:.3%} relative error "
            f"(target {rtol:.1%}): achieved {achieved} for target {goal} with {found}"
        )
    return result
