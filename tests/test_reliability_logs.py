"""Damaged logs never become data: each class of damage is refused with one line (exit 2) or masked,
counted and named in a warning, as docs/logs.md says which; the files are generated here."""

import os
import struct

import can
import numpy as np
import pytest

from ecuboost.errors import BudgetExceeded, ChannelMapError, DataFormatError
from ecuboost.logs import read_log, read_raw
from ecuboost.measured import read_measured
from faults import bus_log, one_line_error, run_main
from mlgwriter import mlg_bytes

MHD_HEAD = ("#Encoding: UTF-8\n#Ecu PRGID: 10051D0ABC\n#Logger: MHD\n"
            "Time,RPM (RPM),Boost (Bar),Boost target (Bar),Amb pressure (Bar),IAT (*C),WGDC After PID (%),"
            "WGDC Base Value (%),Throttle Position\n")


def _mhd_rows(n=20):
    """``n`` MHD rows: 10 Hz, RPM 6400 + 8 per row, 0.8 bar boost."""
    return [f"{0.1 * i:.3f},{6400 + 8 * i},0.80,1.00,1.013,25,45.0,38,99" for i in range(n)]


def _msl(rows):
    names = "Time\tRPM\tMAP\tBaro\tMAT\tTPS\tBoost Duty"
    units = "s\tRPM\tkPa\tkPa\t°F\t%\t%"
    return '"MS3 Format 0566.06P"\n' + names + "\n" + units + "\n" + "\n".join(rows)


def _msl_rows(n=20):
    return [f"{0.05 * i:.3f}\t{3000 + 10 * i}\t{150.0 + i:.1f}\t100.0\t86.0\t60.0\t{30.0 + i:.1f}" for i in range(n)]


# -- rows: short, long, cut ---------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["mhd", "delimited", "msl"])
def test_a_row_missing_a_cell_is_refused_naming_its_line(tmp_path, kind):
    if kind == "msl":
        rows = _msl_rows()
        rows[7] = "\t".join(rows[7].split("\t")[:2] + rows[7].split("\t")[3:])
        text, line = _msl(rows) + "\n", 11
    else:
        rows = _mhd_rows()
        rows[7] = ",".join(rows[7].split(",")[:2] + rows[7].split(",")[3:])
        head = MHD_HEAD if kind == "mhd" else MHD_HEAD.split("\n", 3)[3]
        text, line = head + "\n".join(rows) + "\n", 8 + (4 if kind == "mhd" else 1)
    path = tmp_path / f"shifted.{'msl' if kind == 'msl' else 'csv'}"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(DataFormatError, match=f"line {line}: 8 cells|line {line}: 6 cells"):
        read_log(path, channels=_map(tmp_path, kind))


def _map(tmp_path, kind):
    """A channel map of the test files (the built-in ones ask for more than these files hold)."""
    path = tmp_path / f"{kind}.toml"
    if kind == "msl":
        path.write_text('[columns]\nt = "Time"\nN = "RPM"\np_ic = "MAP"\nwg_dc = "Boost Duty"\n')
    else:
        path.write_text('[columns]\nt = "Time"\nN = "RPM"\np_ic = { channel = "Boost", gauge = true }\n'
                        'p_amb = "Amb pressure"\nwg_dc = "WGDC After PID"\n')
    return path


@pytest.mark.parametrize("kind", ["mhd", "delimited", "msl"])
@pytest.mark.parametrize("cut", [2, 5])
def test_a_log_cut_inside_its_last_row_loses_that_row_with_a_warning(tmp_path, kind, cut):
    if kind == "msl":
        rows = _msl_rows()
        text = _msl(rows)
        full = rows[-1]
    else:
        rows = _mhd_rows()
        text = (MHD_HEAD if kind == "mhd" else MHD_HEAD.split("\n", 3)[3]) + "\n".join(rows)
        full = rows[-1]
    text = text[:len(text) - len(full)] + full[:len(full) - cut] if kind != "msl" else \
        text[:len(text) - len(full)] + full[:full.index("\t") + 3]
    path = tmp_path / f"cut.{'msl' if kind == 'msl' else 'csv'}"
    path.write_text(text, encoding="utf-8")
    data = read_log(path, channels=_map(tmp_path, kind))
    assert len(data) == 19
    assert np.all(data["N"] >= 3000)
    assert any("the file ends inside this row" in w and "left out" in w for w in data.warnings)


def test_a_row_with_an_extra_cell_is_refused_naming_its_line(tmp_path):
    rows = _mhd_rows()
    rows[4] += ",7"
    path = tmp_path / "long.csv"
    path.write_text(MHD_HEAD.split("\n", 3)[3] + "\n".join(rows) + "\n")
    with pytest.raises(DataFormatError, match="line 6: 10 cells"):
        read_log(path, channels=_map(tmp_path, "mhd"))


def test_trailing_nul_bytes_of_a_preallocated_text_log_are_ignored_with_a_note(tmp_path):
    path = tmp_path / "padded.csv"
    path.write_bytes((MHD_HEAD + "\n".join(_mhd_rows()) + "\n").encode() + b"\0" * 4096)
    data = read_log(path, channels=_map(tmp_path, "mhd"))
    assert len(data) == 20
    assert any("4096 NUL bytes" in w for w in data.warnings)


# -- cells: non-finite, impossible, decimal marks ---------------------------------------------------

def test_infinite_cells_are_masked_counted_and_named(tmp_path):
    rows = _mhd_rows()
    rows[3] = rows[3].replace(",45.0,", ",inf,")
    rows[9] = rows[9].replace(",45.0,", ",-inf,")
    path = tmp_path / "inf.csv"
    path.write_text(MHD_HEAD + "\n".join(rows) + "\n")
    data = read_log(path, channels=_map(tmp_path, "mhd"))
    assert np.isnan(data["wg_dc"][[3, 9]]).all() and np.isfinite(np.delete(data["wg_dc"], [3, 9])).all()
    assert any("2 infinite samples masked: line 8, line 14" in w for w in data.warnings)


def test_physically_impossible_values_are_masked_counted_and_named(tmp_path):
    rows = _mhd_rows()
    rows[5] = rows[5].replace(",0.80,", ",-5.00,")  # gauge -5 bar at 1.013 bar ambient: below vacuum
    path = tmp_path / "impossible.csv"
    path.write_text(MHD_HEAD + "\n".join(rows) + "\n")
    data = read_log(path, channels=_map(tmp_path, "mhd"))
    assert np.isnan(data["p_ic"][5]) and np.isfinite(np.delete(data["p_ic"], 5)).all()
    assert any("column 'p_ic': 1 samples physically impossible" in w and "line 10" in w for w in data.warnings)


def _german(rows_rpm, throttle="12,5"):
    lines = ["Zeit;Drehzahl;Drosselklappe", "s;rpm;%"]
    lines += [f"{i},0;{rpm};{throttle}" for i, rpm in enumerate(rows_rpm)]
    return "\n".join(lines) + "\n"


def test_german_thousands_separators_read_as_thousands(tmp_path):
    path = tmp_path / "german.csv"
    path.write_text(_german(["980", "1.428", "2.015", "12.500"]), encoding="cp1252")
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "Zeit"\nN = "Drehzahl"\nthrottle = "Drosselklappe"\n')
    data = read_log(path, channels=cmap)
    np.testing.assert_array_equal(data["N"], [980.0, 1428.0, 2015.0, 12500.0])
    np.testing.assert_array_equal(data["throttle"], 12.5)


@pytest.mark.parametrize("text, fragment", [
    ("Zeit;Drehzahl\ns;rpm\n0;980\n1;1.428\n2;2.015\n", "'1.428' reads as 1.428 or as 1428"),
    ("Zeit;Drehzahl\ns;rpm\n0,5;980\n1.5;1000\n", "one file, one decimal mark"),
], ids=["only ambiguous cells", "both marks"])
def test_an_undecidable_decimal_mark_is_refused_naming_the_cell(tmp_path, text, fragment):
    path = tmp_path / "ambiguous.csv"
    path.write_text(text)
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "Zeit"\nN = "Drehzahl"\n')
    with pytest.raises(DataFormatError, match=fragment):
        read_log(path, channels=cmap)


@pytest.mark.parametrize("scale", ["nan", "inf", "0", "1e308"])
def test_a_map_scale_that_cannot_be_data_is_refused_at_the_map(tmp_path, scale):
    path = tmp_path / "m.toml"
    path.write_text(f'[columns]\nt = {{ channel = "Time", scale = {scale} }}\nN = "RPM"\n')
    log = tmp_path / "log.csv"
    log.write_text(MHD_HEAD + "\n".join(_mhd_rows()) + "\n")
    with pytest.raises(ChannelMapError, match="columns.t.scale"):
        read_log(log, channels=path)


def test_a_sample_the_map_turns_infinite_is_refused_naming_its_row(tmp_path):
    log = tmp_path / "big.csv"
    log.write_text("Time,RPM,X\n0,3000,1e300\n0.1,3000,2\n")
    path = tmp_path / "m.toml"
    path.write_text('[columns]\nt = "Time"\nN = "RPM"\nx = { channel = "X", scale = 1e12 }\n')
    with pytest.raises(DataFormatError, match="channel 'X'.*line 2: 1e.300 becomes inf"):
        read_log(log, channels=path)


# -- import never writes what the readers refuse ---------------------------------------------------

def test_import_merges_repeated_stamps_so_its_csv_reads_back(tmp_path, capsys):
    log = tmp_path / "repeat.csv"
    log.write_text("time,rpm,map\n0.0,3000,150\n0.1,3010,151\n0.1,3020,153\n0.2,3030,154\n")
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "time"\nN = "rpm"\np_ic = "map"\n')
    out = tmp_path / "out.csv"
    code, stdout, err = run_main(capsys, ["import", log, "--channels", cmap, "-o", out])
    assert code == 0, err
    back = read_measured(out)
    np.testing.assert_array_equal(back["t"], [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(back["N"], [3000.0, 3015.0, 3030.0])
    assert "merged" in stdout


@pytest.mark.parametrize("name", ["a,b", 'say "x"', " padded"])
def test_a_map_column_name_the_csv_cannot_carry_is_refused_at_the_map(tmp_path, name):
    log = tmp_path / "log.csv"
    log.write_text("t,N,X\n0,3000,1\n0.1,3000,2\n")
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "t"\nN = "N"\n' + f"'{name}' = \"X\"\n")
    with pytest.raises(ChannelMapError, match="a column name holds no comma"):
        read_log(log, channels=cmap)


@pytest.mark.parametrize("argv, words", [
    (["-o", "{log}"], ["is also an input"]),
    (["-o", "{fifo}"], ["not a regular file"]),
], ids=["output is the input", "output is a FIFO"])
def test_import_refuses_an_output_it_must_not_write(tmp_path, capsys, argv, words):
    log = tmp_path / "log.csv"
    log.write_text("t,N,p_ic\n0,3000,150\n0.1,3000,151\n")
    before = log.read_bytes()
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    code, _, err = run_main(capsys, ["import", log, *[a.format(log=log, fifo=fifo) for a in argv]])
    assert code == 2
    line = one_line_error("import", err)
    assert all(w in line for w in words), line
    assert log.read_bytes() == before


def test_a_fifo_as_input_is_refused_without_opening_it(tmp_path, capsys):
    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)
    code, _, err = run_main(capsys, ["import", fifo, "-o", tmp_path / "out.csv"])
    assert code == 2 and "is a FIFO (named pipe)" in one_line_error("import", err)
    assert not (tmp_path / "out.csv").exists()


# -- bus logs: every frame kept or said ----------------------------------------------------------

def test_bus_log_frames_with_repeated_or_earlier_stamps_are_counted_and_said(tmp_path):
    good = bus_log(tmp_path / "good.blf", n=50)
    frames = list(can.BLFReader(str(good)))
    frames[20].timestamp = frames[18].timestamp  # EngineSensors at the stamp of the one before
    frames[40].timestamp = frames[38].timestamp - 0.005  # 5 ms before the one before
    path = tmp_path / "reordered.blf"
    with can.Logger(str(path)) as log:
        for frame in frames:
            log(frame)
    data = read_log(path)
    assert len(data) == 48
    assert np.all(np.diff(data["t"]) > 0)
    note = next(w for w in data.warnings if "repeat the time stamp" in w)
    assert "1 frames of EngineSensors repeat" in note and "1 are stamped before it" in note
    assert data.info["frames"]["rows_merged"] == 1 and data.info["frames"]["rows_out_of_order"] == 1


# -- detection by content -------------------------------------------------------------------------

@pytest.mark.parametrize("written, named", [("blf", "log"), ("asc", "txt")])
def test_a_bus_log_is_read_by_its_content_whatever_its_extension(tmp_path, written, named):
    path = bus_log(tmp_path / f"bus.{written}", n=30)
    renamed = path.rename(tmp_path / f"bus.{named}")
    data = read_log(renamed)
    assert len(data) == 30
    assert any(f"the extension says .{named}" in w for w in data.warnings)


def test_an_msl_log_is_read_without_an_extension_note(tmp_path):
    path = tmp_path / "ms3.msl"
    path.write_text(_msl(_msl_rows()) + "\n", encoding="cp1252")
    data = read_log(path)
    assert len(data) == 20 and not any("extension" in w for w in data.warnings)


# -- built-in maps on the channel lists of real files ----------------------------------------------

RUSEFI_FIELDS = [  # a rusEFI log's fields as its firmware names them (MLVLG v2), units as written
    (4, "Time", "sec", 0.001, 0.0), (2, "RPM", "RPM", 1.0, 0.0), (3, "CLT", "deg C", 0.01, 0.0),
    (3, "IAT", "deg C", 0.01, 0.0), (3, "TPS", "%", 0.01, 0.0), (2, "MAP", "kPa", 1.0 / 30, 0.0),
    (2, "Baro pressure", "kPa", 1.0 / 30, 0.0), (2, "VBatt", "V", 0.001, 0.0), (2, "Lambda", "", 0.0001, 0.0),
    (3, "Ign: Timing", "deg", 0.02, 0.0), (3, "Boost: Output", "%", 0.01, 0.0),
    (0, "Boost: Open loop", "v", 0.5, 0.0), (3, "Boost: Closed loop", "%", 0.01, 0.0),
    (2, "Boost: Target", "kPa", 1.0 / 30, 0.0), (3, "Wastegate position sensor", "%", 0.01, 0.0),
    (2, "Vehicle speed", "kph", 1.0, 0.0), (3, "Fuel: Injection duty", "%", 0.01, 0.0),
]


def test_the_rusefi_map_reads_a_rusefi_field_list_carrying_an_unknown_unit_through(tmp_path, capsys):
    n = 25
    rows = [(120000 + 50 * i, 4000 + 20 * i, 9000, 2500, 9000, 5400 + 30 * i, 3030, 13800, 10000, 600, 5000 + i,
             60, 100, 6000, 2000, 80, 4000) for i in range(n)]
    path = tmp_path / "rusefi.mlg"
    path.write_bytes(mlg_bytes(2, RUSEFI_FIELDS, rows, [(5000 * i) % 65536 for i in range(n)]))
    data = read_log(path)
    assert data.origin["u_ff"] == "Boost: Open loop [v]"
    np.testing.assert_allclose(data["u_ff"], 30.0)
    np.testing.assert_allclose(data["N"], 4000 + 20 * np.arange(n))
    code, out, err = run_main(capsys, ["channels", path])
    assert code == 0 and "built-in map rusefi" in out, err
    code, _, err = run_main(capsys, ["import", path, "-o", tmp_path / "out.csv"])
    assert code == 0, err


def test_the_megasquirt_map_reads_an_ms3_field_list(tmp_path):
    names = ["Time", "SecL", "RPM", "MAP", "Baro", "MAT", "CLT", "TPS", "Batt V", "AFR1", "SPK: Spark Advance",
             "Boost Duty", "Boost target", "PW", "Gego"]
    units = ["s", "s", "RPM", "kPa", "kPa", "°F", "°F", "%", "v", "AFR", "deg", "%", "kPa", "ms", "%"]
    rows = ["\t".join([f"{0.05 * i:.3f}", str(i // 20), str(3000 + 10 * i), f"{150 + i:.1f}", "100.0", "86.0",
                       "180.0", "60.0", "13.8", "12.1", "22.0", f"{30 + i:.1f}", "180.0", "4.512", "100"])
            for i in range(20)]
    path = tmp_path / "ms3.msl"
    path.write_text('"MS3 Format 0566.06P"\n"Capture Date: Mon Apr 01"\n' + "\t".join(names) + "\n"
                    + "\t".join(units) + "\n" + "\n".join(rows) + "\n", encoding="cp1252")
    data = read_log(path)
    np.testing.assert_allclose(data["p_ref"], 180.0)
    np.testing.assert_allclose(data["wg_dc"], 30 + np.arange(20.0))
    np.testing.assert_allclose(data["T_amb"], 303.15)


# -- binary readers ---------------------------------------------------------------------------------

def _mat5(path, compress=True, n=200):
    from scipy.io import savemat

    t = np.arange(n) * 0.01
    savemat(str(path), {"t": t, "N": 3000 + t, "p_ic": 150 + t}, do_compression=compress)
    return path


@pytest.mark.parametrize("compress", [True, False])
def test_any_damage_to_a_mat_v5_file_is_one_line_naming_the_file(tmp_path, compress):
    good = _mat5(tmp_path / "good.mat", compress).read_bytes()
    rng = np.random.default_rng(24)
    for k in range(40):
        damaged = bytearray(good)
        if k % 2:
            damaged = damaged[:int(rng.integers(130, len(good)))]
        else:
            at = int(rng.integers(128, len(good)))
            damaged[at] ^= 1 << int(rng.integers(0, 8))
        path = tmp_path / f"bad{k}.mat"
        path.write_bytes(bytes(damaged))
        try:
            data = read_log(path)
        except DataFormatError as exc:
            assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        else:
            assert np.all(np.diff(data["t"]) > 0)  # a flip inside a value: still data of the file's shape


def test_a_v5_file_whose_variables_decompress_beyond_the_budget_is_refused_before_decoding(tmp_path):
    import zlib

    header = b"MATLAB 5.0 MAT-file, written by the test".ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    inner = struct.pack("<II", 14, 3 * 2**30)  # a 3 GiB matrix, says its tag; two of them
    compressed = zlib.compress(inner + b"\0" * 64)
    path = tmp_path / "bomb.mat"
    path.write_bytes(header + 2 * (struct.pack("<II", 15, len(compressed)) + compressed))
    with pytest.raises(BudgetExceeded, match="bomb.mat: decoding its variables would need 6 GiB"):
        read_raw(path)


def test_an_unmapped_huge_v73_dataset_is_never_decoded(tmp_path, capsys):
    import h5py

    path = tmp_path / "huge.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        handle["t"] = np.arange(100.0).reshape(1, -1) * 0.01
        handle["N"] = np.full((1, 100), 3000.0)
        handle["p_ic"] = np.full((1, 100), 150.0)
        handle.create_dataset("huge", shape=(1, 10**9), dtype="f8", chunks=(1, 10**6), compression="gzip")
    with open(path, "r+b") as handle:
        handle.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" "))
    code, out, err = run_main(capsys, ["channels", path])
    assert code == 0, err
    assert "1000000000" in out
    code, _, err = run_main(capsys, ["import", path, "-o", tmp_path / "o.csv"])
    assert code == 0, err
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "t"\nN = "huge"\n')
    code, _, err = run_main(capsys, ["import", path, "--channels", cmap, "-o", tmp_path / "o2.csv"])
    assert code == 2 and "would need 7.45 GiB" in one_line_error("import", err)


def test_a_v73_file_with_a_dangling_link_lists_the_rest(tmp_path):
    import h5py

    path = tmp_path / "dangling.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        handle["t"] = np.arange(50.0) * 0.01
        handle["N"] = np.full(50, 3000.0)
        handle["p_ic"] = np.full(50, 150.0)
        handle["gone"] = h5py.SoftLink("/nowhere")
    with open(path, "r+b") as handle:
        handle.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" "))
    data = read_log(path)
    assert len(data) == 50 and any("gone (unreadable)" in w for w in data.warnings)


# -- a seeded campaign: damaged text rows are refused or masked, never shifted into other values ------

def _campaign_rows(n=60):
    """Rows whose every value tells its row: t = 0.1 i s, N = 3000 + i rpm, boost 0.5 + 0.001 i bar, WGDC 40 + 0.01 i %."""
    return [[f"{0.1 * i:.3f}", f"{3000 + i}", f"{0.5 + 0.001 * i:.4f}", f"{40 + 0.01 * i:.3f}"] for i in range(n)]


def _damage(rows, rng) -> bytes:
    """Return the log text of ``rows`` with one to three seeded damages, as bytes."""
    rows = [list(r) for r in rows]
    tail = b""
    for _ in range(int(rng.integers(1, 4))):
        i, j = int(rng.integers(0, len(rows))), int(rng.integers(0, 4))
        kind = int(rng.integers(0, 6))  # (a cell cut inside the file is another number: no reader can tell)
        if kind == 0:
            del rows[i][j]  # a cell lost
        elif kind == 1:
            rows[i].insert(j, "")  # a cell too many
        elif kind == 2:
            rows[i][j] = str(rng.choice(["inf", "-inf", "1e999"]))
        elif kind == 3:
            rows.insert(i, list(rows[i]))  # a row logged twice
        elif kind == 4:
            rows[i][1] = "-" + rows[i][1].lstrip("-")  # an impossible speed
        else:
            tail = b"\0" * int(rng.integers(1, 2000))
    text = "Time,RPM (RPM),Boost (Bar),WGDC (%)\n" + "\n".join(",".join(r) for r in rows) + "\n"
    data = text.encode()
    if rng.random() < 0.4:
        data = data[:int(rng.integers(len(data) // 2, len(data)))]  # cut by the end of the file
    return data + tail


CAMPAIGN_MAP = ('[columns]\nt = "Time"\nN = "RPM"\np_ic = { channel = "Boost", gauge = true }\nwg_dc = "WGDC"\n'
                '[constants]\np_amb = 100.0\n')


def _check_campaign(tmp_path, seed, files):
    rng = np.random.default_rng(seed)
    cmap = tmp_path / "m.toml"
    cmap.write_text(CAMPAIGN_MAP)
    outcomes = {"refused": 0, "read": 0}
    for k in range(files):
        path = tmp_path / f"damaged{k}.csv"
        path.write_bytes(_damage(_campaign_rows(), rng))
        try:
            data = read_log(path, channels=cmap)
        except (DataFormatError, ChannelMapError) as exc:
            assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc)
            outcomes["refused"] += 1
            continue
        outcomes["read"] += 1
        i = np.round(data["t"] / 0.1)
        assert np.all(np.diff(data["t"]) > 0) and np.allclose(data["t"], 0.1 * i, atol=1e-9)
        for column, expected in (("N", 3000 + i), ("p_ic", 150.0 + 0.1 * i), ("wg_dc", 40 + 0.01 * i)):
            got = data[column]
            shown = np.isfinite(got)
            assert np.allclose(got[shown], expected[shown], atol=1e-6), (path, column)  # never another row's value
    assert outcomes["refused"] and outcomes["read"]


def test_a_seeded_campaign_of_damaged_text_rows_never_yields_a_shifted_value(tmp_path):
    _check_campaign(tmp_path, seed=24, files=60)


@pytest.mark.slow
def test_a_long_campaign_of_damaged_text_rows_never_yields_a_shifted_value(tmp_path):
    _check_campaign(tmp_path, seed=2024, files=3000)


def test_any_damage_to_a_mat_v73_file_is_one_line_naming_the_file(tmp_path):
    import h5py

    path = tmp_path / "good.mat"
    with h5py.File(path, "w", userblock_size=512) as handle:
        run = handle.create_group("run1")
        run["t"] = (np.arange(300) * 0.01).reshape(1, -1)
        run["N"] = np.full((1, 300), 3000.0)
        run.create_dataset("p_ic", data=np.full((1, 300), 150.0), compression="gzip", chunks=(1, 50))
    with open(path, "r+b") as handle:
        handle.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64".ljust(116, b" "))
    good = path.read_bytes()
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nt = "t"\nN = "N"\np_ic = "p_ic"\n')  # the lone struct's fields by their names
    assert len(read_log(path, channels=cmap)) == 300
    rng = np.random.default_rng(73)
    outcomes = []
    for k in range(30):
        damaged = bytearray(good)
        if k % 2:
            damaged = damaged[:int(rng.integers(520, len(good)))]
        else:
            for _ in range(3):
                damaged[int(rng.integers(512, len(good)))] ^= 1 << int(rng.integers(0, 8))
        bad = tmp_path / f"bad{k}.mat"
        bad.write_bytes(bytes(damaged))
        try:
            data = read_log(bad, channels=cmap)
        except (DataFormatError, ChannelMapError) as exc:
            assert str(bad) in str(exc) and "\n" not in str(exc)
            outcomes.append(type(exc).__name__)
        else:
            assert len(data) == 300 and np.all(np.diff(data["t"]) > 0)
            outcomes.append("read")
    assert "DataFormatError" in outcomes, outcomes
