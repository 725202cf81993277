"""A real ECU's bus on the bench: a DBC with only duty, MAP, RPM, TPS, baro and target runs to the end,
and CAN configurations the bench cannot run are refused with one line before anything starts."""

import json

import pytest

from faults import SCENARIOS, one_line_error, run_main

MESSAGES = {
    "Request": 'BO_ 928 Request: 2 TESTER\n SG_ BoostTarget : 0|16@1+ (0.01,0) [0|400] "kPa" ECU',
    "EcuCmd": 'BO_ 704 EcuCmd: 2 ECU\n SG_ WgDuty : 0|16@1+ (0.01,0) [0|100] "%" SIM',
    "EngineData": ('BO_ 640 EngineData: 8 SIM\n SG_ MAP : 0|16@1+ (0.01,0) [0|400] "kPa" ECU\n'
                   ' SG_ RPM : 16|16@1+ (0.25,0) [0|10000] "rpm" ECU\n SG_ TPS : 32|8@1+ (0.5,0) [0|100] "%" ECU\n'
                   ' SG_ Baro : 40|16@1+ (0.01,0) [0|200] "kPa" ECU'),
}
SIGNALS = """[signals]
wg_dc = "EcuCmd.WgDuty"
p_ic = "EngineData.MAP"
N = "EngineData.RPM"
throttle = "EngineData.TPS"
p_amb = "EngineData.Baro"
p_ref = "Request.BoostTarget"

[cycle_ms]
EngineData = 10
EcuCmd = 10
Request = 20
"""


def _bus(tmp_path, replace=()):
    """Write the real ECU's DBC (``replace``: (old, new) text edits) and its signal map; return both paths."""
    text = 'VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: ECU SIM TESTER\n\n' + "\n\n".join(MESSAGES.values()) + "\n"
    for old, new in replace:
        assert old in text
        text = text.replace(old, new)
    dbc, signals = tmp_path / "ecu.dbc", tmp_path / "ecu_signals.toml"
    dbc.write_text(text)
    signals.write_text(SIGNALS)
    return dbc, signals


def test_a_real_ecus_dbc_runs_the_bench_to_the_end_with_metrics_and_plot(tmp_path, capsys):
    dbc, signals = _bus(tmp_path)
    run = tmp_path / "run"
    code, out, err = run_main(capsys, ["bench", "--scenario", SCENARIOS / "bench_short.toml", "--dbc", dbc,
                                       "--signals", signals, "-o", run])
    assert code == 0, err
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["failsafe_ticks"] == 0 and not metrics["partial"]
    assert metrics["rise_time_s"] is not None and abs(metrics["steady_state_error_kPa"]) < 5.0
    assert (run / "run.png").stat().st_size > 10_000
    header = (run / "run.csv").read_text().splitlines()[0].split(",")
    assert {"t", "p_ic", "wg_dc", "N", "p_ref"} <= set(header) and "u_ff" not in header and "ecu_mode" not in header


@pytest.mark.parametrize("replace, argv, words", [
    ([], ["--xcp", "--xcp-master-id", "0x280"], ["XCP ID 0x280", "EngineData"]),
    ([], ["--xcp", "--xcp-slave-id", "0x2C0"], ["XCP ID 0x2C0", "EcuCmd"]),
    ([], ["--xcp", "--xcp-master-id", "0x701"], ["both 0x701"]),
    ([("MAP : 0|16@1+ (0.01,0) [0|400]", "MAP : 0|8@1+ (0.05,0) [0|400]")], [],
     ["EngineData signal MAP", "8 bits", "0 ... 12.75", "[0, 400]"]),
    ([("MAP : 0|16@1+ (0.01,0) [0|400]", "MAP : 0|8@1+ (0.05,0) [0|12.75]")], [],
     ["p_ref = 150", "EngineData.MAP", "[0, 12.75]"]),
    ([("TPS : 32|8@1+ (0.5,0)", "TPS : 32|8@1+ (0,0)")], [], ["EngineData", "signal TPS", "scale 0"]),
    ([("Baro : 40|16@1+ (0.01,0) [0|200] \"kPa\" ECU", "Baro : 40|16@1+ (0.01,0) [0|200] \"kPa\" ECU\n"
       ' SG_ Spare : 56|8@1+ (0,0) [0|0] "" ECU')], [], ["signal Spare", "scale 0"]),
    ([("BO_ 640 EngineData: 8 SIM", "BO_ 2147484288 EngineData: 8 SIM")], [], ["EngineData", "extended (29-bit)"]),
    ([("BO_ 640 EngineData: 8 SIM", "BO_ 640 EngineData: 16 SIM")], [], ["EngineData", "16 bytes", "classic CAN"]),
], ids=["xcp master is a dbc id", "xcp slave is a dbc id", "xcp ids equal", "signal narrower than its range",
        "signal range below the scenario", "scale 0 mapped", "scale 0 unmapped", "extended id", "16-byte message"])
def test_a_bus_configuration_the_bench_cannot_run_is_refused_before_it_starts(replace, argv, words, tmp_path, capsys):
    dbc, signals = _bus(tmp_path, replace)
    run = tmp_path / "run"
    code, _, err = run_main(capsys, ["bench", "--scenario", SCENARIOS / "bench_short.toml", "--dbc", dbc,
                                     "--signals", signals, "-o", run, *argv])
    assert code == 2, err
    line = one_line_error("bench", err)
    assert all(w in line for w in words), line
    assert not run.exists()


def test_the_ecu_peer_refuses_an_xcp_id_of_its_dbc_before_opening_the_bus(tmp_path, capsys):
    dbc, signals = _bus(tmp_path)
    code, _, err = run_main(capsys, ["ecu", "--interface", "virtual", "--dbc", dbc, "--signals", signals,
                                     "--xcp", "--xcp-master-id", "0x3A0", "--duration", "0.1"])
    assert code == 2
    assert "XCP ID 0x3A0 is message Request" in one_line_error("ecu", err)


@pytest.mark.parametrize("which", ["dbc", "signals", "scenario"])
def test_a_fifo_for_a_bus_input_is_refused_without_opening_it(tmp_path, capsys, which):
    import os

    dbc, signals = _bus(tmp_path)
    paths = {"dbc": dbc, "signals": signals, "scenario": tmp_path / "scenario.toml"}
    paths["scenario"].write_text((SCENARIOS / "bench_short.toml").read_text())
    paths[which].unlink()
    os.mkfifo(paths[which])
    code, _, err = run_main(capsys, ["bench", "--scenario", paths["scenario"], "--dbc", paths["dbc"],
                                     "--signals", paths["signals"], "-o", tmp_path / "run"])
    assert code == 2
    assert f"{paths[which]}: is a FIFO" in one_line_error("bench", err)
