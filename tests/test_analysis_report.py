"""The analysis report: JSON fields, and residual structure no catalogue effect explains is left unnamed."""

import numpy as np
import pytest

import synthetic

from ecuboost.analysis import extend, loading, report, residuals, submodels


def test_residual_statistics_against_hand_built_series():
    rng = np.random.default_rng(0)
    white = rng.normal(size=4000)
    assert residuals.ljung_box(white)[1] > 0.01
    t = np.arange(4000) / 80.0
    tone = np.sin(2 * np.pi * 3.3 * t)
    assert residuals.ljung_box(tone + 0.1 * white)[1] < 1e-6
    assert abs(residuals.dominant_frequency(tone + 0.1 * white, 80.0) - 3.3) < 0.2
    x = rng.normal(size=4000)
    lagged = np.roll(x, 8)  # residual follows the input 8 samples (0.1 s) later
    corr, lag_s = residuals.cross_correlation(lagged, x, 80.0)
    assert corr > 0.99 and abs(lag_s - 0.1) < 1e-9


def test_report_fields_and_an_unexplained_disturbance_is_not_named():
    cols, _ = synthetic.generate(31, effects={}, fs_hz=80.0)
    t = cols["t"]
    cols["p_wg"] = cols["p_wg"] + 3.0 * np.sin(2 * np.pi * 0.7 * t)  # not in the catalogue, unrelated to N
    data = loading.prepare(cols, "disturbed")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    assert not [e["name"] for e in rep["effects"] if e["supported"]]
    for e in rep["effects"]:
        assert set(e) == {"name", "signal", "supported", "confidence", "parameters", "evidence", "gain"}
        assert set(e["gain"]) == {"metric", "before", "after", "heldout"} and 0.0 <= e["confidence"] <= 1.0
    hint = {u["signal"]: u for u in rep["unexplained"]}["p_wg"]
    assert abs(hint["dominant_hz"] - 0.7) < 0.1
    assert rep["coverage"]["pressure"]["checked"] and rep["coverage"]["position"]["checked"]
    assert rep["coverage"]["boost"] == {"checked": False, "missing_columns": ["p_ic"]}


def test_report_says_what_the_nominal_model_gets_wrong_per_path(tmp_path):
    cols, _ = synthetic.generate(41, effects={"sensor_bias": {"bias": 4.0, "sensor": "p_wg"}}, duration_s=60.0,
                                 fs_hz=80.0)
    data = loading.prepare(cols, "biased")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    errors = {n["path"]: n for n in rep["nominal_errors"]}
    assert set(errors) == {"pressure", "position"}
    r = cols["p_wg"] - submodels.predict_pressure(analysis.fitted, cols)  # every sample of one record is usable
    pressure = errors["pressure"]
    assert pressure["unit"] == "kPa" and pressure["samples"] == r.size
    assert pressure["bias"] == pytest.approx(float(np.mean(r)), rel=1e-9)
    assert pressure["rms"] == pytest.approx(float(np.sqrt(np.mean(r * r))), rel=1e-9)
    assert pressure["rms_extended"] < 0.5 * pressure["rms"]  # the bias found explains most of it
    fast = cols["N"] >= 4500.0
    if fast.sum() > 10:
        assert pressure["worst_speed_region"]["rms"] >= float(np.sqrt(np.mean(r[fast] ** 2))) - 1e-9
    # the position takes the measured (biased) p_wg: its nominal error shows as the fitted opening-pressure offset
    assert errors["position"]["free_parameters"]["dp0_kPa"] == pytest.approx(4.0, abs=0.5)
    report.write_human(analysis, rep, tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "## What the nominal model gets wrong" in text and "## Paths checked" in text
    assert f"| pressure | p_wg | {r.size} | {np.mean(r):+.3g} kPa | {np.sqrt(np.mean(r * r)):.3g} kPa |" in text
    assert "- boost: not checked, missing p_ic" in text


def test_long_series_are_plotted_as_their_envelope():
    t = np.arange(100_000) * 0.0125
    y = np.sin(t) + (np.arange(t.size) == 54_321) * 9.0  # one spike must survive
    te, ye = report.envelope(t, y, bins=1000)
    assert te.size == ye.size == 2000 and np.all(np.diff(te) >= 0)
    assert ye.max() == y.max() and ye.min() == y.min()
    short = y[:1500]
    assert report.envelope(t[:1500], short, bins=1000)[1] is short  # up to twice the bins: drawn as it is


@pytest.mark.parametrize("n, nperseg, fs_hz", [(288001, 640, 80.0), (1000, 320, 80.0), (401, 401, 20.0),
                                               (1234, 77, 13.0)])
def test_welch_equals_scipy(n, nperseg, fs_hz):
    from scipy.signal import welch

    x = np.random.default_rng(n).normal(size=n) + np.sin(0.3 * np.arange(n))
    f_ref, p_ref = welch(x, fs=fs_hz, nperseg=nperseg)
    f, p = residuals.welch(x, fs_hz, nperseg)
    np.testing.assert_array_equal(f, f_ref)
    np.testing.assert_allclose(p, p_ref, rtol=1e-12, atol=1e-14 * p_ref.max())


def test_ljung_box_p_value_is_scipys_chi2_survival():
    from scipy.stats import chi2

    x = np.random.default_rng(3).normal(size=500)
    x[1:] += 0.2 * x[:-1]
    q, p = residuals.ljung_box(x)
    assert q > 0 and p == pytest.approx(chi2.sf(q, residuals.LJUNG_BOX_LAGS), rel=1e-12)


def test_a_fallback_that_does_not_describe_the_data_either_does_not_stand_for_the_path_after_the_named_causes():
    # a 12 s pull at 10 Hz without the calibration: boost on target, little for the plant to explain (under half),
    # and the empirical fallback explains less still; the path's error after the named causes is its own, not the
    # failed fallback's (seed 9325: such a pull under the shipped [integral] controller)
    cols, _, _ = synthetic.generate_pull(9325, {}, fs_hz=10.0, duration_s=12.0)
    data = loading.prepare(cols, "pull at 10 Hz")
    analysis = extend.analyse(data)
    rep = report.build_report(analysis, data)
    structure = next(m for m in rep["model_structure"] if m["submodel"] == "boost")
    assert not structure["fallback"]["describes"] and "boost" not in analysis.fallbacks
    boost = next(n for n in rep["nominal_errors"] if n["path"] == "boost")
    assert boost["rms_extended"] == pytest.approx(boost["rms"])
