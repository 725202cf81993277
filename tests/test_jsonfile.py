"""Tests of the strict JSON writer."""

import json
import math

import numpy as np

from ecuboost.jsonfile import dumps, plain, write_json


def test_numpy_and_non_finite_values_become_plain_json():
    value = {"a": np.float64(1.5), "b": np.int64(3), "c": np.array([1.0, np.nan]), "d": math.inf,
             "e": np.bool_(True), 4: (np.float32(0.25), None, "x")}
    assert plain(value) == {"a": 1.5, "b": 3, "c": [1.0, None], "d": None, "e": True, "4": [0.25, None, "x"]}
    text = dumps(value)
    assert "NaN" not in text and "Infinity" not in text and text.endswith("\n")
    assert json.loads(text)["c"] == [1.0, None]


def test_write_json_creates_folders(tmp_path):
    path = write_json({"overshoot_kPa": float("nan")}, tmp_path / "run" / "metrics.json")
    assert json.loads(path.read_text()) == {"overshoot_kPa": None}
