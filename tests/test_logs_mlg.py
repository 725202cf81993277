"""MegaLogViewer binary logs: the test writer's files (v1, v2, every field type, a bit field, a marker, a wrapped
time stamp) read back against the values written, the built-in rusEFI and Speeduino maps, and every bad input."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from ecuboost.cli import main
from ecuboost.errors import DataFormatError
from ecuboost.logs import read_log, read_raw
from mlgwriter import mlg_bytes

_BENCH = importlib.util.spec_from_file_location("bench_logs", Path(__file__).parent.parent / "bench" / "logs.py")
bench_logs = importlib.util.module_from_spec(_BENCH)
_BENCH.loader.exec_module(bench_logs)

ALL_TYPES = [  # kind, name, units, scale, transform
    (0, "duty", "%", 0.5, 0.0),
    (1, "trim", "", 1.0, 10.0),
    (2, "RPM", "rpm", 1.0, 0.0),
    (3, "coolant", "degC", 0.1, -5.0),
    (4, "counter32", "", 0.001, 0.0),
    (5, "signed32", "", 2.0, 1.0),
    (6, "signed64", "", 1.0, 0.0),
    (7, "MAP", "kPa", 1.0, 0.0),
    (10, "status bits", "bits", 0.0, 0.0),   # bit fields ignore scale and transform
    (11, "flags16", "", 123.0, 7.0),
    (12, "flags32", "", 3.0, 1.0),
]
RANGES = {0: (0, 255), 1: (-128, 127), 2: (0, 65535), 3: (-32768, 32767), 4: (0, 2**32 - 1), 5: (-2**31, 2**31 - 1),
          6: (-2**40, 2**40), 10: (0, 255), 11: (0, 65535), 12: (0, 2**32 - 1)}


def random_rows(fields, count, seed):
    """Raw values of ``count`` records, each within its field type's range (float32 for type 7)."""
    rng = np.random.default_rng(seed)
    columns = []
    for kind, *_ in fields:
        if kind == 7:
            columns.append(rng.normal(150.0, 20.0, count).astype(np.float32).tolist())
        else:
            low, high = RANGES[kind]
            columns.append(rng.integers(low, high, count, endpoint=True).tolist())
    return list(zip(*columns))


def physical(fields, rows):
    """The physical value of every field, worked out from the raw rows: (raw + transform) * scale in float32 terms."""
    out = {}
    for j, (kind, name, _, scale, transform) in enumerate(fields):
        raw = np.array([row[j] for row in rows], dtype=np.float64)
        if kind >= 10:
            out[name] = raw
        else:
            out[name] = (raw + float(np.float32(transform))) * float(np.float32(scale))
    return out


def jittered_stamps(count, start=64000, step=1000, seed=3):
    """uint16 block time stamps (10 µs) of ``count`` records about 100 Hz apart, starting near the wrap."""
    steps = step + np.random.default_rng(seed).integers(-30, 30, count - 1)
    absolute = start + np.concatenate([[0], np.cumsum(steps)])
    return (absolute % 65536).tolist(), (absolute - start) * 1e-5


@pytest.mark.parametrize("version", [1, 2])
def test_every_field_type_a_bit_field_a_marker_and_a_wrapped_stamp_read_back(tmp_path, version):
    rows = random_rows(ALL_TYPES, 40, seed=version)
    stamps, t_expected = jittered_stamps(40)
    path = tmp_path / f"v{version}.mlg"
    path.write_bytes(mlg_bytes(version, ALL_TYPES, rows, stamps, markers={5: "pull 1 starts"}))
    raw = read_raw(path)
    assert raw.format == f"MLVLG v{version} (.mlg)" and raw.markers == [(5, "pull 1 starts")]
    expected = physical(ALL_TYPES, rows)
    independent = bench_logs.struct_loop(path, list(expected))  # record by record with struct
    for name, values in expected.items():
        np.testing.assert_array_equal(raw.channels[name].values, values, err_msg=name)
        np.testing.assert_array_equal(independent[name], values, err_msg=name)
    assert raw.channels["MAP"].unit == "kPa" and raw.channels["coolant"].unit == "degC"
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nN = "RPM"\np_ic = "MAP"\n')  # no t: the blocks' own time stamps
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["t"], t_expected, atol=1e-12)
    assert stamps[2] < stamps[1]  # the 16-bit stamp did wrap
    np.testing.assert_array_equal(data["N"], expected["RPM"])


RUSEFI = [(4, "Time", "sec", 0.001, 0.0), (2, "RPM", "RPM", 1.0, 0.0), (2, "MAP", "kPa", 1.0 / 30, 0.0),
          (2, "Boost: Target", "kPa", 1.0 / 30, 0.0), (3, "Boost: Output", "%", 0.01, 0.0),
          (0, "Boost: Open loop", "%", 0.5, 0.0), (3, "Boost: Closed loop", "%", 0.01, 0.0),
          (3, "Wastegate position sensor", "%", 0.01, 0.0), (2, "Baro pressure", "kPa", 1.0 / 30, 0.0),
          (3, "IAT", "deg C", 0.01, 0.0), (3, "TPS", "%", 0.01, 0.0)]


def test_rusefi_v2_log_reads_with_its_builtin_map_and_time_field(tmp_path):
    n = 30
    time_ms = np.cumsum(np.r_[0, np.full(n - 1, 50)]) + 120000
    rows = [(int(time_ms[i]), 3000 + 10 * i, 4500 + 30 * i, 6000, 4000 + i, 60, -200 + i, 1500 + 100 * i, 3030,
             2550, 9000) for i in range(n)]
    path = tmp_path / "rusefi.mlg"
    path.write_bytes(mlg_bytes(2, RUSEFI, rows, [int(x * 100) % 65536 for x in time_ms]))
    data = read_log(path)
    np.testing.assert_allclose(data["t"], time_ms / 1000.0)
    np.testing.assert_allclose(data["p_ic"], [r[2] * float(np.float32(1.0 / 30)) for r in rows])
    np.testing.assert_allclose(data["p_ref"], 6000 * float(np.float32(1.0 / 30)))
    np.testing.assert_allclose(data["wg_dc"], [(4000 + i) * float(np.float32(0.01)) for i in range(n)])
    np.testing.assert_allclose(data["u_ff"], 30.0)
    np.testing.assert_allclose(data["wg_pos"], [(1500 + 100 * i) * float(np.float32(0.01)) for i in range(n)])
    np.testing.assert_allclose(data["T_amb"], 25.5 + 273.15, rtol=1e-6)
    assert data.origin["p_ic"] == "MAP [kPa]"


SPEEDUINO = [(2, "Time", "s", 0.001, 0.0), (2, "RPM", "rpm", 1.0, 0.0), (2, "MAP", "kPa", 1.0, 0.0),
             (0, "Baro Pressure", "kPa", 1.0, 0.0), (3, "Boost PSI", "psi", 0.1, 0.0), (0, "Boost Target", "kPa", 2.0, 0.0),
             (0, "Boost Duty", "%", 1.0, 0.0), (1, "IAT", "C", 1.0, 0.0), (0, "TPS", "%", 0.5, 0.0)]


def test_speeduino_v1_log_reads_with_its_builtin_map(tmp_path):
    rows = [(100 * i, 4000 + i, 180 + i, 101, 114, 95, 40 + i, 30, 200) for i in range(20)]
    path = tmp_path / "speeduino.mlg"
    path.write_bytes(mlg_bytes(1, SPEEDUINO, rows, [(10000 * i) % 65536 for i in range(20)]))
    data = read_log(path)
    np.testing.assert_allclose(data["t"], 100 * np.arange(20) * float(np.float32(0.001)))
    np.testing.assert_allclose(data["p_ic"], 180 + np.arange(20))
    np.testing.assert_allclose(data["p_amb"], 101.0)
    np.testing.assert_allclose(data["p_ref"], 190.0)
    np.testing.assert_allclose(data["T_amb"], 303.15)
    np.testing.assert_allclose(data["throttle"], 100.0)


def good_file():
    """A small valid v2 file and the byte offset of its first data block and the block size."""
    fields = [(2, "RPM", "rpm", 1.0, 0.0), (2, "MAP", "kPa", 0.1, 0.0)]
    data = mlg_bytes(2, fields, [(3000 + i, 1500 + i) for i in range(10)], [1000 * i for i in range(10)])
    first = int.from_bytes(data[16:20], "big")
    return bytearray(data), first, 4 + 4 + 1


@pytest.mark.parametrize("damage, fragment", [
    (lambda d, first, size: d.__setitem__(first + 3 * size + 5, d[first + 3 * size + 5] ^ 0x40),
     "byte offset {block3}: record checksum"),
    (lambda d, first, size: d.__setitem__(first + 2 * size, 7), "byte offset {block2}: block type 7"),
    (lambda d, first, size: d.__setitem__(7, 3), "byte offset 6: MLVLG version 3"),
    (lambda d, first, size: d.__setitem__(24, 9), "byte offset 24: field 1 has unknown type 9"),
    (lambda d, first, size: d.__setitem__(21, 5), "record length 5 bytes, but the 2 fields take 4"),
    (lambda d, first, size: d.__delitem__(slice(60, None)), "byte offset 24: 2 field descriptors of 89 bytes run past"),
    (lambda d, first, size: d.__delitem__(slice(20, None)), "byte offset 0: 20 bytes, shorter than the v2 header"),
])
def test_bad_mlg_exits_2_naming_the_byte_offset(tmp_path, capsys, damage, fragment):
    data, first, size = good_file()
    damage(data, first, size)
    path = tmp_path / "bad.mlg"
    path.write_bytes(bytes(data))
    assert main(["import", str(path), "-o", str(tmp_path / "out.csv")]) == 2
    err = capsys.readouterr().err
    assert fragment.format(block2=first + 2 * size, block3=first + 3 * size) in err, err
    assert len(err.strip().splitlines()) == 1


def test_an_incomplete_last_block_is_left_out_with_a_warning(tmp_path):
    data, first, size = good_file()
    path = tmp_path / "torn.mlg"
    path.write_bytes(bytes(data[:-4]))
    raw = read_raw(path)
    assert raw.channels["RPM"].values.size == 9
    assert f"byte offset {first + 9 * size}: 5 bytes of an incomplete last block ignored" in raw.notes[0]


def test_a_file_that_is_no_log_at_all_is_refused(tmp_path):
    path = tmp_path / "x.mlg"
    path.write_bytes(b"MLVLG\0\0")
    with pytest.raises(DataFormatError, match="byte offset 0"):
        read_raw(path)


def test_a_rusefi_log_without_a_time_field_uses_the_block_time(tmp_path):
    fields = [f for f in RUSEFI if f[1] != "Time"]
    rows = [(3000, 4500, 6000, 4000, 60, -200, 1500, 3030, 2550, 9000)] * 5
    path = tmp_path / "no_time.mlg"
    path.write_bytes(mlg_bytes(2, fields, rows, [65000, 536, 2072, 3608, 5144]))
    data = read_log(path)
    np.testing.assert_allclose(data["t"], np.array([0, 1072, 2608, 4144, 5680]) * 1e-5)
    assert data.origin["t"] == "row time stamps [s]"
