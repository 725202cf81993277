"""One peer as a stand-alone real-time bus process, the plant or the ECU, from its spec (``hil.peerspec``)."""

import contextlib
import sys

import can

from ecuboost.atomicfile import atomic_path
from ecuboost.calibration import write_calibration
from ecuboost.can.busconfig import check_free_ids
from ecuboost.can.link import BusLink, open_bus
from ecuboost.errors import Interrupted
from ecuboost.hil.ecu import EcuPeer, compile_controller
from ecuboost.hil.plant import PLANT_INPUTS, PlantPeer, settled_plant
from ecuboost.hil.realtime import StopFlag, run_realtime, stopping_on_signals
from ecuboost.hil.scenario import load_bench_setup
from ecuboost.hil.signals import bus_map
from ecuboost.jsonfile import write_json
from ecuboost.plant import load_plant_parameters


def _link(bus, logger, frame_ids=None) -> BusLink:
    """A reconnecting link on ``bus`` logging to ``logger``; ``frame_ids`` (11-bit) become kernel filters."""
    filters = None if frame_ids is None else [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in frame_ids]
    return BusLink(lambda: open_bus(bus.interface, bus.channel, can_filters=filters), logger=logger)


def _serve(make_peer, what, bus, stop, finish=None) -> dict:
    """Run ``make_peer(logger)`` on ``bus`` until ``stop`` or its duration; close its log, ``finish(peer)``,
    write and return its stats; without a ``stop`` a signal ends it, then Interrupted.
    """
    own_stop = stop is None
    stop = StopFlag() if own_stop else stop
    announce = lambda: print(f"ecuboost {what}: running on {bus.interface} {bus.channel}", file=sys.stderr, flush=True)
    with contextlib.ExitStack() as stack:
        if own_stop:
            stack.enter_context(stopping_on_signals(stop))
        temporary = stack.enter_context(atomic_path(bus.log_path)) if bus.log_path else None
        peer = make_peer(can.Logger(str(temporary)) if temporary else None)
        ran_s = run_realtime(peer, stop, bus.duration_s, on_started=announce, realtime=True)
    if finish is not None:
        finish(peer)
    stats = {**peer.stats(), "ran_s": ran_s, "partial": stop.signum is not None and bus.duration_s is not None}
    if bus.stats_path:
        write_json(stats, bus.stats_path)
    if own_stop and stop.signum is not None:
        raise Interrupted(stop.signum, f"{what} stopped; " + ", ".join(
            f"{name} written" for name, path in (("log", bus.log_path), ("stats", bus.stats_path)) if path))
    return stats


def serve_ecu(cal, signal_map, bus, *, stop=None, xcp_ids=None, cal_out=None, learned=None) -> dict:
    """Run the ECU peer with ``cal`` on ``bus`` in real time; return its stats; ``cal_out``: its final
    calibration; ``learned`` (%): overwritten with the final table.
    """
    compile_controller(cal)  # before the bus opens, so no frames pile up unread meanwhile

    def finish(ecu):
        if cal_out:
            write_calibration(ecu.cal, cal_out)
        if learned is not None:
            learned[...] = ecu.controller.learned

    return _serve(lambda logger: EcuPeer(_link(bus, logger), signal_map, cal, xcp_ids=xcp_ids, learned=learned),
                  "ecu", bus, stop, finish)


def serve_plant(plant, signal_map, bus, *, operating_point=None, N_rpm=2500.0, throttle_pct=100.0, duty_pct=0.0,
                stop=None) -> dict:
    """Run the plant peer around ``plant`` on ``bus`` in real time; return its stats."""
    accepted = [signal_map.codec[name].frame_id for name in signal_map.messages_of(PLANT_INPUTS)]
    return _serve(lambda logger: PlantPeer(_link(bus, logger, accepted), signal_map, plant,
                                           operating_point=operating_point, N_rpm=N_rpm, throttle_pct=throttle_pct,
                                           duty_pct=duty_pct), "plant", bus, stop)


def run_plant(spec, stop=None) -> dict:
    """Settle and serve the plant of a PlantSpec (a scenario sets operating point and conditions); return its stats."""
    params = load_plant_parameters(spec.model_path)
    c, N, throttle, profile = spec.conditions, spec.N_rpm, spec.throttle_pct, None
    if spec.pulsation_kPa is not None:
        params = params.with_overrides({"sensor.pulsation_kPa": spec.pulsation_kPa}, "--pulsation")
    if spec.scenario_path:
        setup = load_bench_setup(spec.scenario_path, model_path=spec.model_path)
        params, profile, c = setup.plant_parameters(), setup.profile, setup.conditions
        N, throttle = profile(0.0)["N"], profile(0.0)["throttle"]
    plant = settled_plant(params, c, N, throttle, spec.duty_pct)
    return serve_plant(plant, bus_map(spec.bus.dbc_path, spec.bus.signals_path), spec.bus, operating_point=profile,
                       N_rpm=N, throttle_pct=throttle, duty_pct=spec.duty_pct, stop=stop)


def run_ecu(spec, cal, learned=None, stop=None) -> dict:
    """Serve the ECU of an EcuSpec with ``cal``; return its stats; ``learned`` (%) as in serve_ecu."""
    signal_map = bus_map(spec.bus.dbc_path, spec.bus.signals_path)
    check_free_ids(signal_map.db, spec.xcp_ids, signal_map.dbc_path)
    return serve_ecu(cal, signal_map, spec.bus, stop=stop, xcp_ids=spec.xcp_ids, cal_out=spec.xcp_cal_out,
                     learned=learned)
