"""``ecuboost plant --interface socketcan --channel vcan0 [--scenario SCEN.toml]``: the plant as a bus peer."""

import json

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.hil.peerspec import PlantSpec
from ecuboost.hil.serve import run_plant
from ecuboost.cli.ecu import add_bus_arguments, bus_end
from ecuboost.plant import Conditions


def add_arguments(parser):
    """Declare the plant peer options."""
    add_bus_arguments(parser)
    parser.add_argument("--scenario", help="take N, throttle and ambient from this scenario (default: N and "
                                           "throttle from the bus, OperatingPoint frames)")
    parser.add_argument("--model", help="plant model TOML with parameter overrides")
    parser.add_argument("--duty", type=float, default=0.0, help="duty until the ECU sends one [%%] (default 0)")
    parser.add_argument("--p-amb", type=float, default=101.3, help="ambient pressure [kPa] (default 101.3)")
    parser.add_argument("--T-amb", type=float, default=298.0, help="ambient temperature [K] (default 298)")
    parser.add_argument("--N", type=float, default=2500.0, help="engine speed until the bus sets one [rpm]")
    parser.add_argument("--throttle", type=float, default=100.0, help="throttle until the bus sets one [%%]")
    parser.add_argument("--dt", type=float, default=0.001, help="plant step [s] (default 0.001)")
    parser.add_argument("--warmup", type=float, default=3.0, help="settle this long before joining the bus [s]")
    parser.add_argument("--pulsation", type=float, help="exhaust pulsation amplitude on p_ic [kPa]")


def run(args) -> int:
    """Run the plant peer until stopped; print its statistics."""
    check_writable(args.log, args.stats, inputs=input_paths(args, exclude=("log",)))
    spec = PlantSpec(bus_end(args), Conditions(args.p_amb, args.T_amb, args.dt, args.warmup), args.N, args.throttle,
                     args.duty, args.model, args.scenario, args.pulsation)
    print(json.dumps(run_plant(spec), indent=2))
    return 0
