"""The plant and the ECU as stand-alone real-time bus processes (``ecuboost plant`` / ``ecuboost ecu``).

Each opens its bus, optionally logs every frame it sends and receives (python-can Logger),
runs until SIGINT / SIGTERM or ``duration_s``, then sends its parting frames, flushes the log and
writes its statistics as JSON.
"""

import contextlib
import sys

import can

from ecuboost.atomicfile import atomic_path

from ecuboost.hil.ecu import EcuPeer, compile_controller
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.plant import PLANT_INPUTS, PlantPeer
from ecuboost.hil.realtime import StopFlag, run_realtime, stopping_on_signals
from ecuboost.calibration import write_calibration
from ecuboost.errors import Interrupted
from ecuboost.jsonfile import write_json


def _link(interface, channel, logger, frame_ids=None) -> BusLink:
    """Open a reconnecting link on ``interface``/``channel``, logging to ``logger`` (a can.Listener) if given.

    ``frame_ids`` (11-bit IDs) become receive filters, so the kernel drops other frames for us.
    """
    filters = None if frame_ids is None else [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in frame_ids]
    return BusLink(lambda: open_bus(interface, channel, can_filters=filters), logger=logger)


def _announce(what, interface, channel):
    """Return a callback printing one line to stderr when ``what`` has started ticking."""
    return lambda: print(f"ecuboost {what}: running on {interface} {channel}", file=sys.stderr, flush=True)


def _finish(stats, stats_path) -> dict:
    """Write ``stats`` as JSON to ``stats_path`` (if given) and return them."""
    if stats_path:
        write_json(stats, stats_path)
    return stats


def _serve(make_peer, what, interface, channel, log_path, stats_path, duration_s, stop, finish=None) -> dict:
    """Run the peer ``make_peer(logger)`` until ``stop`` or ``duration_s``; close its log, ``finish(peer)``, write its stats.

    Without a given ``stop``, SIGINT / SIGTERM end the run; the log, ``finish`` and the stats still
    happen, then Interrupted is raised naming the signal. Returns the stats, with ``ran_s`` (s) and
    ``partial`` (a signal ended it before ``duration_s``; without a duration a signal is its end).
    """
    own_stop = stop is None
    stop = StopFlag() if own_stop else stop
    with contextlib.ExitStack() as stack:
        if own_stop:
            stack.enter_context(stopping_on_signals(stop))
        temporary = stack.enter_context(atomic_path(log_path)) if log_path else None
        peer = make_peer(can.Logger(str(temporary)) if temporary else None)
        ran_s = run_realtime(peer, stop, duration_s, on_started=_announce(what, interface, channel), realtime=True)
    if finish is not None:
        finish(peer)
    ended = {"ran_s": ran_s, "partial": stop.signum is not None and duration_s is not None}
    stats = _finish({**peer.stats(), **ended}, stats_path)
    if own_stop and stop.signum is not None:
        raise Interrupted(stop.signum, f"{what} stopped; " + ", ".join(
            f"{name} written" for name, path in (("log", log_path), ("stats", stats_path)) if path))
    return stats


def serve_ecu(cal, signal_map, interface, channel, log_path=None, stats_path=None, duration_s=None,
              stop=None, xcp_ids=None, cal_out=None, learned=None) -> dict:
    """Run the ECU peer with calibration ``cal`` on ``signal_map``'s bus in real time; return (and write) its stats.

    ``xcp_ids``: (master, slave) CAN IDs of its XCP slave; ``cal_out``: where the final calibration is written;
    ``learned``: the learned feedforward table (%) the ECU starts from, overwritten with its final one.
    """
    compile_controller(cal)  # before the bus opens, so no frames pile up unread meanwhile

    def make_peer(logger):
        """Return the ECU peer on a link that logs to ``logger``."""
        return EcuPeer(_link(interface, channel, logger), signal_map, cal, xcp_ids=xcp_ids, learned=learned)

    def finish(ecu):
        """Write the ECU's final calibration to ``cal_out`` and its learned table into ``learned``, if asked."""
        if cal_out:
            write_calibration(ecu.cal, cal_out)
        if learned is not None:
            learned[...] = ecu.controller.learned

    return _serve(make_peer, "ecu", interface, channel, log_path, stats_path, duration_s, stop, finish)


def serve_plant(plant, signal_map, p_amb_kPa, T_amb_K, interface, channel, operating_point=None, N_rpm=2500.0,
                throttle_pct=100.0, duty_pct=0.0, log_path=None, stats_path=None, duration_s=None, stop=None) -> dict:
    """Run the plant peer around ``plant`` on ``signal_map``'s bus in real time; return (and write) its stats."""
    accepted = [signal_map.codec[name].frame_id for name in signal_map.messages_of(PLANT_INPUTS)]

    def make_peer(logger):
        """Return the plant peer on a link that logs to ``logger``."""
        return PlantPeer(_link(interface, channel, logger, accepted), signal_map, plant, p_amb_kPa, T_amb_K,
                         operating_point=operating_point, N_rpm=N_rpm, throttle_pct=throttle_pct, duty_pct=duty_pct)

    return _serve(make_peer, "plant", interface, channel, log_path, stats_path, duration_s, stop)
