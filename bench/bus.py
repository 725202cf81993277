"""Bus benchmarks, printed as JSON, each against a baseline measured in the same run.

1. ECU -> plant -> ECU round trip (WastegateCmd answered by EngineSensors, real-time peers in
   threads) against a bare python-can ping-pong on the same kind of bus; target ratio <= 2.
2. ECU tick jitter p50/p99 and deadline misses at 100 Hz and 1 kHz, plant answering.
3. Codec encode+decode per frame (E2E header included where the DBC has one): the precomputed
   fast path against cantools' Message.encode/decode; target ratio >= 5.

Usage: python bench/bus.py [--interface virtual|socketcan] [--channel CH] [--seconds S]
"""

import argparse
import json
import threading
import time
import timeit

import can
import numpy as np

from ecuboost.hil.bench import start_duty
from ecuboost.can.codec import Codec
from ecuboost.hil.ecu import EcuPeer
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.plant import PlantPeer, settled_plant
from ecuboost.hil.realtime import StopFlag, run_realtime
from ecuboost.hil.signals import bus_map
from ecuboost.hil.timing import latency_summary
from ecuboost.calibration import load_calibration
from ecuboost.plant import load_plant_parameters


P_REF_KPA = 160.0
N_RPM = 3500.0


def _link(interface, channel):
    return BusLink(lambda: open_bus(interface, channel))


def bare_ping_pong(interface, channel, period_s, seconds) -> dict:
    """Round trip of one frame echoed at once by a second thread on its own bus (python-can only),
    one ping every ``period_s`` (s) for ``seconds``, as the ECU sends its commands."""
    ping, pong = open_bus(interface, channel), open_bus(interface, channel)
    done = threading.Event()

    def echo():
        while not done.is_set():
            msg = pong.recv(0.1)
            if msg is not None and msg.arbitration_id == 0x700:
                pong.send(can.Message(arbitration_id=0x701, is_extended_id=False, data=msg.data))

    thread = threading.Thread(target=echo, daemon=True)
    thread.start()
    samples = []
    frame = can.Message(arbitration_id=0x700, is_extended_id=False, data=bytes(4))
    for _ in range(int(seconds / period_s)):
        t0 = time.perf_counter()
        ping.send(frame)
        while True:
            msg = ping.recv(1.0)
            if msg is None or msg.arbitration_id == 0x701:
                break
        samples.append(time.perf_counter() - t0)
        time.sleep(max(0.0, period_s - (time.perf_counter() - t0)))
    done.set()
    thread.join()
    ping.shutdown()
    pong.shutdown()
    return latency_summary(samples)


def closed_loop(interface, channel, Ts, seconds) -> dict:
    """Run plant and ECU peers in real time (threads) for ``seconds``; return the ECU stats."""
    signal_map = bus_map()
    cal = load_calibration().updated({"Ts": Ts})
    duty = start_duty(cal, {"p_ref": P_REF_KPA, "N": N_RPM})
    model = settled_plant(load_plant_parameters(), 101.3, 298.0, 0.001, 3.0, N_RPM, 100.0, duty)
    plant = PlantPeer(_link(interface, channel), signal_map, model, 101.3, 298.0, N_rpm=N_RPM, throttle_pct=100.0,
                      duty_pct=duty)
    ecu = EcuPeer(_link(interface, channel), signal_map, cal, request_timeout_cycles=1e9)
    ecu.inputs["p_ref"], ecu.received_at["p_ref"] = P_REF_KPA, 0.0  # a standing reference, so the loop is closed without a driver
    stop = StopFlag()
    plant_thread = threading.Thread(target=run_realtime, args=(plant, stop))
    plant_thread.start()
    time.sleep(0.2)
    run_realtime(ecu, StopFlag(), duration_s=seconds)
    stop.set()
    plant_thread.join()
    return ecu.stats()


def codec_speed(number=3000) -> dict:
    """Microseconds per frame, encode+decode with E2E where present, fast path vs cantools."""
    db = bus_map().db
    fast = Codec(db, fast=True)
    slow = Codec(db, fast=False)
    out = {}
    for message in db.messages:
        values = {s.name: (s.minimum + s.maximum) / 2 for s in message.signals}
        for codec, key in ((fast, "fast"), (slow, "cantools")):
            mc = codec[message.name]

            def once():
                data = mc.encode_protected(values, 3) if mc.e2e else mc.encode(values)
                if mc.e2e:
                    mc.crc_ok(data)
                mc.decode(data)

            out.setdefault(message.name, {})[f"{key}_us"] = timeit.timeit(once, number=number) / number * 1e6
        plain = db.get_message_by_name(message.name)
        payload = plain.encode(values)
        out[message.name]["cantools_payload_only_us"] = timeit.timeit(
            lambda: plain.decode(plain.encode(values), decode_choices=False), number=number) / number * 1e6
        out[message.name]["fast_payload_only_us"] = timeit.timeit(
            lambda: fast[message.name].decode(fast[message.name].encode(values)), number=number) / number * 1e6
        del payload
    total = {k: float(np.mean([m[k] for m in out.values()])) for k in next(iter(out.values()))}
    return {"per_message": out, "mean": total,
            "ratio_with_e2e": total["cantools_us"] / total["fast_us"],
            "ratio_payload_only": total["cantools_payload_only_us"] / total["fast_payload_only_us"]}


def round_trip(bare, loop) -> dict:
    """Compare the ECU -> plant -> ECU latency of ``loop`` stats with a bare ping-pong summary."""
    return {"bare_ping_pong": bare,
            "ecu_plant_ecu": {k: v for k, v in loop.items() if k.startswith("latency")},
            "ratio_p50": loop["latency_p50_ms"] / bare["latency_p50_ms"],
            "ratio_p99": loop["latency_p99_ms"] / bare["latency_p99_ms"],
            "target_ratio_max": 2.0}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interface", default="virtual")
    parser.add_argument("--channel")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--quick", action="store_true", help="0.3 s per case: a check that the benchmark runs")
    args = parser.parse_args()
    if args.quick:
        args.seconds = 0.3
    channel = args.channel or new_virtual_channel()
    bare_100 = bare_ping_pong(args.interface, channel, 0.01, args.seconds)
    loop_100 = closed_loop(args.interface, channel, 0.01, args.seconds)
    bare_1k = bare_ping_pong(args.interface, channel, 0.001, args.seconds)
    loop_1k = closed_loop(args.interface, channel, 0.001, args.seconds)
    keys = ("ticks", "jitter_p50_ms", "jitter_p99_ms", "jitter_max_ms", "deadline_misses", "latency_samples",
            "latency_p50_ms", "latency_p99_ms", "frames_rejected")
    result = {
        "interface": args.interface,
        "round_trip_100Hz": round_trip(bare_100, loop_100),
        "round_trip_1kHz": round_trip(bare_1k, loop_1k),
        "tick_100Hz": {k: loop_100[k] for k in keys},
        "tick_1kHz": {k: loop_1k[k] for k in keys},
        "codec": codec_speed(),
    }
    result["codec"]["target_ratio_min"] = 5.0
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
