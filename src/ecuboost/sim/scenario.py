"""Scenario files: duration (s), sample rate (Hz), mode, ambient, sensors and input segments (docs/plant.md)."""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ecuboost.errors import ScenarioError, shown
from ecuboost.plant.conditions import Conditions
from ecuboost.tomlfile import read_toml
from ecuboost.sim.schedule import IN_LEN, INPUT_NAMES, RANGES, Schedule
from ecuboost.sim.simulate import ROW_NAMES

MODES = ("open_loop", "closed_loop")
TOP_KEYS = {"duration", "sample_rate", "mode", "p_amb", "T_amb", "dt", "warmup", "seed", "sensors", "segment"}
SENSOR_KEYS = {"noise", "pulsation_kPa"}
SEGMENT_KEYS = {"t", "ramp"} | set(INPUT_NAMES)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: duration (s), rate (Hz), ``conditions``, input ``schedule``, ``noise`` {column: std}."""

    source: str
    duration_s: float
    sample_rate_Hz: float
    mode: str
    conditions: Conditions
    seed: int
    noise: dict
    pulsation_kPa: float | None
    schedule: Schedule


def _number(where, key, value, lo, hi, *, lo_open=False):
    """Return ``value`` as a float in [lo, hi] ((lo, hi] if lo_open); ScenarioError naming ``where`` and ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{where}: {key} = {value!r} must be a finite number")
    if value < lo or value > hi or (lo_open and value == lo):
        bracket = "(" if lo_open else "["
        raise ScenarioError(f"{where}: {key} = {value!r} must lie in {bracket}{lo:g}, {hi:g}]")
    return float(value)


def _unknown(where, table, allowed):
    """Raise ScenarioError naming the first key of ``table`` not ``allowed``."""
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{where}: unknown key {key!r} (allowed: {', '.join(sorted(allowed))})")


def _segments(path, segments, mode):
    """Build the input Schedule from the [[segment]] tables, inputs not given carried forward."""
    if not isinstance(segments, list) or not segments or not all(isinstance(s, dict) for s in segments):
        raise ScenarioError(f"{path}: needs at least one [[segment]] table")
    needed = ("N", "wg_dc") if mode == "open_loop" else ("N", "p_ref")
    current = {"N": math.nan, "throttle": 100.0, "wg_dc": math.nan, "p_ref": math.nan}
    times, rows, ramps = [], [], []
    for i, seg in enumerate(segments, start=1):
        where = f"{path}: segment {i}"
        _unknown(where, seg, SEGMENT_KEYS)
        if "t" not in seg:
            raise ScenarioError(f"{where}: missing key 't'")
        t = _number(where, "t", seg["t"], 0.0, 1e7)
        if i == 1 and t != 0.0:
            raise ScenarioError(f"{where}: the first segment must start at t = 0, not {shown(t)}")
        if times and t <= times[-1]:
            raise ScenarioError(f"{where}: t = {shown(t)} s must be later than the previous segment's {shown(times[-1])} s")
        ramp = seg.get("ramp", False)
        if not isinstance(ramp, bool):
            raise ScenarioError(f"{where}: ramp = {ramp!r} must be true or false")
        if ramp and i == 1:
            raise ScenarioError(f"{where}: the first segment cannot ramp")
        for name in INPUT_NAMES:
            if name in seg:
                current[name] = _number(where, name, seg[name], *RANGES[name])
        missing = [name for name in needed if math.isnan(current[name])]
        if missing:
            raise ScenarioError(f"{where}: {', '.join(missing)} not given (mode {mode} needs {', '.join(needed)})")
        times.append(t)
        rows.append([current[name] for name in INPUT_NAMES])
        ramps.append(1.0 if ramp else 0.0)
    values = np.array(rows, dtype=np.float64).reshape(len(rows), IN_LEN)
    return Schedule(np.array(times), values, np.array(ramps))


def _sensors(path, table):
    """Return (noise {column: std}, pulsation_kPa or None) from [sensors]."""
    where = f"{path}: [sensors]"
    if not isinstance(table, dict):
        raise ScenarioError(f"{where} must be a table")
    _unknown(where, table, SENSOR_KEYS)
    noise = table.get("noise", {})
    if not isinstance(noise, dict):
        raise ScenarioError(f"{where}: noise must be a table of column = standard deviation")
    _unknown(f"{where} noise", noise, set(ROW_NAMES) - {"t"})
    noise = {name: _number(f"{where} noise", name, std, 0.0, 1e6) for name, std in noise.items()}
    pulsation = table.get("pulsation_kPa")
    if pulsation is not None:
        pulsation = _number(where, "pulsation_kPa", pulsation, 0.0, 1e3)
    return noise, pulsation


def load_scenario(path) -> Scenario:
    """Read and validate a scenario TOML; ScenarioError naming the file, segment and key."""
    path = Path(path)
    doc = read_toml(path, ScenarioError, "scenario file")
    _unknown(str(path), doc, TOP_KEYS)
    for key in ("duration", "mode"):
        if key not in doc:
            raise ScenarioError(f"{path}: missing key {key!r}")
    mode = doc["mode"]
    if mode not in MODES:
        raise ScenarioError(f"{path}: mode = {mode!r} must be one of {', '.join(MODES)}")
    dt = _number(path, "dt", doc.get("dt", 0.001), 0.0, 0.01, lo_open=True)
    noise, pulsation = _sensors(path, doc.get("sensors", {}))
    seed = doc.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise ScenarioError(f"{path}: seed = {seed!r} must be an integer in [0, 2^32)")
    return Scenario(
        source=str(path),
        duration_s=_number(path, "duration", doc["duration"], 0.0, 1e7, lo_open=True),
        sample_rate_Hz=_number(path, "sample_rate", doc.get("sample_rate", 80.0), 0.0, 1.0 / dt, lo_open=True),
        mode=mode,
        conditions=Conditions(p_amb_kPa=_number(path, "p_amb", doc.get("p_amb", 101.3), 50.0, 120.0),
                              T_amb_K=_number(path, "T_amb", doc.get("T_amb", 298.0), 220.0, 330.0),
                              dt_s=dt, warmup_s=_number(path, "warmup", doc.get("warmup", 5.0), 0.0, 1e4)),
        seed=seed,
        noise=noise,
        pulsation_kPa=pulsation,
        schedule=_segments(path, doc.get("segment"), mode),
    )
