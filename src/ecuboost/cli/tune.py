"""``ecuboost tune``: identify, design and verify per speed; write calibration and report."""

import argparse
import functools
import math
import sys
import time
from pathlib import Path

from ecuboost.atomicfile import check_writable
from ecuboost.cli.logargs import input_paths
from ecuboost.calibration import load_calibration
from ecuboost.errors import EcuboostError


def _speeds(text):
    """Speeds (rpm) of 'START:STOP:STEP' or a comma list."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not 0 < step < math.inf or not 0 < start <= stop < math.inf:
                raise ValueError(text)
            count = int(round((stop - start) / step)) + 1
            return [start + k * step for k in range(count)]
        speeds = [float(v) for v in text.split(",")]
        if not all(0 < v < math.inf for v in speeds):
            raise ValueError(text)
        return speeds
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected START:STOP:STEP or a comma list of positive "
                                         f"speeds (rpm)") from None


def _lambda(text):
    """λ (s), or None for 'auto'."""
    if text == "auto":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive closed-loop time constant in s, or 'auto'")
    return value


def add_arguments(parser):
    """Declare the options."""
    parser.add_argument("--plant", choices=("sim", "bus"), default="sim",
                        help="run the experiments on the plant simulator, or in real time over CAN against the plant peer "
                             "(start `ecuboost plant` on the same bus first)")
    parser.add_argument("--interface", default="socketcan", help="python-can interface for --plant bus")
    parser.add_argument("--channel", default="vcan0", help="python-can channel for --plant bus")
    parser.add_argument("--model", help="plant model TOML overriding the shipped plant parameters (simulator)")
    parser.add_argument("--speeds", type=_speeds, default=_speeds("2000:5500:500"), metavar="START:STOP:STEP",
                        help="engine speeds [rpm], inclusive range or comma list (default 2000:5500:500)")
    parser.add_argument("--lambda", dest="lam", type=_lambda, default=1.3, metavar="SECONDS|auto",
                        help="IMC design parameter lambda [s] (default 1.3); 'auto' selects it by the lambda study")
    from ecuboost.tuning.pipeline import RANGE_FRACTION, STEP_KPA

    parser.add_argument("--step-kPa", type=float, default=STEP_KPA, dest="step_kPa",
                        help=f"verification reference step [kPa] (default {STEP_KPA:g}; at most "
                             f"{100 * RANGE_FRACTION:g} %% of a speed's boost range)")
    parser.add_argument("--base", help="calibration whose Ts and protection are kept (default: the shipped one)")
    parser.add_argument("-o", "--output", required=True, help="calibration TOML to write")
    parser.add_argument("--report", help="report directory (default: OUTPUT without suffix + '_report')")
    parser.add_argument("--no-studies", action="store_true",
                        help="skip the studies (physical limit, standing error, plant variations; with "
                             "--exhaustive also lambda, integrator band, Kp schedule, feedforward error and adaptation)")
    parser.add_argument("--exhaustive", action="store_true",
                        help="also the lambda, integrator band, feedforward error, feedforward adaptation and Kp "
                             "schedule studies, and the standing-error study of the band calibration they choose "
                             "against the [integral] one at every map scale 0.8 ... 1.2 (default: [integral] at "
                             "0.8, 1.0, 1.2)")
    parser.add_argument("--workers", type=int, default=1, help="parallel workers for the verification sweeps")
    parser.add_argument("--scheduler", nargs="?", const="local", metavar="ADDRESS",
                        help="run the verification sweeps on Dask: alone, a new LocalCluster of --workers processes; "
                             "with ADDRESS (tcp://host:port), an existing scheduler")


def _rig_factory(args):
    """(rig per speed, closer) of the plant."""
    if args.plant == "bus":
        from ecuboost.tuning.busrig import BusRig

        rig = BusRig(args.interface, args.channel)
        return (lambda: rig), (lambda: rig.close(rig.time_s))
    from ecuboost.tuning.experiments import SimRig
    from ecuboost.tuning.verify import plant_parameters

    return functools.partial(SimRig, plant_parameters(args.model)), (lambda: None)


def run(args) -> int:
    """Tune; write and print the results."""
    from ecuboost.tuning import verify
    from ecuboost.tuning.calfile import write_tuned
    from ecuboost.tuning.report import write_report
    from ecuboost.tuning.tune import tune

    start = time.perf_counter()
    base = load_calibration(args.base)
    output = Path(args.output)
    report_dir = Path(args.report) if args.report else output.with_name(output.stem + "_report")
    check_writable(output, directories=[report_dir], inputs=input_paths(args))

    def progress(text):
        """Progress line (stderr)."""
        print(f"[{time.perf_counter() - start:6.1f} s] {text}", file=sys.stderr, flush=True)

    factory, close = _rig_factory(args)
    try:
        outcome = tune(factory, speeds_rpm=args.speeds, lam_s=args.lam, base_cal=base, plant_file=args.model,
                       studies=not args.no_studies, workers=args.workers, scheduler=args.scheduler,
                       progress=progress, step_kPa=args.step_kPa, exhaustive=args.exhaustive)
    except ValueError as exc:
        raise EcuboostError(f"tune failed: {exc}") from None
    finally:
        close()
    header = ["ecuboost calibration written by `ecuboost tune` (format: docs/controller.md, method: docs/tuning.md).",
              f"Gains: IMC-PID of thesis eq. 3.3 at lambda = {outcome.lam_s:g} s, identified from duty steps at "
              f"{', '.join(f'{r.N_rpm:.0f}' for r in outcome.speeds)} rpm ({args.plant} plant).",
              "IMC-PID: Kp0 = 2*T*zeta/((lambda+delay)*K), Ki = 1/((lambda+delay)*K), Kd = T^2/((lambda+delay)*K), "
              "Tf = T/(2*zeta)/10 (at least 2*Ts).",
              "Feedforward: steady-state duty sweeps. Verification and studies: the report next to this file."]
    write_tuned(outcome.calibration, output, header)
    report = write_report(outcome, report_dir, output)
    print(f"{'N rpm':>6} {'K':>7} {'zeta':>6} {'T s':>6} {'delay':>6} {'Kp':>7} {'Ki':>7} {'Kd':>7} "
          f"{'over up/down kPa':>17}")
    for r, g in zip(outcome.speeds, outcome.gains()):
        m = r.model
        up, down = (outcome.nominal.at(r.N_rpm, d).overshoot_kPa for d in verify.DIRECTIONS)
        print(f"{r.N_rpm:6.0f} {m['K']:7.3f} {m['zeta']:6.3f} {m['T']:6.3f} {m['delay_s']:6.3f} {g.Kp:7.3f} "
              f"{g.Ki:7.3f} {g.Kd:7.4f} {up:8.2f} /{down:6.2f}")
    print(f"{outcome.settings.brief()}; calibration {output}; report {report}")
    return 0
