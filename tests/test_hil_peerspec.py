"""The peer specs the bench hands to its peer processes, and the entry point's answer to bad input."""

import json

import pytest

from ecuboost.errors import BusError
from ecuboost.hil.peerprocess import main
from ecuboost.hil.peerspec import BusEnd, EcuSpec, PlantSpec, from_json, to_json
from ecuboost.plant import Conditions


def test_specs_read_back_equal_to_what_was_written():
    bus = BusEnd("socketcan", "vcan0", "p.asc", "p.json", 12.5, "their.dbc", "map.toml")
    plant = PlantSpec(bus, Conditions(95.0, 280.0, 0.0005, 2.0), 3500.0, 80.0, 41.25, "m.toml", None, 1.5)
    ecu = EcuSpec(bus, "cal.toml", (0x700, 0x701), "out.toml", "learned.toml")
    assert from_json("plant", to_json(plant)) == plant
    assert from_json("ecu", to_json(ecu)) == ecu
    assert from_json("ecu", json.dumps({"bus": {"interface": "virtual", "channel": "c"}})) == \
        EcuSpec(BusEnd("virtual", "c"))


@pytest.mark.parametrize("name, text, words", [
    ("plant", "{not json", "plant spec: not JSON: Expecting property name enclosed in double quotes: line 1 column 2 "
                           "(char 1)"),
    ("plant", "[1, 2]", "plant spec: expected a JSON object"),
    ("ecu", "{}", "ecu spec: missing key 'bus'"),
    ("ecu", '{"bus": {"interface": "virtual", "channel": "c"}, "cal": "x"}',
     "ecu spec: unknown key 'cal'; expected bus, cal_path, xcp_ids, xcp_cal_out, learned_path"),
    ("plant", '{"bus": {"interface": "virtual", "channel": 7}}', "plant spec.bus.channel: expected str, got 7"),
    ("plant", '{"bus": {"interface": "virtual", "channel": "c"}, "N_rpm": "fast"}',
     "plant spec.N_rpm: expected a finite number, got 'fast'"),
    ("plant", '{"bus": {"interface": "virtual", "channel": "c"}, "conditions": {"dt_s": true}}',
     "plant spec.conditions.dt_s: expected a finite number, got True"),
    ("ecu", '{"bus": {"interface": "virtual", "channel": "c"}, "xcp_ids": [1792]}',
     "ecu spec.xcp_ids: expected a list of 2, got [1792]"),
    ("ecu", '{"bus": {"interface": "virtual", "channel": "c"}, "xcp_ids": [1792, 1.5]}',
     "ecu spec.xcp_ids: expected int, got 1.5"),
    ("driver", "{}", "peer 'driver': expected one of plant, ecu"),
])
def test_a_bad_spec_is_refused_naming_the_key(name, text, words):
    with pytest.raises(BusError) as err:
        from_json(name, text)
    assert str(err.value) == words


def test_bad_input_to_the_entry_point_is_one_line_and_exit_code_2(capsys):
    assert main(["plant", '{"bus": {"interface": "virtual", "channel": "c"}, "N_rpm": null}']) == 2
    err = capsys.readouterr().err
    assert err == "ecuboost plant: error: plant spec.N_rpm: expected a finite number, got None\n"
    assert main(["plant"]) == 2
    assert capsys.readouterr().err.startswith("usage: python -m ecuboost.hil.peerprocess plant|ecu SPEC_JSON")


def test_a_bad_model_file_is_one_line_and_writes_no_stats(tmp_path, capsys):
    model = tmp_path / "model.toml"
    model.write_text("[actuator]\nno_such_key = 1.0\n")
    stats = tmp_path / "stats.json"
    spec = PlantSpec(BusEnd("virtual", "peerspec-model", stats_path=str(stats), duration_s=0.1),
                     model_path=str(model))
    assert main(["plant", to_json(spec)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "model.toml" in err and "no_such_key" in err
    assert not stats.exists()


def test_a_peer_run_to_its_duration_writes_its_stats_and_exits_0(tmp_path):
    stats = tmp_path / "stats.json"
    spec = PlantSpec(BusEnd("virtual", "peerspec-run", stats_path=str(stats), duration_s=0.3),
                     Conditions(warmup_s=0.1), N_rpm=3000.0, duty_pct=30.0)
    assert main(["plant", to_json(spec)]) == 0
    counters = json.loads(stats.read_text())
    assert counters["partial"] is False and 250 < counters["plant_steps"] <= 300
