"""MDF 3/4 files written by asammdf (two rasters, units) and MATLAB files written by scipy.io and h5py."""

import h5py
import numpy as np
import pytest
from asammdf import MDF, Signal
from scipy.io import savemat

from ecuboost.errors import ChannelMapError, DataFormatError
from ecuboost.logs import read_log, read_raw


def write_mdf(path, version="4.10"):
    """An MDF file with a 100 Hz raster (speed, boost) and a 10 Hz raster starting later (temperature, duty)."""
    fast = np.arange(0.0, 4.0, 0.01)
    slow = np.arange(0.55, 3.5, 0.1)
    mdf = MDF(version=version)
    mdf.append([Signal(2000 + 500 * fast, fast, name="nmot", unit="1/min"),
                Signal(1013.0 + 300 * np.sin(fast), fast, name="pvdk", unit="hPa")], comment="100 Hz")
    mdf.append([Signal(20 + slow, slow, name="tans", unit="°C"),
                Signal(30 + 10 * slow, slow, name="ldtvm", unit="%"),
                Signal(slow, slow, name="nmot", unit="1/min")], comment="10 Hz")
    mdf.save(path, overwrite=True)
    return fast, slow


MDF_MAP = ('[columns]\nN = "nmot"\np_ic = "pvdk"\nT_amb = "tans"\nwg_dc = "ldtvm"\n'
           '[constants]\np_amb = 101.3\n')


@pytest.mark.parametrize("version, suffix", [("4.10", ".mf4"), ("3.30", ".mdf")])
def test_mdf_two_rasters_units_from_the_file_interpolated_onto_the_first_columns_raster(tmp_path, version, suffix):
    path = tmp_path / f"inca{suffix}"
    fast, slow = write_mdf(path, version)
    cmap = tmp_path / "m.toml"
    cmap.write_text(MDF_MAP)
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["t"], fast)
    np.testing.assert_allclose(data["N"], 2000 + 500 * fast)
    np.testing.assert_allclose(data["p_ic"], (1013.0 + 300 * np.sin(fast)) / 10, rtol=1e-12)
    inside = (fast >= slow[0]) & (fast <= slow[-1])
    np.testing.assert_allclose(data["T_amb"][inside], np.interp(fast[inside], slow, 20 + slow) + 273.15)
    assert np.isnan(data["T_amb"][~inside]).all() and np.isnan(data["wg_dc"][~inside]).all()
    assert any("T_amb, wg_dc on other rasters than t" in w and "empty outside" in w for w in data.warnings)
    assert data.origin["p_ic"] == "pvdk [hPa]" and data.origin["T_amb"] == "tans [degC]"
    raw = read_raw(path)
    assert "nmot (group 1)" in raw.channels and raw.channels["nmot"].raster == "group 0"


def test_mdf_time_base_may_be_the_slow_raster(tmp_path):
    path = tmp_path / "slow_first.mf4"
    fast, slow = write_mdf(path)
    cmap = tmp_path / "m.toml"
    cmap.write_text('[columns]\nwg_dc = "ldtvm"\nN = "nmot"\n')
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["t"], slow)
    np.testing.assert_allclose(data["N"], 2000 + 500 * slow)


def test_a_damaged_mdf_is_one_error(tmp_path):
    path = tmp_path / "bad.mf4"
    write_mdf(path)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DataFormatError, match="bad.mf4"):
        read_log(path, channels=None)


MAT_MAP = '[columns]\nt = "t"\nN = "N"\nwg_pos = "wg_pos"\np_ic = { channel = "p_boost", unit = "bar" }\n'


def run_struct(seed):
    """One lab run as a struct of vectors (the engine speed as integers)."""
    t = np.arange(0, 2, 0.05)
    rng = np.random.default_rng(seed)
    return {"t": t, "N": (3000 + rng.integers(-5, 5, t.size)).astype(np.int32), "wg_pos": 50 + 10 * np.sin(t),
            "p_boost": 1.5 + 0.1 * t, "note": "rig 2", "gain": 3.0}


@pytest.mark.parametrize("name", ["run1", "run2"])
def test_mat_v5_single_struct_fields_need_no_struct_name_so_one_map_serves_both(tmp_path, name):
    run = run_struct(len(name))
    path = tmp_path / f"{name}.mat"
    savemat(path, {name: run})
    cmap = tmp_path / "m.toml"
    cmap.write_text(MAT_MAP)
    data = read_log(path, channels=cmap)
    np.testing.assert_allclose(data["N"], run["N"].astype(float))
    np.testing.assert_allclose(data["p_ic"], 100 * run["p_boost"])
    raw = read_raw(path)
    assert f"{name}.wg_pos" in raw.channels and raw.find("wg_pos") is raw.channels[f"{name}.wg_pos"]
    assert any("left out" in n and f"{name}.note" in n for n in raw.notes)


def test_mat_v5_flat_vectors_and_dotted_paths_of_two_structs(tmp_path):
    run = run_struct(1)
    flat = tmp_path / "flat.mat"
    savemat(flat, run)
    cmap = tmp_path / "m.toml"
    cmap.write_text(MAT_MAP)
    np.testing.assert_allclose(read_log(flat, channels=cmap)["wg_pos"], run["wg_pos"])
    both = tmp_path / "both.mat"
    savemat(both, {"run1": run, "run2": run_struct(2)})
    with pytest.raises(ChannelMapError, match=r"no channel 't' in .*both.mat \(nearest: 'run1.t', 'run2.t'"):
        read_log(both, channels=cmap)
    dotted = tmp_path / "dotted.toml"
    dotted.write_text('[columns]\nt = "run2.t"\nN = "run2.N"\n')
    np.testing.assert_allclose(read_log(both, channels=dotted)["N"], run_struct(2)["N"])


def write_mat73(path, runs):
    """A MATLAB v7.3 file: the 128-byte text header in a 512-byte user block, each run a struct group of (1, n) vectors."""
    with h5py.File(path, "w", userblock_size=512) as handle:
        for name, run in runs.items():
            group = handle.create_group(name)
            group.attrs["MATLAB_class"] = np.bytes_("struct")
            for key, value in run.items():
                if isinstance(value, str):
                    ds = group.create_dataset(key, data=np.frombuffer(value.encode("utf-16-le"), np.uint16)[None, :])
                    ds.attrs["MATLAB_class"] = np.bytes_("char")
                else:
                    array = np.atleast_1d(value)
                    ds = group.create_dataset(key, data=array[None, :])
                    ds.attrs["MATLAB_class"] = np.bytes_("int32" if array.dtype.kind == "i" else "double")
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 ."
    with open(path, "r+b") as handle:
        handle.write(header.ljust(116) + b"\0" * 8 + b"\x00\x02IM")


def test_mat_v73_through_h5py(tmp_path):
    run = run_struct(4)
    path = tmp_path / "run.mat"
    write_mat73(path, {"run4": run})
    cmap = tmp_path / "m.toml"
    cmap.write_text(MAT_MAP)
    data = read_log(path, channels=cmap)
    assert read_raw(path).format == "MATLAB v7.3 MAT-file"
    np.testing.assert_allclose(data["N"], run["N"].astype(float))
    np.testing.assert_allclose(data["wg_pos"], run["wg_pos"])


def test_a_mat_file_with_no_vector_and_a_damaged_one_are_errors(tmp_path):
    empty = tmp_path / "scalars.mat"
    savemat(empty, {"gain": 3.0, "name": "x"})
    with pytest.raises(DataFormatError, match="no numeric vector"):
        read_raw(empty)
    damaged = tmp_path / "damaged.mat"
    damaged.write_bytes(empty.read_bytes()[:140])
    with pytest.raises(DataFormatError, match="damaged.mat"):
        read_raw(damaged)
