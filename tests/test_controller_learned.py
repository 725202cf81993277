"""The learned feedforward correction outside the tick: its file round-trips, bad files name file and key, folding."""

import numpy as np
import pytest

from ecuboost.controller import Controller, folded, read_learned, write_learned, zero_table
from ecuboost.errors import CalibrationError

from calibrations import controller_calibration


def calibration():
    """The test fixture with adaptation on (limit 8 %)."""
    return controller_calibration().updated({"feedforward_adaptation": {"enabled": True, "limit_pct": 8.0}})


def table():
    """A 5 x 5 correction (%) within the 8 % bound, with awkward numbers."""
    return np.linspace(-7.999, 7.5, 25).reshape(5, 5) / 3.0


def test_the_file_round_trips_exactly_and_is_replaced_atomically(tmp_path):
    cal = calibration()
    path = write_learned(tmp_path / "nvm" / "learned.toml", cal, table())
    assert np.array_equal(read_learned(path, cal), table())
    write_learned(path, cal, zero_table(cal))
    assert not read_learned(path, cal).any()
    assert sorted(p.name for p in path.parent.iterdir()) == ["learned.toml"]
    text = path.read_text()
    assert 'format = "ecuboost learned feedforward correction"' in text and "version = 1" in text


def test_a_controller_starts_from_a_table_and_exposes_it_as_its_state(tmp_path):
    cal = calibration()
    ctl = Controller(cal, read_learned(write_learned(tmp_path / "l.toml", cal, table()), cal))
    assert np.array_equal(ctl.learned, table())
    ctl.step(130.0, 130.0, 2500.0)    # at a grid point: the correction there is added to the map
    assert ctl.terms["ff_learn"] == table()[1, 1] and ctl.terms["u_ff"] == 30.0 + table()[1, 1]
    ctl.learned[1, 1] = 0.0           # a view: writes reach the tick
    ctl.step(130.0, 130.0, 2500.0)
    assert ctl.terms["u_ff"] == 30.0


@pytest.mark.parametrize(("edit", "key", "words"), [
    (lambda d: d.pop("version"), "version", "missing"),
    (lambda d: d.update(extra=1), "extra", "unknown"),
    (lambda d: d.update(format="something else"), "format", "must be"),
    (lambda d: d.update(version=2), "version", "must be 1"),
    (lambda d: d.update(p_ref=[100.0, 130.0, 160.0, 190.0, 230.0]), "p_ref", "is not the calibration's"),
    (lambda d: d.update(N=[1500.0, 2500.0]), "N", "is not the calibration's"),
    (lambda d: d.update(N=[2500.0, 1500.0]), "N", "unsorted"),
    (lambda d: d["correction"].pop(), "correction", "one row per N entry (5), got 4"),
    (lambda d: d["correction"][2].append(0.0), "correction[2]", "has 6 columns"),
    (lambda d: d["correction"][3].__setitem__(1, 8.5), "correction[3][1]", "<= 8.0"),
    (lambda d: d["correction"][0].__setitem__(0, "x"), "correction[0][0]", "number"),
    (lambda d: d["correction"][0].__setitem__(0, float("nan")), "correction[0][0]", "finite"),
])
def test_a_bad_file_is_one_error_naming_file_and_key(tmp_path, edit, key, words):
    import tomllib

    from ecuboost.tomlfile import write_toml

    cal = calibration()
    path = write_learned(tmp_path / "learned.toml", cal, table())
    doc = tomllib.loads(path.read_text())
    edit(doc)
    write_toml(path, doc)
    with pytest.raises(CalibrationError) as info:
        read_learned(path, cal)
    assert str(info.value).startswith(f"{path}: {key}: ") and words in str(info.value), str(info.value)


def test_not_a_toml_file_and_a_missing_file_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("correction = [[\n")
    with pytest.raises(CalibrationError, match="bad.toml: not valid TOML"):
        read_learned(bad, calibration())
    with pytest.raises(CalibrationError, match="nope.toml: no such learned feedforward correction file"):
        read_learned(tmp_path / "nope.toml", calibration())


def test_a_table_beyond_the_bound_or_of_the_wrong_shape_is_refused(tmp_path):
    cal = calibration()
    with pytest.raises(CalibrationError, match=r"correction\[0\]\[2\] = 9.0 outside ±feedforward_adaptation"):
        Controller(cal, np.pad([[0.0, 0.0, 9.0]], ((0, 4), (0, 2))))
    with pytest.raises(CalibrationError, match=r"must be 5 x 5"):
        write_learned(tmp_path / "x.toml", cal, np.zeros((4, 5)))
    assert not (tmp_path / "x.toml").exists()


def test_folding_adds_the_correction_to_the_map_within_the_duty_limits():
    cal = calibration()
    correction = zero_table(cal)
    correction[1, 1], correction[0, 4], correction[4, 0] = 2.5, 7.0, -3.0   # 30 -> 32.5; 100 + 7 -> 100; 0 - 3 -> 0
    new = folded(cal, correction)
    assert new.ff_duty[1][1] == 32.5 and new.ff_duty[0][4] == 100.0 and new.ff_duty[4][0] == 0.0
    assert [row for i, row in enumerate(new.ff_duty) if i not in (0, 1, 4)] == \
        [row for i, row in enumerate(cal.ff_duty) if i not in (0, 1, 4)]
    assert new.adapt_enabled and "folded" in new.notes
    # the folded map with an empty table gives the duty the learned controller gave
    learned, plain = Controller(cal, correction), Controller(new)
    assert learned.step(130.0, 130.0, 2500.0) == plain.step(130.0, 130.0, 2500.0) == 32.5
