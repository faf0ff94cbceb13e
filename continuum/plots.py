"""Figures of the flow solvers: profiles and the window diagram (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from constitutive.plotting import pyplot, save
from continuum import closed_forms
from continuum.incline import InclineSolution
from continuum.window import OUTCOMES, WindowResult


def plot_profiles(
    path: str | Path, x: np.ndarray, series: dict[str, np.ndarray], xlabel: str,
    reference: dict[str, np.ndarray] | None = None, points: tuple[str, ...] = (),
) -> Path:
    """One panel per profile, plotted against the cross-stream coordinate ``x``.

    ``reference`` optionally adds a closed form (dashed) to the panels of the same name; the
    panels named in ``points`` are drawn as points at the sampling positions, without lines: at
    the quadrature points near a free surface a derived profile (I, mu) varies on the scale of
    the thinnest elements, and a line through those points zig-zags across the panel.
    """
    plt = pyplot()
    order = np.argsort(x, kind="stable")  # quadrature points are not ordered across elements
    x = np.asarray(x)[order]
    fig, axes = plt.subplots(1, len(series), figsize=(3.2 * len(series), 3.4), sharey=True)
    for ax, (name, values) in zip(np.atleast_1d(axes), series.items(), strict=True):
        if name in points:
            ax.plot(np.asarray(values)[order], x, ".", ms=2.5, label="solver (quadrature points)")
        else:
            ax.plot(np.asarray(values)[order], x, label="solver")
        if reference and name in reference:
            ax.plot(np.asarray(reference[name])[order], x, "k--", lw=1, label="closed form")
            ax.legend(fontsize=7)
        ax.set_xlabel(name)
    np.atleast_1d(axes)[0].set_ylabel(xlabel)
    return save(fig, path)


def plot_incline_profile(path: str | Path, solution: InclineSolution) -> Path:
    """The steady incline profile of a plain law (Gamma = 0) against its closed forms.

    u(z) against the Bagnold profile; I (or J) and mu as points at the quadrature points against
    the uniform ``I_zeta`` (:func:`continuum.closed_forms.window_number`) and ``tan(zeta)``.
    """
    s = solution
    exact = closed_forms.bagnold_profile(s.params, s.slope_deg, s.depth, s.z)
    tan = math.tan(math.radians(s.slope_deg))
    number = np.full_like(s.z, closed_forms.window_number(s.params, tan))
    label = "I" if s.params.law == "dry" else "J"
    return plot_profiles(
        path, s.z, {"u [m/s]": s.u, label: s.number, "mu": s.mu}, "z [m]",
        reference={"u [m/s]": exact, label: number, "mu": np.full_like(s.z, tan)}, points=(label, "mu"),
    )


def plot_window(path: str | Path, res: WindowResult) -> Path:
    """Outcome against slope (or driving ratio), from rest and from a flowing state, with the
    predicted thresholds (dashed) and the measured ones (dotted)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 2.8))
    for row, outs in ((1, res.from_rest), (0, res.from_flowing)):
        ax.scatter(res.controls, [OUTCOMES.index(o) + 0.1 * row for o in outs], s=14,
                   label="from rest" if row else "from a flowing state")
    for v, name in ((res.predicted_S, "S"), (res.predicted_D, "D")):
        ax.axvline(v, ls="--", c="k", lw=0.8)
        ax.text(v, len(OUTCOMES) - 0.6, f"delta_{name}")
    for v in (res.delta_S, res.delta_D):
        if math.isfinite(v):
            ax.axvline(v, ls=":", c="tab:red", lw=1.2)
    ax.set_yticks(range(len(OUTCOMES)), OUTCOMES)
    ax.set_xlabel("slope [deg]" if res.kind == "incline" else "rho_b g W / P_w")
    ax.legend(fontsize=7, loc="lower right")
    return save(fig, path)
