"""The regime label names the half of tabReg (dry granular liquid or granular suspension)."""

from __future__ import annotations

import pytest

from constitutive.regimes import Regime, classify_time_scales


def test_dry_and_suspension_quasi_static_have_different_labels():
    # issue 12: both used to print "quasi static"; tabReg has a quasi-static cell in each half
    dry = classify_time_scales(t_gamma=1.0, t_ff=1e-3, t_eta=1e-6, t_Gamma=float("inf"))
    wet = classify_time_scales(t_gamma=1.0, t_ff=1e-6, t_eta=1e-3, t_Gamma=float("inf"))
    assert dry is Regime.QUASI_STATIC and wet is Regime.SUSPENSION_QUASI_STATIC
    assert dry.label == "dry, quasi static"
    assert wet.label == "suspension, quasi static"


@pytest.mark.parametrize("regime", [r for r in Regime if r is not Regime.AT_REST])
def test_every_label_says_dry_or_suspension_and_labels_are_unique(regime):
    family, cell = regime.label.split(", ")
    assert family == ("suspension" if regime.is_suspension else "dry") == regime.family
    assert cell == regime.cell
    assert [r.label for r in Regime].count(regime.label) == 1


def test_at_rest_label():
    assert Regime.AT_REST.label == "at rest" and Regime.AT_REST.family == "at rest"
