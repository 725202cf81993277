"""Benchmark: one hour of real-log formats read to the schema with ecuboost.logs.read_log; prints JSON.

MLVLG: a 1 h, 100 Hz, 300-field v2 ``.mlg`` (rusEFI-like field names, every field type, marker
blocks) read through the built-in rusEFI map; baseline in the same run: a pure-Python per-record
``struct`` loop over the same file (block type, checksum, unpack, scale the mapped fields), whose
values must equal read_log's. Target: read_log at least 20 times faster.
MDF4: a 1 h file (100 Hz raster of 20 channels, 10 Hz raster of 10) written by asammdf, six
channels of both rasters read through a channel map; baseline: asammdf's own
``MDF(path).to_dataframe`` of the same channels. Target: read_log within 2 times of it.
"""

import argparse
import json
import struct
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ecuboost.logs import read_log

FIELD_TYPES = {0: "u1", 1: "i1", 2: ">u2", 3: ">i2", 4: ">u4", 5: ">i4", 6: ">i8", 7: ">f4", 10: "u1", 11: ">u2"}
STRUCT_CODES = {0: "B", 1: "b", 2: "H", 3: "h", 4: "I", 5: "i", 6: "q", 7: "f", 10: "B", 11: "H", 12: "I"}
MAPPED = [(4, "Time", "sec", 0.001), (2, "RPM", "RPM", 1.0), (2, "MAP", "kPa", 1.0 / 30),
          (2, "Boost: Target", "kPa", 1.0 / 30), (3, "Boost: Output", "%", 0.01), (0, "Boost: Open loop", "%", 0.5),
          (3, "Wastegate position sensor", "%", 0.01), (2, "Baro pressure", "kPa", 1.0 / 30),
          (3, "IAT", "deg C", 0.01), (3, "TPS", "%", 0.01)]
MARKERS = 4


def mlg_fields(count):
    """``count`` field descriptors (kind, name, unit, scale): the rusEFI-mapped ones, then every other type."""
    others = list(FIELD_TYPES)
    extra = [(others[i % len(others)], f"channel {i}", "", 0.5 if i % 3 else 1.0) for i in range(count - len(MAPPED))]
    return MAPPED + extra


def write_mlg(path, fields, records, seed=1):
    """Write an MLVLG v2 file of ``records`` 100 Hz records of ``fields`` with random raw values (the mapped fields'
    within what their quantities can physically be, read_log masks the rest); return its size."""
    rng = np.random.default_rng(seed)
    names = ["type", "counter", "stamp"] + [f"f{i}" for i in range(len(fields))] + ["crc"]
    formats = ["u1", "u1", ">u2"] + [FIELD_TYPES[kind] for kind, *_ in fields] + ["u1"]
    blocks = np.zeros(records, dtype=np.dtype({"names": names, "formats": formats}, align=False))
    blocks["counter"] = np.arange(records) % 256
    blocks["stamp"] = (np.arange(records) * 1000) % 65536
    blocks["f0"] = 1000 + 10 * np.arange(records)  # Time: ms
    for i, (kind, *_) in enumerate(fields[1:], start=1):
        kind_dtype = np.dtype(FIELD_TYPES[kind])
        if kind == 7:
            blocks[f"f{i}"] = rng.normal(100.0, 10.0, records)
        elif i < len(MAPPED):  # what the mapped quantities can physically be (duty 0..100 %, no negative K)
            blocks[f"f{i}"] = rng.integers(0, 10000, records)
        else:
            info = np.iinfo(kind_dtype)
            blocks[f"f{i}"] = rng.integers(max(info.min, -2**31), min(info.max, 2**31 - 1), records)
    record_len = blocks.dtype.itemsize - 5
    raw = blocks.view(np.uint8).reshape(records, -1)
    blocks["crc"] = np.add.reduce(raw[:, 4:4 + record_len], axis=1, dtype=np.uint8)
    descriptors = b"".join(struct.pack(">B34s10sBffb34s", kind, name.encode(), unit.encode(), 0, scale, 0.0, 2,
                                       b"bench") for kind, name, unit, scale in fields)
    info = b"bench log\0"
    first = 24 + len(descriptors) + len(info)
    head = struct.pack(">6shIIIHH", b"MLVLG\0", 2, 0, 24 + len(descriptors), first, record_len, len(fields))
    cuts = np.linspace(0, records, MARKERS + 2).astype(int)
    with open(path, "wb") as handle:
        handle.write(head + descriptors + info)
        for k, (start, stop) in enumerate(zip(cuts[:-1], cuts[1:])):
            if k:
                handle.write(struct.pack(">BBH50s", 1, 0, 0, f"marker {k}".encode()))
            handle.write(blocks[start:stop].tobytes())
    return Path(path).stat().st_size


def struct_loop(path, wanted):
    """Pure-Python reference: decode ``path`` (v1 or v2) record by record with struct; return {field name: values}."""
    data = Path(path).read_bytes()
    version = struct.unpack_from(">h", data, 6)[0]
    head, size = (">6shIHIHH", 55) if version == 1 else (">6shIIIHH", 89)
    _, _, _, _, first, record_len, count = struct.unpack_from(head, data, 0)
    fields = [struct.unpack_from(">B34s10sBffb", data, struct.calcsize(head) + size * i) for i in range(count)]
    record = struct.Struct(">" + "".join(STRUCT_CODES[f[0]] for f in fields))
    names = [f[1].split(b"\0", 1)[0].decode() for f in fields]
    picks = [(names.index(n), *((1.0, 0.0) if fields[names.index(n)][0] >= 10 else fields[names.index(n)][4:6]))
             for n in wanted]
    out = {n: [] for n in wanted}
    columns = [out[n] for n in wanted]
    at, end = first, len(data)
    while at < end:
        if data[at] == 1:
            at += 54
            continue
        body = at + 4
        if sum(data[body:body + record_len]) & 0xFF != data[body + record_len]:
            raise ValueError(f"checksum at {at}")
        values = record.unpack_from(data, body)
        for column, (index, scale, transform) in zip(columns, picks):
            column.append((values[index] + transform) * scale)
        at = body + record_len + 1
    return out


def best_of(repeats, function):
    """Run ``function`` ``repeats`` times; return (shortest wall time s, its last result)."""
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def bench_mlg(tmp, duration_s, repeats):
    """Time read_log against the struct loop on one .mlg; return the JSON part."""
    path = Path(tmp) / "hour.mlg"
    records = int(duration_s * 100)
    size = write_mlg(path, mlg_fields(300), records)
    wanted = [name for _, name, _, _ in MAPPED]
    baseline_s, reference = best_of(max(1, repeats - 1), lambda: struct_loop(path, wanted))
    ours_s, data = best_of(repeats, lambda: read_log(path))
    match = (np.array_equal(data["N"], reference["RPM"]) and np.allclose(data["p_ic"], reference["MAP"])
             and np.allclose(data["t"], reference["Time"]) and np.allclose(data["wg_dc"], reference["Boost: Output"]))
    return {"records": records, "fields": 300, "file_mb": round(size / 1e6, 1), "columns": len(data.columns),
            "baseline_struct_loop_s": round(baseline_s, 3), "read_log_s": round(ours_s, 4),
            "speedup": round(baseline_s / ours_s, 1), "target_speedup": 20.0,
            "meets_target": baseline_s / ours_s >= 20.0, "values_match_baseline": bool(match)}


def bench_mdf(tmp, duration_s, repeats):
    """Time read_log against asammdf's to_dataframe on one MDF4 file; return the JSON part."""
    from asammdf import MDF, Signal

    fast = np.arange(0.0, duration_s, 0.01)
    slow = np.arange(0.0, duration_s, 0.1)
    rng = np.random.default_rng(2)
    mdf = MDF(version="4.10")
    mdf.append([Signal(rng.normal(0, 1, fast.size), fast, name=f"fast_{i}", unit="-") for i in range(16)]
               + [Signal(2000 + 1000 * np.sin(fast / 60), fast, name="nmot", unit="1/min"),
                  Signal(1500 + 300 * np.sin(fast), fast, name="pvdk", unit="hPa"),
                  Signal(1600 + 0 * fast, fast, name="plsol", unit="hPa"),
                  Signal(50 + 20 * np.sin(fast / 7), fast, name="ldtvm", unit="%")])
    mdf.append([Signal(rng.normal(0, 1, slow.size), slow, name=f"slow_{i}", unit="-") for i in range(8)]
               + [Signal(20 + 0 * slow, slow, name="tans", unit="degC"),
                  Signal(1013 + 0 * slow, slow, name="pu", unit="hPa")])
    path = Path(tmp) / "hour.mf4"
    mdf.save(path, overwrite=True)
    mdf.close()
    cmap = Path(tmp) / "mdf.toml"
    cmap.write_text('[columns]\nN = "nmot"\np_ic = "pvdk"\np_ref = "plsol"\nwg_dc = "ldtvm"\n'
                    'T_amb = "tans"\np_amb = "pu"\n')
    names = ["nmot", "pvdk", "plsol", "ldtvm", "tans", "pu"]

    def dataframe():
        """asammdf's own read of the mapped channels into one table."""
        with MDF(str(path)) as handle:
            return handle.to_dataframe(channels=names)

    baseline_s, frame = best_of(repeats, dataframe)
    ours_s, data = best_of(repeats, lambda: read_log(path, channels=cmap))
    with MDF(str(path)) as handle:
        boost = handle.get("pvdk")
    match = bool(np.allclose(data["t"], boost.timestamps) and np.allclose(data["p_ic"], boost.samples / 10)
                 and np.allclose(data["T_amb"][fast <= slow[-1]], 293.15) and frame.shape[1] == len(names))
    return {"samples_fast": fast.size, "samples_slow": slow.size, "channels_in_file": 30, "mapped": len(names),
            "file_mb": round(path.stat().st_size / 1e6, 1), "baseline_asammdf_to_dataframe_s": round(baseline_s, 3),
            "read_log_s": round(ours_s, 3), "ratio_to_baseline": round(ours_s / baseline_s, 2),
            "target_ratio": 2.0, "meets_target": ours_s / baseline_s <= 2.0, "values_match_baseline": match}


def main():
    """Write the files, time both readers against their baselines, print JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one minute of each log instead of one hour")
    quick = parser.parse_args().quick
    duration_s, repeats = (60.0, 1) if quick else (3600.0, 3)
    with tempfile.TemporaryDirectory() as tmp:
        result = {"duration_s": duration_s, "quick": quick, "mlg": bench_mlg(tmp, duration_s, repeats),
                  "mdf4": bench_mdf(tmp, duration_s, repeats)}
    print(json.dumps(result, indent=2))
    ok = result["mlg"]["values_match_baseline"] and result["mdf4"]["values_match_baseline"]
    return 0 if ok and (quick or (result["mlg"]["meets_target"] and result["mdf4"]["meets_target"])) else 1


if __name__ == "__main__":
    sys.exit(main())
