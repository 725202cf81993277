"""analyze, identify and replay on logs in other formats than the schema, read through channel maps."""

import json

import numpy as np
from asammdf import MDF, Signal

import synthetic
from ecuboost.cli import main
from ecuboost.measured import read_measured, write_measured
from mlgwriter import mlg_bytes
from test_identify_steps import synthetic_step

from calibrations import CONTROLLER_CAL_PATH


def identify_json(tmp_path, args, name):
    """Run ``ecuboost identify`` with ``args``; return its JSON result."""
    out = tmp_path / f"{name}.json"
    assert main(["identify", *args, "--json", str(out)]) == 0
    return json.loads(out.read_text())


def test_identify_reads_a_rusefi_mlg_and_an_mhd_csv_like_the_schema_csv(tmp_path):
    t, u, y = synthetic_step(1.1, 0.55, 0.3, 0.1, 80, 10.0, noise=0.1)
    schema = tmp_path / "step.csv"
    write_measured(schema, {"t": t, "N": np.full(t.size, 3500.0), "wg_dc": u, "p_ic": y, "p_amb": np.full(t.size, 100.0)})
    reference = identify_json(tmp_path, [str(schema)], "csv")
    fields = [(4, "Time", "sec", 0.001, 0.0), (2, "RPM", "RPM", 1.0, 0.0), (2, "MAP", "kPa", 0.01, 0.0),
              (3, "Boost: Output", "%", 0.01, 0.0)]
    rows = [(int(round(ti * 1000)), 3500, int(round(yi / float(np.float32(0.01)))), int(round(ui / float(np.float32(0.01)))))
            for ti, ui, yi in zip(t, u, y)]
    mlg = tmp_path / "step.mlg"
    mlg.write_bytes(mlg_bytes(2, fields, rows, [int(ti * 1e5) % 65536 for ti in t]))
    header = "Time,RPM (RPM),Boost (Bar),Boost target (Bar),Amb pressure (Bar),WGDC After PID (%)\n"
    body = "".join(f"{ti:.4f},3500,{(yi - 100.0) / 100:.5f},0,1.00000,{ui:.2f}\n" for ti, ui, yi in zip(t, u, y))
    mhd = tmp_path / "step_mhd.csv"
    mhd.write_text("#Ecu PRGID: TEST\n" + header + body)
    for path in (mlg, mhd):
        result = identify_json(tmp_path, [str(path)], path.stem)
        for key in ("K", "zeta", "T", "delay_s"):
            assert abs(result[key] - reference[key]) <= 0.01 * abs(reference[key]) + 1e-3, (path, key)


def test_analyze_reads_an_mdf4_log_through_a_channel_map_as_it_reads_the_schema_csv(tmp_path):
    cols, _ = synthetic.generate(11, effects={"transport_delay": {"delay_s": 0.25}}, duration_s=60.0, fs_hz=80.0)
    schema = tmp_path / "run.csv"
    write_measured(schema, cols)
    names = {"N": ("nmot", "1/min", 1.0, 0.0), "wg_dc": ("ldtvm", "%", 1.0, 0.0), "p_ac": ("pvdk", "hPa", 10.0, 0.0),
             "p_amb": ("pu", "hPa", 10.0, 0.0), "T_amb": ("tans", "degC", 1.0, -273.15), "p_wg": ("pdose", "bar", 0.01, 0.0),
             "p_bc": ("pvd", "psi", 1 / 6.894757293168361, 0.0)}
    t = cols["t"]
    signals = [Signal(cols[column] * factor + offset, t, name=name, unit=unit)
               for column, (name, unit, factor, offset) in names.items()]
    signals += [Signal(cols[c], t, name=c, unit="") for c in cols if c not in names and c != "t"]
    mdf = MDF(version="4.10")
    mdf.append(signals)
    log = tmp_path / "run.mf4"
    mdf.save(log, overwrite=True)
    cmap = tmp_path / "inca.toml"
    cmap.write_text("[columns]\n" + "".join(f'{c} = "{n[0]}"\n' for c, n in names.items())
                    + "".join(f'{c} = "{c}"\n' for c in cols if c not in names and c != "t"))
    reports = {}
    for name, args in (("csv", [str(schema)]), ("mdf", [str(log), "--channels", str(cmap)])):
        out = tmp_path / f"{name}.json"
        assert main(["analyze", *args, "--json", str(out)]) == 0
        reports[name] = json.loads(out.read_text())
    found = {k: [(e["name"], e["parameters"]) for e in r["effects"] if e["supported"]] for k, r in reports.items()}
    assert [n for n, _ in found["mdf"]] == [n for n, _ in found["csv"]] == ["transport_delay"]
    assert abs(found["mdf"][0][1]["delay_s"] - found["csv"][0][1]["delay_s"]) < 1e-6


def test_replay_reads_a_semicolon_log_with_decimal_commas_and_bar(tmp_path):
    k = np.arange(50)
    t, r, y = k * 0.01, np.where(k < 10, 130.0, 170.0), 130.0 + 0.5 * k
    schema = tmp_path / "in.csv"
    write_measured(schema, {"t": t, "p_ref": r, "p_ic": y, "N": np.full(50, 3000.0)})
    lab = tmp_path / "lab.txt"
    lab.write_text("Zeit [ms];Soll [bar];Ist [bar];n [1/min]\n" + "".join(
        f"{ti * 1000:.0f};{ri / 100:.4f};{yi / 100:.4f};3000\n".replace(".", ",") for ti, ri, yi in zip(t, r, y)))
    cmap = tmp_path / "lab.toml"
    cmap.write_text('[columns]\nt = "Zeit"\np_ref = "Soll"\np_ic = "Ist"\nN = "n"\n')
    outputs = {}
    for name, args in (("csv", [str(schema)]), ("lab", [str(lab), "--channels", str(cmap)])):
        out = tmp_path / f"out_{name}.csv"
        assert main(["replay", *args, "--cal", str(CONTROLLER_CAL_PATH), "-o", str(out)]) == 0
        outputs[name] = read_measured(out)
    for column in ("wg_dc", "P", "I", "D"):
        np.testing.assert_allclose(outputs["lab"][column], outputs["csv"][column], rtol=1e-7, atol=1e-9)
