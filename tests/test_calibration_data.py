"""Calibration of the law against a user's data (issue 4): recovery, errors, nothing written."""

import math

import numpy as np
import pytest

from constitutive import laws
from constitutive.calibration import CalibrationData, calibrate_csv, fit_law, read_csv
from constitutive.calibration.fit import within_standard_errors

TRUTH = {"mu1": math.tan(math.radians(20.9)), "mu2": math.tan(math.radians(32.76)), "I0": 0.279}


def _synthetic(seed, n=40, with_wi=False, noise=0.02):
    rng = np.random.default_rng(seed)
    I = np.logspace(-4, 0.5, n)
    if with_wi:
        Wi = np.logspace(-2, 3, n)
        rng.shuffle(Wi)
        mu = laws.mu_I_Wi(I, Wi, TRUTH["mu1"], TRUTH["mu2"], TRUTH["I0"], 0.5)
    else:
        Wi = None
        mu = laws.mu_I(I, TRUTH["mu1"], TRUTH["mu2"], TRUTH["I0"])
    return CalibrationData("I", I, mu * (1 + noise * rng.standard_normal(n)), Wi)


def test_fit_recovers_mu_I_parameters_within_two_standard_errors():
    r = fit_law(_synthetic(7))
    assert r.form == "mu_I"
    assert within_standard_errors(r, TRUTH, 2.0), (r.values, r.stderr)
    assert r.residual_rms == pytest.approx(0.02, rel=0.35)  # the noise level


def test_fit_recovers_M_with_Wi_data():
    r = fit_law(_synthetic(3, with_wi=True))
    assert r.form == "mu_I_Wi"
    assert within_standard_errors(r, TRUTH | {"M": 0.5}, 2.0), (r.values, r.stderr)


def test_standard_errors_have_their_nominal_coverage():
    # Over many noise draws, |fit - truth| <= 2 SE should hold ~95 % of the time.
    hits = [within_standard_errors(fit_law(_synthetic(s)), TRUTH, 2.0) for s in range(40)]
    assert 0.75 <= np.mean(hits) <= 1.0


def test_noise_free_data_are_fitted_exactly():
    r = fit_law(_synthetic(0, noise=0.0))
    for k, v in TRUTH.items():
        assert r.values[k] == pytest.approx(v, rel=1e-7)


def test_csv_round_trip_writes_parameter_file_and_plot(tmp_path):
    d = _synthetic(11)
    f = tmp_path / "data.csv"
    f.write_text("I,mu\n" + "\n".join(f"{float(x)!r},{float(m)!r}" for x, m in zip(d.x, d.mu, strict=True)))
    result, params, written = calibrate_csv(f, out_dir=tmp_path / "out")
    assert [p.name for p in written] == ["calibrated_parameters.json", "calibration_residuals.png"]
    assert params.mu1 == result.values["mu1"] and params.law == "dry"
    from constitutive.params import LawParameters

    assert LawParameters.load(written[0]) == params


@pytest.mark.parametrize(
    "text,match",
    [
        ("I,friction\n0.1,0.4\n", "missing column 'mu'"),
        ("x,mu\n0.1,0.4\n", "missing column 'I'"),
        ("I,mu\n0.1,0.4\n0.2,abc\n", "row 3, column 'mu': not a number"),
        ("I,mu\n0.1,0.4\n-0.2,0.5\n", "row 3, column 'I'"),
        ("I,mu\n0.1,0.4\n0.0,0.5\n", "row 3, column 'I'"),
        ("I,mu\n0.1,2.4\n", "row 2, column 'mu': must lie in"),
        ("I,mu\n0.1,0.4,7\n", "row 2: 3 cells"),
        ("I,mu,shear_rate\n0.1,0.4,1\n", "'gamma' is needed"),
        ("I,mu\n", "no data rows"),
        ("I,mu\n0.1,0.4\n0.2,0.45\n0.3,0.5\n", "3 points cannot determine 3 parameters"),
    ],
)
def test_bad_csv_names_file_row_and_column_and_writes_nothing(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=match) as err:
        calibrate_csv(f, out_dir=out)
    assert "bad.csv" in str(err.value)
    assert not out.exists()


def test_shear_rate_and_gamma_columns_give_Wi(tmp_path):
    f = tmp_path / "wi.csv"
    f.write_text("I,mu,shear_rate,Gamma\n0.01,0.3,2.0,4.0\n0.1,0.5,1.0,0\n")
    d = read_csv(f)
    np.testing.assert_array_equal(d.Wi, [0.5, np.inf])


def test_wrong_form_for_data_is_rejected():
    with pytest.raises(ValueError, match="needs Wi data"):
        fit_law(_synthetic(1), form="mu_I_Wi")
    with pytest.raises(ValueError, match="'J' column"):
        fit_law(_synthetic(1), form="mu_J")


def test_utf8_bom_csv_from_a_spreadsheet_is_read(tmp_path):
    # issue 14 item 8: "missing column 'I' ... found ['\ufeffI', 'mu']"
    f = tmp_path / "excel.csv"
    f.write_text("I,mu\r\n0.01,0.40\r\n0.1,0.50\r\n", encoding="utf-8-sig")
    assert f.read_bytes().startswith(b"\xef\xbb\xbf")
    d = read_csv(f)
    assert d.kind == "I"
    np.testing.assert_array_equal(d.x, [0.01, 0.1])
    np.testing.assert_array_equal(d.mu, [0.40, 0.50])


@pytest.mark.parametrize("cell", ["1_0", "0.1_5", "\u0661\u0660", "0x10", "1e", "--1", "1,5", "nan_"])
def test_what_only_python_float_accepts_is_rejected_naming_the_cell(tmp_path, cell):
    # issue 14 item 8: a cell 1_0 was read as 10 (float() accepts underscores, Arabic digits)
    f = tmp_path / "odd.csv"
    f.write_text(f'I,mu\n0.01,0.4\n"{cell}",0.5\n', encoding="utf-8")
    with pytest.raises(ValueError, match=r"odd\.csv: row 3, column 'I': not a number") as err:
        read_csv(f)
    assert repr(cell) in str(err.value)


@pytest.mark.parametrize(
    "cell,value", [("10", 10.0), ("+1.5e-3", 1.5e-3), (".5", 0.5), ("2.", 2.0), (" 3E2 ", 300.0)]
)
def test_plain_decimal_numbers_are_read(tmp_path, cell, value):
    f = tmp_path / "ok.csv"
    f.write_text(f"I,mu,Wi\n{cell},0.4,inf\n0.2,0.5,Infinity\n")
    d = read_csv(f)
    assert d.x[0] == value and np.all(np.isinf(d.Wi))


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(c)) if not isinstance(c, str) else c
                                                        for c in r) for r in rows) + "\n")
    return path


def _strict_load(path):
    import json

    def refuse(token):
        raise AssertionError(f"{path.name} holds the non-JSON token {token}")

    return json.loads(path.read_text(), parse_constant=refuse)


@pytest.mark.parametrize("columns", ["Wi", "Gamma"])
def test_wi_infinite_data_fit_mu_I_and_say_M_is_not_identified(tmp_path, columns):
    # issue 14 item 4: Wi = inf (Gamma = 0) data failed with "Out of range float values are not
    # JSON compliant" (no file named); eqmu3 at Wi = inf is mu(I) exactly: M has no effect.
    I = np.logspace(-4, 0, 12)
    mu = laws.mu_I(I, TRUTH["mu1"], TRUTH["mu2"], TRUTH["I0"])
    if columns == "Wi":
        f = _write(tmp_path / "wiinf.csv", "I,Wi,mu", [(i, "inf", m) for i, m in zip(I, mu, strict=True)])
    else:
        f = _write(tmp_path / "g0.csv", "I,shear_rate,Gamma,mu",
                   [(i, 100 * i, 0.0, m) for i, m in zip(I, mu, strict=True)])
    result, params, written = calibrate_csv(f, out_dir=tmp_path / "out", plot=False)
    assert result.form == "mu_I_Wi"
    assert result.unidentifiable == ("M",)
    assert set(result.values) == set(result.stderr) == {"mu1", "mu2", "I0"}
    for k, v in TRUTH.items():  # noise-free data: the identified parameters are exact
        assert result.values[k] == pytest.approx(v, rel=1e-7)
        assert math.isfinite(result.stderr[k])
    assert np.all(np.isnan(result.covariance[3])) and np.all(np.isfinite(result.covariance[:3, :3]))
    assert params.M == 0.0 and params.Gamma == 0.0  # M from the base set (glass beads)
    doc = _strict_load(written[0])
    prov = doc["provenance"]
    assert prov["unidentifiable"] == ["M"]
    assert prov["values"]["M"] is None and prov["stderr"]["M"] is None
    assert prov["stderr"]["mu1"] == result.stderr["mu1"]


def test_constant_mu_fits_the_plateau_and_says_I0_is_not_identified(tmp_path):
    # mu = 0.5 everywhere: mu1 = mu2 = 0.5 and then I0 has no effect (was: inf errors, silently)
    I = np.logspace(-4, 0, 12)
    f = _write(tmp_path / "const.csv", "I,mu", [(i, 0.5) for i in I])
    result, params, written = calibrate_csv(f, out_dir=tmp_path / "out")
    assert result.unidentifiable == ("I0",)
    assert result.values["mu1"] == pytest.approx(0.5, rel=1e-9)
    assert result.values["mu2"] == pytest.approx(0.5, rel=1e-9)
    assert all(math.isfinite(v) for v in result.stderr.values())
    assert params.I0 == 0.279  # not identified: from the base set
    np.testing.assert_allclose(laws.mu_I(I, params.mu1, params.mu2, params.I0), 0.5, rtol=1e-9)
    assert _strict_load(written[0])["provenance"]["stderr"]["I0"] is None
    assert [w.name for w in written] == ["calibrated_parameters.json", "calibration_residuals.png"]


def test_identical_rows_identify_nothing_and_are_an_error_writing_nothing(tmp_path):
    # 12 copies of one point: one equation for three unknowns (was: stderr 0, silently)
    f = _write(tmp_path / "same.csv", "I,mu", [(0.01, 0.5)] * 12)
    with pytest.raises(ValueError, match=r"same\.csv: the data identify none of the parameters.*"
                                         r"12 points, 1 distinct"):
        calibrate_csv(f, out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_summary_is_strict_json_with_null_for_what_is_not_identified():
    import json

    I = np.logspace(-4, 0, 10)
    d = CalibrationData("I", I, laws.mu_I(I, 0.3, 0.6, 0.1), np.full(I.size, np.inf))
    s = fit_law(d).summary()
    text = json.dumps(s, allow_nan=False)
    assert json.loads(text)["values"]["M"] is None and s["unidentifiable"] == ["M"]
    assert list(s["values"]) == ["mu1", "mu2", "I0", "M"]


def test_well_posed_fit_identifies_every_parameter():
    r = fit_law(_synthetic(3, with_wi=True))
    assert r.unidentifiable == () and set(r.values) == {"mu1", "mu2", "I0", "M"}
    assert np.all(np.isfinite(r.covariance))
