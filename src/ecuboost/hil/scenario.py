"""Bench inputs from a closed-loop scenario file: p_ref (kPa), N (rpm), throttle (%) over time and the plant's
conditions; its sample rate, seed and noise do not apply (the bus frames are the samples).
"""

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ecuboost.errors import ScenarioError
from ecuboost.hil.signals import bus_map
from ecuboost.plant import Conditions, load_plant_parameters
from ecuboost.sim.scenario import load_scenario
from ecuboost.sim.schedule import IN_N, IN_P_REF, IN_THROTTLE, INPUT_NAMES, advance_knot, input_at

PROFILE_COLUMNS = {"p_ref": IN_P_REF, "N": IN_N, "throttle": IN_THROTTLE}
BUS_QUANTITIES = (("p_ref", "p_ref"), ("N", "N_req"), ("throttle", "throttle_req"),
                  ("p_ref", "p_ic"), ("N", "N"), ("throttle", "throttle"))
"""(scenario input, quantity) pairs whose DBC range bounds the scenario: the driver's requests carry
the input, and the plant's sensor values reach it (boost follows p_ref, speed and throttle their requests)."""


@dataclass(frozen=True)
class BenchSetup:
    """One bench run's inputs: profile t (s) -> {p_ref kPa, N rpm, throttle %}, conditions, file paths."""

    profile: object
    duration_s: float
    conditions: Conditions
    pulsation_kPa: float | None
    scenario_path: str
    cal_path: str | None = None
    model_path: str | None = None
    dbc_path: str | None = None
    signals_path: str | None = None

    def signal_map(self):
        """Return the bus's SignalMap (default: the shipped ecuboost.dbc contract)."""
        return bus_map(self.dbc_path, self.signals_path)

    def plant_parameters(self):
        """Return the plant parameters: defaults, model file, the scenario's pulsation."""
        params = load_plant_parameters(self.model_path)
        if self.pulsation_kPa is None:
            return params
        return params.with_overrides({"sensor.pulsation_kPa": self.pulsation_kPa}, self.scenario_path)


def scenario_path(name) -> Path:
    """Return the path of shipped scenario ``name`` (``demo``, ``bench_short``)."""
    return Path(str(resources.files("ecuboost") / "data" / "scenarios" / f"{name}.toml"))


def vcan0_present() -> bool:
    """Tell whether this host has a SocketCAN interface vcan0."""
    return Path("/sys/class/net/vcan0").exists()


def schedule_profile(schedule):
    """Return t (s) -> {p_ref kPa, N rpm, throttle %} following a plant Schedule."""
    def at(t_s):
        k = advance_knot(schedule.t, 0, t_s)
        return {name: float(input_at(schedule.t, schedule.values, schedule.ramp, k, t_s, col))
                for name, col in PROFILE_COLUMNS.items()}
    return at


def resolve_scenario(path) -> Path:
    """Return ``path``, or the shipped scenario of that name if no such file exists."""
    path = Path(path)
    shipped = scenario_path(str(path))
    return shipped if not path.exists() and path.suffix == "" and shipped.exists() else path


def check_bus_ranges(scenario, signal_map) -> None:
    """Raise ScenarioError naming the segment whose value lies outside the DBC range of a signal carrying it
    (the bench would send it clipped).
    """
    for name, quantity in BUS_QUANTITIES:
        binding = signal_map.bindings.get(quantity)
        if binding is None:
            continue
        low, high = signal_map.codec[binding.message].ranges[binding.signal]
        ends = sorted(binding.to_quantity(v) for v in (-math.inf if low is None else low,
                                                       math.inf if high is None else high))
        column = scenario.schedule.values[:, INPUT_NAMES.index(name)]
        outside = np.flatnonzero((column < ends[0] - 1e-9) | (column > ends[1] + 1e-9))
        if outside.size:
            k = int(outside[0])
            raise ScenarioError(f"{scenario.source}: segment {k + 1}: {name} = {column[k]:g} is outside the bus's range "
                                f"[{ends[0]:g}, {ends[1]:g}] of {binding.message}.{binding.signal} "
                                f"({signal_map.dbc_path}); the bench would send it clipped")


def load_bench_setup(path, cal_path=None, model_path=None, dbc_path=None, signals_path=None) -> BenchSetup:
    """Read a closed-loop scenario file or shipped name into a BenchSetup; ScenarioError if bad."""
    path = resolve_scenario(path)
    scenario = load_scenario(path)
    if scenario.mode != "closed_loop":
        raise ScenarioError(f"{path}: mode = {scenario.mode!r}; the bench needs mode = \"closed_loop\" (p_ref segments)")
    setup = BenchSetup(schedule_profile(scenario.schedule), scenario.duration_s, scenario.conditions,
                       scenario.pulsation_kPa, str(path), cal_path, model_path, dbc_path, signals_path)
    check_bus_ranges(scenario, setup.signal_map())
    return setup
