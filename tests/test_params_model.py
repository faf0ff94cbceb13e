"""Parameter sets (validation, JSON, presets), the SI evaluation of the law, and tabReg regimes."""

import json
import math

import numpy as np
import pytest

from constitutive import model
from constitutive.params import BOYER_SUSPENSION, GLASS_BEADS, LawParameters, preset, resolve
from constitutive.regimes import Regime, classify_time_scales


def test_glass_bead_preset_is_jop_2006():
    # Jop, Forterre & Pouliquen, Nature 441, 727 (2006)
    assert GLASS_BEADS.delta_S_deg == pytest.approx(20.9, abs=1e-12)
    assert GLASS_BEADS.delta_D_deg == pytest.approx(32.76, abs=1e-12)
    assert GLASS_BEADS.I0 == 0.279


def test_suspension_preset_is_boyer_2011():
    # Boyer, Guazzelli & Pouliquen, PRL 107, 188301 (2011)
    p = preset("boyer-suspension")
    assert (p.mu1, p.mu2, p.J0, p.phi_m, p.law) == (0.32, 0.7, 0.005, 0.585, "suspension")


def test_json_round_trip(tmp_path):
    p = BOYER_SUSPENSION.replace(M=0.3, Gamma=2.0)
    f = p.save(tmp_path / "p.json", provenance={"by": "test"})
    assert LawParameters.load(f) == p
    assert resolve(f) == p
    assert LawParameters.from_json(json.dumps(p.to_dict())) == p


@pytest.mark.parametrize(
    "text,match",
    [
        ("{not json", "not valid JSON"),
        ('{"law": "dry", "mu1": 0.3}', "missing"),
        ('{"law": "dry", "mu1": 0.3, "mu2": 0.5, "I0": 0.3, "colour": 1}', "unknown"),
        ('{"law": "dry", "mu1": "x", "mu2": 0.5, "I0": 0.3}', "mu1"),
        ('{"law": "dry", "mu1": 0.6, "mu2": 0.5, "I0": 0.3}', "mu2"),
        ('{"format": "granular-rheology/law-parameters", "format_version": 1}', "parameters"),
        ('{"format": "other", "parameters": {}}', "format"),
    ],
)
def test_garbled_or_incomplete_file_is_a_clear_error(tmp_path, text, match):
    f = tmp_path / "bad.json"
    f.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        LawParameters.load(f)
    assert "bad.json" in str(err.value)


@pytest.mark.parametrize(
    "field,value",
    [("mu2", 0.1), ("grain_diameter", -1e-3), ("grain_diameter", float("nan")), ("I0", 0.0),
     ("packing_fraction", 0.7), ("Gamma", -1.0), ("law", "wet")],
)
def test_invalid_parameters_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        GLASS_BEADS.replace(**{field: value})


def test_parameters_are_immutable():
    with pytest.raises(AttributeError):
        GLASS_BEADS.mu1 = 0.1  # type: ignore[misc]


def test_evaluate_matches_the_law_and_definitions():
    gdot, P = np.array([0.5, 5.0, 50.0]), np.array([200.0, 200.0, 20.0])
    s = model.evaluate(GLASS_BEADS, gdot, P)
    I = gdot * GLASS_BEADS.grain_diameter * np.sqrt(GLASS_BEADS.grain_density / P)
    mu = GLASS_BEADS.mu1 + (GLASS_BEADS.mu2 - GLASS_BEADS.mu1) / (1 + GLASS_BEADS.I0 / I)
    np.testing.assert_allclose(s.mu, mu, rtol=1e-14)
    np.testing.assert_allclose(s.shear_stress, mu * P, rtol=1e-14)
    np.testing.assert_allclose(s.effective_viscosity, mu * P / gdot, rtol=1e-14)


def test_zero_shear_rate_limits():
    s = model.evaluate(GLASS_BEADS, 0.0, 100.0)
    assert s.shear_stress == pytest.approx(GLASS_BEADS.mu1 * 100.0)  # yield stress
    assert s.effective_viscosity == math.inf
    creeping = GLASS_BEADS.replace(Gamma=3.0, M=0.4)
    s0 = model.evaluate(creeping, 0.0, 100.0)
    s1 = model.evaluate(creeping, 1e-9, 100.0)
    assert s0.shear_stress == 0.0
    assert s0.effective_viscosity == pytest.approx(s1.effective_viscosity, rel=1e-6)


def test_zero_pressure_gives_zero_stress():
    s = model.evaluate(GLASS_BEADS, 3.0, 0.0)
    assert s.shear_stress == 0.0 and s.inertial_number == math.inf


def test_shear_rate_for_friction_inverts_evaluate():
    p = GLASS_BEADS.replace(Gamma=5.0, M=0.3)
    gdot = np.logspace(-6, 2, 30)
    mu = model.evaluate(p, gdot, 150.0).mu
    np.testing.assert_allclose(model.shear_rate_for_friction(p, mu, 150.0), gdot, rtol=1e-9)


def test_suspension_uses_viscous_number():
    s = model.evaluate(BOYER_SUSPENSION, 2.0, 100.0)
    J = BOYER_SUSPENSION.fluid_viscosity * 2.0 / 100.0
    assert s.viscous_number == pytest.approx(J)
    assert s.mu == pytest.approx(0.32 + 0.38 / (1 + 0.005 / J))


def test_evaluate_rejects_bad_input():
    with pytest.raises(ValueError, match="pressure"):
        model.evaluate(GLASS_BEADS, 1.0, -3.0)
    with pytest.raises(ValueError, match="shear_rate"):
        model.evaluate(GLASS_BEADS, float("nan"), 3.0)


@pytest.mark.parametrize(
    "scales,expected",
    [
        # (t_gamma, t_ff, t_eta, t_Gamma): the cells of tabReg
        ((1e3, 1.0, 0.0, 2.0), Regime.NEWTONIAN),
        ((1e6, 1.0, 0.0, 1e3), Regime.STRONGLY_COUPLED),
        ((1e3, 1.0, 0.0, math.inf), Regime.QUASI_STATIC),
        ((2.0, 1.0, 0.0, math.inf), Regime.DENSE_LIQUID),
        ((1e-3, 1.0, 0.0, math.inf), Regime.DILUTE_LIQUID),
        ((1e3, 1.0, 3.0, 5.0), Regime.SUSPENSION_NEWTONIAN),
        ((1e6, 1.0, 3.0, 1e4), Regime.SUSPENSION_STRONGLY_COUPLED),
        ((1e3, 1.0, 3.0, math.inf), Regime.SUSPENSION_QUASI_STATIC),
        ((3.0, 1.0, 3.0, math.inf), Regime.SUSPENSION_DENSE_LIQUID),
        ((1e-3, 1.0, 3.0, math.inf), Regime.DILUTE_VISCOUS),
        ((math.inf, 1.0, 0.0, 1.0), Regime.AT_REST),
    ],
)
def test_regime_table(scales, expected):
    assert classify_time_scales(*scales) is expected


def test_regime_of_a_bagnold_state_follows_I():
    # t_ff/t_gamma = I: quasi-static at I << 1, dense liquid at I ~ 0.1-1, dilute at I >> 1
    P = 100.0
    t_ff = GLASS_BEADS.grain_diameter * math.sqrt(GLASS_BEADS.grain_density / P)
    assert model.regime(GLASS_BEADS, 1e-3 / t_ff, P) is Regime.QUASI_STATIC
    assert model.regime(GLASS_BEADS, 0.3 / t_ff, P) is Regime.DENSE_LIQUID
    assert model.regime(GLASS_BEADS, 100 / t_ff, P) is Regime.DILUTE_LIQUID


@pytest.mark.parametrize("params", [GLASS_BEADS, GLASS_BEADS.replace(Gamma=4.0, M=0.3), BOYER_SUSPENSION])
def test_evaluate_point_is_evaluate_for_one_state(params):
    rng = np.random.default_rng(5)
    rates = np.concatenate([[0.0], 10.0 ** rng.uniform(-6, 4, 200)])
    pressures = np.concatenate([[50.0], 10.0 ** rng.uniform(-1, 6, 200)])
    pressures[5] = 0.0
    vec = model.evaluate(params, rates, pressures, 0.7)
    for k, (g, p) in enumerate(zip(rates, pressures, strict=True)):
        one = model.evaluate_point(params, float(g), float(p), 0.7)
        for name in ("mu", "shear_stress", "effective_viscosity", "inertial_number",
                     "viscous_number", "weissenberg_number"):
            assert getattr(one, name) == pytest.approx(float(getattr(vec, name)[k]), rel=1e-15), name


def test_evaluate_point_rejects_bad_input():
    with pytest.raises(ValueError, match="pressure"):
        model.evaluate_point(GLASS_BEADS, 1.0, float("nan"))
    with pytest.raises(ValueError, match="shear_rate"):
        model.evaluate_point(GLASS_BEADS, -1.0, 1.0)


def test_point_with_regime_is_evaluate_point_and_regime():
    for g, p in ((0.0, 100.0), (3.0, 100.0), (1e4, 1.0), (2.0, 0.0)):
        state, cell = model.evaluate_point_with_regime(BOYER_SUSPENSION, g, p, 0.3)
        assert state == model.evaluate_point(BOYER_SUSPENSION, g, p, 0.3)
        assert cell is model.regime(BOYER_SUSPENSION, g, p, 0.3)


def test_regime_at_zero_pressure_is_the_limit_of_small_pressure():
    # t_eta/t_ff = eta/(d sqrt(rho P)) grows without bound as P -> 0: a suspension stays one
    for params, eta in ((BOYER_SUSPENSION, 2.0), (GLASS_BEADS, 0.0)):
        assert model.regime(params, 5.0, 0.0, eta) is model.regime(params, 5.0, 1e-12, eta)


@pytest.mark.parametrize("bad", [float("inf"), float("nan"), -1.0])
def test_non_finite_physical_inputs_are_errors_in_both_paths(bad):
    for f in (model.evaluate, model.evaluate_point):
        with pytest.raises(ValueError, match="shear_rate"):
            f(GLASS_BEADS, bad, 100.0)
        with pytest.raises(ValueError, match="pressure"):
            f(GLASS_BEADS, 1.0, bad)
        with pytest.raises(ValueError, match="fluid_viscosity"):
            f(BOYER_SUSPENSION, 1.0, 100.0, bad)


def test_inverting_the_law_at_zero_pressure_is_an_error():
    with pytest.raises(ValueError, match="pressure"):
        model.shear_rate_for_friction(GLASS_BEADS.replace(Gamma=1.0, M=0.3), 0.3, 0.0)


@pytest.mark.parametrize("small", [1e-100, 1e-160, 1e-200])
def test_at_rest_with_vanishing_M_Gamma_is_the_closed_form_limit(small):
    # issue 14 item 9: M = Gamma = 1e-200 made M*Gamma underflow (ZeroDivisionError at rest).
    # At gdot = 0: mu = mu(0, 0) = 0 and eta_0 = P (mu1/(M Gamma) + (mu2 - mu1) t_ff/I0)
    # (eqmu3 at small I and Wi), which overflows to inf once mu1/(M Gamma) exceeds the float
    # range -- the M Gamma -> 0 limit, where the law has a yield stress and eta_0 = inf.
    params = GLASS_BEADS.replace(M=small, Gamma=small)
    P = 100.0
    t_ff = params.grain_diameter * math.sqrt(params.grain_density / P)
    expected = P * (params.mu1 / small / small + (params.mu2 - params.mu1) * t_ff / params.I0)
    for f in (model.evaluate, model.evaluate_point):
        state = f(params, 0.0, P)
        assert state.mu == 0.0 and state.shear_stress == 0.0 and state.weissenberg_number == 0.0
        assert float(state.effective_viscosity) == pytest.approx(expected, rel=1e-14)
    assert (expected == math.inf) is (small < 1e-155)
    assert model.regime(params, 0.0, P) is Regime.AT_REST
    # continuity with the law just off rest: the stress is mu1 P gdot/(M Gamma) + ...
    g = 1e-300
    assert model.evaluate_point(params, g, P).shear_stress == pytest.approx(
        float(model.evaluate(params, g, P).shear_stress), rel=1e-15
    )


@pytest.mark.parametrize(
    "value", [np.float32(0.25), np.float64(0.25), np.int64(1), np.uint8(1), np.float16(0.5), 1, 0.25]
)
def test_any_real_number_type_is_a_parameter(value):
    # issue 14 item 12: numpy float32/int64 were rejected; the field is stored as a Python float
    p = GLASS_BEADS.replace(M=value, Gamma=value, phi_m=np.float32(0.5))
    assert type(p.M) is float and p.M == float(value) and type(p.phi_m) is float
    assert LawParameters.from_json(p.to_json()) == p


@pytest.mark.parametrize(
    "field,value,match",
    [("M", True, "M must be a number"), ("Gamma", np.bool_(True), "Gamma must be a number"),
     ("M", np.float32("inf"), "M must be finite"), ("I0", np.float64("nan"), "I0 must be finite"),
     ("mu2", 10**400, "mu2 must be finite"), ("M", "0.3", "M must be a number"),
     ("M", 1j, "M must be a number"), ("phi_m", True, "phi_m must be a number or null"),
     ("name", 5, "name must be a string"), ("source", None, "source must be a string"),
     ("law", ["dry"], "law must be one of")],
    ids=["bool", "numpy-bool", "float32-inf", "nan", "huge-int", "string", "complex", "phi_m-bool",
         "name-int", "source-None", "law-list"],
)
def test_bool_non_finite_and_non_numbers_are_rejected(field, value, match):
    with pytest.raises(ValueError, match=match):
        GLASS_BEADS.replace(**{field: value})


def test_non_utf8_parameter_file_is_an_error_naming_the_file(tmp_path):
    # issue 14 item 12: the message lacked the file name
    f = tmp_path / "latin1.json"
    f.write_bytes('{"law": "dry", "name": "caf\u00e9"}'.encode("latin-1"))
    with pytest.raises(ValueError, match=r"latin1\.json: not a UTF-8 text file") as err:
        LawParameters.load(f)
    assert "latin1.json" in str(err.value)


def test_utf8_bom_parameter_file_is_read(tmp_path):
    f = tmp_path / "bom.json"
    f.write_text(GLASS_BEADS.to_json(), encoding="utf-8-sig")
    assert LawParameters.load(f) == GLASS_BEADS


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity"])
def test_non_strict_json_tokens_are_refused_naming_the_file(tmp_path, token):
    f = tmp_path / "loose.json"
    f.write_text(json.dumps({"parameters": GLASS_BEADS.to_dict(), "format": "granular-rheology/"
                             "law-parameters", "format_version": 1, "provenance": {"x": 1}})
                 .replace('"x": 1', f'"x": {token}'))
    for read in (LawParameters.load, __import__("constitutive.params").params.read_provenance):
        with pytest.raises(ValueError, match=rf"loose\.json: {token} is not strict JSON"):
            read(f)


def test_provenance_with_infinite_and_missing_numbers_round_trips_as_strict_json(tmp_path):
    # issue 14 item 4: "Out of range float values are not JSON compliant", no file named.
    # The representation: nan -> null, +-inf -> "inf"/"-inf"; read back it is json_safe's output.
    from constitutive.params import json_safe, read_provenance

    prov = {"Wi": [1.0, math.inf], "stderr": {"M": math.nan, "I0": np.float32(0.5)},
            "low": -math.inf, "n": np.int64(3), "ok": np.bool_(True), "t": (1, 2)}
    f = GLASS_BEADS.save(tmp_path / "p.json", provenance=prov)
    text = f.read_text()
    assert "NaN" not in text and "Infinity" not in text
    back = read_provenance(f)
    assert back == {"Wi": [1.0, "inf"], "stderr": {"M": None, "I0": 0.5}, "low": "-inf", "n": 3,
                    "ok": True, "t": [1, 2]}
    assert json_safe(back) == back
    assert LawParameters.load(f) == GLASS_BEADS


def test_save_is_atomic_and_a_bad_provenance_writes_nothing(tmp_path):
    f = GLASS_BEADS.save(tmp_path / "p.json")
    before = f.read_bytes()
    with pytest.raises(ValueError, match=r"p\.json: provenance: cannot write object"):
        BOYER_SUSPENSION.save(f, provenance={"bad": object()})
    assert f.read_bytes() == before
    BOYER_SUSPENSION.save(f)
    assert LawParameters.load(f) == BOYER_SUSPENSION
    assert sorted(x.name for x in tmp_path.iterdir()) == ["p.json"]  # no temporary file left
