"""Figures of the forward calibration: the paper's Fig. 3, figmufit (solver points and fitted law).

The paper's six figures, numbered as in the paper, are :mod:`constitutive.figures`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from constitutive.calibration.forward import ForwardCalibration
from constitutive.plotting import pyplot, save


def plot_mufit(fc: ForwardCalibration, path: str | Path, against: str = "Pe") -> Path:
    """mu against Pe (or I) per packing fraction: solver points and the fitted law (Fig. 3, figmufit)."""
    if against not in ("Pe", "I"):
        raise ValueError(f"against must be 'Pe' or 'I', got {against!r}")
    plt = pyplot()
    n = len(fc.states)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.2 * rows), squeeze=False, sharey=True)
    for ax, s in zip(axes.flat, fc.states, strict=False):
        x = s.Pe if against == "Pe" else s.I
        ax.semilogx(x, s.mu, "o", ms=3, color="tab:blue", label="MCT solver")
        ax.semilogx(x, s.model_mu(s.Pe), "-", color="tab:red", label="eqmu2 fit")
        ax.semilogx(x, s.law_mu(), "--", color="k", lw=1, label="eqmu3 fit")
        ax.set_title(f"phi = {s.phi:.3f} ({'glass' if s.glass else 'liquid'})", fontsize=9)
        ax.set_xlabel(against)
    for ax in axes[:, 0]:
        ax.set_ylabel("mu")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"flow curves and fitted law, eps = {fc.settings.eps:g}")
    return save(fig, path)


def plot_flow_curves(fc: ForwardCalibration, path: str | Path) -> Path:
    """sigma/(nT) against Pe for every packing fraction (the main panel of the paper's Fig. 1)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for s in fc.states:
        sigma = s.mu * s.pressure
        ax.loglog(s.Pe, sigma, "-o", ms=2, label=f"phi = {s.phi:.3f}{' (glass)' if s.glass else ''}")
        ax.plot([s.Pe_B], [s.mu_B * s.P_B], "k*", ms=7)
    ax.set_xlabel("Pe")
    ax.set_ylabel("sigma / (n T)")
    ax.set_title("flow curves (stars: Bagnold points)")
    ax.legend(fontsize=7)
    return save(fig, path)


def plot_mu_I(fc: ForwardCalibration, path: str | Path) -> Path:
    """mu against I: every solver point, the Bagnold points, and the calibrated law (eqmui).

    Not a figure of the paper (its Figs. 3 and 4 show mu(Pe) and I(Pe))."""
    from constitutive import laws

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for s in fc.states:
        ax.semilogx(s.I, s.mu, ".", ms=3, label=f"phi = {s.phi:.3f}")
    ax.semilogx([s.I_B for s in fc.states], [s.mu_B for s in fc.states], "k*", ms=8, label="Bagnold")
    v = fc.reference.law.optimum
    grid = np.logspace(-9, 0, 200)
    ax.semilogx(grid, laws.mu_I(grid, v["mu1"], v["mu2"], v["I0"]), "r-", label="calibrated mu(I)")
    ax.set_xlabel("I")
    ax.set_ylabel("mu")
    ax.legend(fontsize=7)
    return save(fig, path)


#: Former name (the figure is the paper's Fig. 3, figmufit, not Fig. 5).
plot_fig5 = plot_mufit
