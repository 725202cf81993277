"""``ecuboost plant --interface socketcan --channel vcan0 [--scenario SCEN.toml]``: the plant as a bus peer."""

import json

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.hil.plant import settled_plant
from ecuboost.hil.scenario import load_bench_setup
from ecuboost.hil.serve import serve_plant
from ecuboost.hil.signals import bus_map
from ecuboost.cli.ecu import add_bus_arguments
from ecuboost.plant import Conditions, load_plant_parameters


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
    duty = args.duty
    params = load_plant_parameters(args.model)
    c = Conditions(args.p_amb, args.T_amb, args.dt, args.warmup)  # ambient kPa, K; step, warm-up s
    N, throttle, profile = args.N, args.throttle, None
    if args.pulsation is not None:
        params = params.with_overrides({"sensor.pulsation_kPa": args.pulsation}, "--pulsation")
    if args.scenario:
        setup = load_bench_setup(args.scenario, model_path=args.model)
        params, profile = setup.plant_parameters(), setup.profile
        c = setup.conditions
        N, throttle = profile(0.0)["N"], profile(0.0)["throttle"]
    plant = settled_plant(params, c.p_amb_kPa, c.T_amb_K, c.dt_s, c.warmup_s, N, throttle, duty)
    stats = serve_plant(plant, bus_map(args.dbc, args.signals), c.p_amb_kPa, c.T_amb_K, args.interface, args.channel, operating_point=profile, N_rpm=N,
                        throttle_pct=throttle, duty_pct=duty, log_path=args.log, stats_path=args.stats,
                        duration_s=args.duration)
    print(json.dumps(stats, indent=2))
    return 0
