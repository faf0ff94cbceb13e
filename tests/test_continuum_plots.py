"""The incline-profile figure: I and mu as points (no lines across the plot at the free surface)."""

from __future__ import annotations

import math

import numpy as np

from constitutive.params import GLASS_BEADS
from continuum import closed_forms, plots, solve_incline_steady


def test_incline_profile_draws_i_and_mu_as_points_on_their_closed_forms(tmp_path, monkeypatch):
    captured = {}
    save = plots.save

    def keep(fig, path):
        captured["fig"] = fig
        return save(fig, path)

    monkeypatch.setattr(plots, "save", keep)
    sol = solve_incline_steady(GLASS_BEADS, 25.0, 0.01, 40, 2)
    path = plots.plot_incline_profile(tmp_path / "profile.png", sol)
    assert path.stat().st_size > 0
    u_ax, i_ax, mu_ax = captured["fig"].axes
    assert u_ax.lines[0].get_linestyle() == "-"  # the velocity is a line
    tan = math.tan(math.radians(25.0))
    for ax, value in ((i_ax, closed_forms.window_number(GLASS_BEADS, tan)), (mu_ax, tan)):
        solver, reference = ax.lines[0], ax.lines[1]
        assert solver.get_linestyle() == "None" and solver.get_marker() == "."
        assert np.allclose(reference.get_xdata(), value)  # the uniform closed form, dashed
        # away from the last elements the points sit on it
        z = np.asarray(solver.get_ydata())
        x = np.asarray(solver.get_xdata())
        assert np.max(np.abs(x[z < 0.9 * sol.depth] / value - 1.0)) < 1e-3
