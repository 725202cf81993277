"""``ecuboost sim --scenario SCEN.toml [--cal CAL.toml] [--model MODEL.toml] -o OUT.csv [--plot OUT.png]
[--learned FILE] [--cal-out CAL.toml]``."""

import numpy as np

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.calibration import load_calibration
from ecuboost.cli import learning
from ecuboost.errors import ScenarioError
from ecuboost.measured import write_measured
from ecuboost.plant import load_plant_parameters
from ecuboost.sim import load_scenario, simulate_scenario


def add_arguments(parser):
    """Declare the sim options."""
    parser.add_argument("--scenario", required=True, help="scenario TOML (see docs/plant.md)")
    parser.add_argument("--cal", help="calibration TOML for closed_loop (default: the shipped default calibration)")
    parser.add_argument("--model", help="model TOML overriding plant parameters (same sections and keys as plant.toml)")
    parser.add_argument("-o", "--output", required=True, help="output CSV in the measured-data schema")
    parser.add_argument("--plot", help="also write a PNG of boost, duty and wastegate position")
    learning.add_arguments(parser)


def run(args) -> int:
    """Simulate the scenario, write the CSV (and plot), print a one-line summary."""
    check_writable(args.output, args.plot, args.learned, args.cal_out, inputs=input_paths(args))
    scenario = load_scenario(args.scenario)
    params = load_plant_parameters(args.model)
    if scenario.mode != "closed_loop" and (args.learned or args.cal_out):
        raise ScenarioError(f"{scenario.source}: mode {scenario.mode} runs no controller; --learned / --cal-out "
                            "need a closed_loop scenario")
    calibration = load_calibration(args.cal) if scenario.mode == "closed_loop" else None
    learned = learning.start(args, calibration) if calibration is not None else None
    columns = simulate_scenario(scenario, params, calibration, learned)
    write_measured(args.output, columns)
    if args.plot:
        from ecuboost.plant.plot import plot_run

        plot_run(columns, args.plot, title=f"{scenario.mode}: {args.scenario}")
    p_ic = columns["p_ic"]
    print(f"simulated {scenario.duration_s:g} s ({scenario.mode}) to {args.output}: {len(p_ic)} rows, "
          f"p_ic {np.nanmin(p_ic):.1f}..{np.nanmax(p_ic):.1f} kPa")
    if learned is not None:
        print(learning.finish(args, calibration, learned))
    return 0
