"""hil/check_bench.py, the CI stage's judge of a vcan0 bench run (runs on the host, no vcan0 needed)."""

import importlib.util
import json
from pathlib import Path

import can
import pytest

from ecuboost.hil.metrics import METRIC_KEYS

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("check_bench", ROOT / "hil" / "check_bench.py")
check_bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_bench)


def _metrics(**overrides) -> dict:
    """A complete metrics.json body, all keys 1.0 unless overridden."""
    return {**dict.fromkeys(METRIC_KEYS, 1.0), **overrides}


def _write_log(path, frames) -> None:
    """Write (id, data) frames into a python-can log at path (format from the suffix)."""
    with can.Logger(str(path)) as logger:
        for k, (frame_id, data) in enumerate(frames):
            logger.on_message_received(can.Message(timestamp=1000.0 + 0.001 * k, arbitration_id=frame_id,
                                                   data=data, is_extended_id=False, channel="vcan0"))


@pytest.mark.parametrize("value, limit, broken", [
    (15.0, {"max": 15.0}, False), (15.01, {"max": 15.0}, True),
    (-5.5, {"max_abs": 5.0}, True), (4.9, {"max_abs": 5.0}, False),
    (0.2, {"min": 0.5}, True), (None, {"max": 1.0}, True),
])
def test_limit_holds_or_names_the_breach(value, limit, broken):
    why = check_bench.check_limit("m", value, limit)
    assert (why is not None) == broken
    if broken:
        assert "m" in why


def test_missing_key_and_lost_frames_fail():
    body = _metrics(frames_sent=10, frames_logged=9)
    del body["latency_p99_ms"]
    failures = dict(check_bench.check_metrics("run", body, {"overshoot_kPa": {"max": 2.0}}))
    assert failures["run metrics.json has latency_p99_ms"] == "missing"
    assert failures["run every frame sent is in the log"] == "1 frames missing"
    assert failures["run overshoot_kPa max=2"] is None
    assert sum(f is not None for f in failures.values()) == 2


def test_step_limits_apply_to_every_step():
    body = _metrics(steps=[{"t_s": 1.0, "oscillating": False}, {"t_s": 2.5, "oscillating": True}])
    results = check_bench.check_metrics("baseline", body, {"steps": {"oscillating": {"equals": False}}})
    steps = [(check, why) for check, why in results if "step at" in check]
    assert steps == [("baseline step at 1 s oscillating equals=False", None),
                     ("baseline step at 2.5 s oscillating equals=False",
                      "step at 2.5 s oscillating = True, not False")]


def test_recordings_agree_when_only_different_ids_interleave_otherwise(tmp_path):
    frames = [(0x100, b"\x01"), (0x110, b"\x02"), (0x100, b"\x03"), (0x110, b"\x04")]
    _write_log(tmp_path / "bus.asc", frames)
    _write_log(tmp_path / "swapped.log", [frames[1], frames[0], frames[3], frames[2]])
    _write_log(tmp_path / "reordered.log", [frames[2], frames[1], frames[0], frames[3]])
    _write_log(tmp_path / "short.log", frames[:3])
    assert check_bench.check_recording(tmp_path / "bus.asc", tmp_path / "swapped.log")[1] is None
    assert check_bench.check_recording(tmp_path / "bus.asc", tmp_path / "reordered.log")[1] == "frame IDs 0x100 differ"
    assert check_bench.check_recording(tmp_path / "bus.asc", tmp_path / "short.log")[1] == "frame IDs 0x110 differ"


def test_cantools_decode_counts_unknown_frames(tmp_path):
    log = tmp_path / "candump.log"
    log.write_text("(1.000000) vcan0 080#170C983A\n(1.001000) vcan0 7FF#01\n")
    check, failure = check_bench.check_cantools_decode(log)
    assert "1 of 2 frames decoded" in check and failure == "not every frame decoded"


def test_main_exit_code_follows_the_bounds(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.json").write_text(json.dumps(_metrics(frames_rejected=0)))
    bounds = tmp_path / "bounds.toml"
    bounds.write_text("[run.frames_rejected]\nmax = 0\n")
    assert check_bench.main([str(run), "--bounds", str(bounds)]) == 0
    (run / "metrics.json").write_text(json.dumps(_metrics(frames_rejected=3)))
    assert check_bench.main([str(run), "--bounds", str(bounds)]) == 1
    assert "FAIL run frames_rejected max=0: frames_rejected = 3 > 0" in capsys.readouterr().out
