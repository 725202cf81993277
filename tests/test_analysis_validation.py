"""Validation fitted to the record: time split, blocked cross-validation for short records, held-out records."""

import json

import numpy as np
import pytest
import synthetic

from ecuboost.analysis import extend, loading, validation
from ecuboost.cli import main
from ecuboost.measured import write_measured

DELAY = {"transport_delay": {"delay_s": 0.25}}


def test_blocked_folds_are_contiguous_blocks_that_cover_the_record_once():
    t = np.arange(0.0, 7.0, 0.05)
    scheme = validation.blocked_folds(t, np.ones(t.size, dtype=bool))
    held = np.sum([h for _, h in scheme.folds], axis=0)
    assert len(scheme.folds) == validation.FOLDS and np.all(held == 1)
    for train, heldout in scheme.folds:
        assert not np.any(train & heldout)
        starts = np.flatnonzero(np.diff(heldout.astype(int)) == 1)
        assert heldout.sum() * 0.05 >= validation.FOLD_BLOCK_S - 1e-9 and starts.size <= 1


def test_a_record_shorter_than_the_time_split_is_cross_validated_and_the_effect_found():
    cols, _ = synthetic.generate(21, effects=DELAY, duration_s=10.0, fs_hz=50.0)
    analysis = extend.analyse(loading.prepare(cols, "short"))
    assert analysis.scheme.name == "blocked cross-validation"
    found = {f.name: f for f in analysis.findings if f.supported}
    assert set(found) == {"transport_delay"}, {n: f.parameters for n, f in found.items()}
    assert abs(found["transport_delay"].parameters["delay_s"] - 0.25) <= 0.02
    assert found["transport_delay"].gain["heldout"]["scheme"].startswith("blocked cross-validation")


def test_a_five_second_clean_record_gives_no_effect():
    cols, _ = synthetic.generate(22, effects={}, duration_s=5.0, fs_hz=80.0)
    analysis = extend.analyse(loading.prepare(cols, "five"))
    assert not [f.name for f in analysis.findings if f.supported]


def test_several_training_records_and_a_heldout_record_from_the_command_line(tmp_path):
    paths = []
    for i, (seed, fs_hz) in enumerate(((31, 50.0), (32, 80.0), (33, 50.0))):
        cols, _ = synthetic.generate(seed, effects=DELAY, duration_s=8.0, fs_hz=fs_hz)
        paths.append(tmp_path / f"r{i}.csv")
        write_measured(paths[-1], cols)
    out = tmp_path / "r.json"
    assert main(["analyze", str(paths[0]), str(paths[1]), "--heldout", str(paths[2]), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    assert rep["validation"].startswith("held-out records")
    assert [r["role"] for r in rep["records"]] == ["training", "training", "held out"]
    found = [e for e in rep["effects"] if e["supported"]]
    assert [e["name"] for e in found] == ["transport_delay"]
    assert found[0]["gain"]["heldout"]["scheme"] == rep["validation"]


def test_a_record_under_five_seconds_is_refused(tmp_path, capsys):
    cols, _ = synthetic.generate(11, effects=DELAY, duration_s=4.0, fs_hz=80.0)
    path = tmp_path / "short.csv"
    write_measured(path, cols)
    assert main(["analyze", str(path)]) == 2
    assert "short.csv: 4 s of data; the analysis needs at least 5 s" in capsys.readouterr().err
