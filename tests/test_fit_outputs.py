"""A test bench's record (wastegate position and shaft speed logged besides boost): every logged output is fitted
and judged, and held-out records (at the speeds of the training record: docs/fit.md, limits) judge the fit."""

import numpy as np
import pytest

from ecuboost.analysis.loading import combine, prepare
from ecuboost.fit.pipeline import fit_records
from ecuboost.plant import load_plant_parameters

import hidden_engine

ENGINE = {"turbine_power": np.log(1.2), "inertia": np.log(0.7), "spring_pressure": -8.0,
          "compressor_efficiency": np.log(0.95), "wastegate_gain": np.log(1.15)}


@pytest.fixture(scope="module")
def lab_fit():
    training, _, noise = hidden_engine.record(11, "steps", duration_s=12.0, fs_hz=20.0, engine=ENGINE,
                                              columns=hidden_engine.LAB_COLUMNS)
    heldout, _, _ = hidden_engine.record(12, "steps", duration_s=8.0, fs_hz=20.0, engine=ENGINE,
                                         columns=hidden_engine.LAB_COLUMNS, speeds_rpm=(2700.0, 3000.0))
    data = combine([prepare(training, "lab training")], [prepare(heldout, "lab held out")])
    return fit_records(data, load_plant_parameters()), noise


def test_every_logged_output_is_judged(lab_fit):
    result, _ = lab_fit
    assert set(result.figures) == {"p_ic", "wg_pos", "w_tc"}
    for name, figures in result.figures.items():
        assert figures["fit_heldout"]["rms"] < 0.5 * figures["nominal_heldout"]["rms"], name


def test_held_out_records_judge_the_fit(lab_fit):
    result, noise = lab_fit
    assert result.scheme.name == "held-out records"
    p_ic = result.figures["p_ic"]
    assert p_ic["fit_heldout"]["samples"] > 100
    assert p_ic["fit_heldout"]["rms"] <= p_ic["baseline_heldout"]["rms"]


def test_the_position_path_is_identified_with_the_position_logged(lab_fit):
    result, _ = lab_fit
    from ecuboost.fit import parameters

    fitted = {parameters.NAMES[i] for i in result.estimate.selected}
    assert {"spring_pressure", "wastegate_gain", "inertia"} <= fitted
