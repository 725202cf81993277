"""Simulation runs: the plant on an input schedule (``schedule``, ``scenario``), open or closed loop (``simulate``)."""

from ecuboost.plant.conditions import Conditions
from ecuboost.sim.scenario import Scenario, load_scenario
from ecuboost.sim.schedule import Schedule
from ecuboost.sim.simulate import ROW_NAMES, simulate_closed_loop, simulate_open_loop, simulate_scenario

__all__ = ["Conditions", "ROW_NAMES", "Scenario", "Schedule", "load_scenario", "simulate_closed_loop",
           "simulate_open_loop", "simulate_scenario"]
