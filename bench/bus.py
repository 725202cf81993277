"""Bus benchmarks, printed as JSON, each against a baseline measured in the same run.

1. ECU -> plant -> ECU round trip (WastegateCmd answered by EngineSensors; plant and ECU as
   real-time peers, one thread each) against a bare python-can ping-pong at the same rate on the
   same kind of bus, both over the whole run: p50, p99, p99.9, max (ms). Targets at 1 kHz:
   p50 <= 1.3x and p99 <= 1.5x the bare ping-pong's.
2. ECU tick jitter (tick start minus deadline: p50, p99, p99.9, max) and deadline misses at 100 Hz
   and 1 kHz, plant answering. Targets at 1 kHz: jitter p99 <= 0.1 ms, misses <= 0.01 % of the slots.
3. The ECU (with its XCP slave) at its calibration's Ts under a 5,000 frames/s flood of XCP
   GET_STATUS commands, then of foreign frames: target misses <= 1 %.
4. Codec payload encode+decode per frame (and with the E2E header where the DBC has one): the
   precomputed fast path against cantools' Message.encode/decode; target ratio >= 5.

Every peer thread, and both threads of the ping-pong, ask for SCHED_FIFO and locked memory
(ecuboost.hil.rtsched); what was granted is in the output ("realtime").

Usage: python bench/bus.py [--interface virtual|socketcan] [--channel CH] [--seconds S]
       [--flood-seconds S] [--quick]
"""

import argparse
import json
import sys
import threading
import time
import timeit

import can
import numpy as np

from ecuboost.calibration import load_calibration
from ecuboost.can.codec import Codec
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.bench import start_duty
from ecuboost.hil.ecu import EcuPeer
from ecuboost.hil.lockstep import new_virtual_channel
from ecuboost.hil.plant import PlantPeer, settled_plant
from ecuboost.hil.realtime import StopFlag, run_realtime
from ecuboost.hil.rtsched import realtime_thread
from ecuboost.hil.signals import bus_map
from ecuboost.hil.timing import TickStats, latency_summary, missed_slots
from ecuboost.hil.xcpecu import MASTER_ID, SLAVE_ID
from ecuboost.plant import Conditions, load_plant_parameters

P_REF_KPA = 160.0
N_RPM = 3500.0
PING_ID, PONG_ID = 0x7A0, 0x7A1
FLOOD_PER_S = 5000
FLOOD_BATCH_S = 0.001
"""The flood is sent in batches every FLOOD_BATCH_S (s) on absolute deadlines: 5 frames per ms."""
FLOODS = {"get_status": (MASTER_ID, bytes([0xFD])), "foreign": (0x555, bytes(8))}
TIMING_KEYS = ("ticks", "jitter_p50_ms", "jitter_p99_ms", "jitter_p99.9_ms", "jitter_max_ms", "deadline_misses",
               "input_frames", "input_limited_slots", "input_late_limited_slots", "frames_rejected", "failsafe_ticks")


def _link(interface, channel):
    """Return a BusLink on ``interface`` / ``channel``."""
    return BusLink(lambda: open_bus(interface, channel))


def _channel(interface, channel):
    """Return ``channel``, or a fresh virtual channel for each case on the virtual bus."""
    return channel if channel or interface != "virtual" else new_virtual_channel()


def bare_ping_pong(interface, channel, period_s, seconds) -> dict:
    """Round trip (s) of one frame echoed at once by a second thread on its own bus (python-can only),
    one ping per slot of ``period_s`` (s, absolute deadlines) for ``seconds``, as the ECU sends its commands.

    Its wake-up lateness (a plain sleep to each deadline) and the slots it overran are reported as
    jitter and deadline misses: what the host itself does to a real-time thread in the same run.
    """
    ping, pong = open_bus(interface, channel), open_bus(interface, channel)
    done = threading.Event()

    def echo():
        with realtime_thread(True):
            while not done.is_set():
                msg = pong.recv(0.1)
                if msg is not None and msg.arbitration_id == PING_ID:
                    pong.send(can.Message(arbitration_id=PONG_ID, is_extended_id=False, data=msg.data))

    thread = threading.Thread(target=echo, daemon=True)
    thread.start()
    samples, wake = [], TickStats(period_s)
    frame = can.Message(arbitration_id=PING_ID, is_extended_id=False, data=bytes(4))
    with realtime_thread(True) as granted:
        start, k = time.monotonic(), 0
        while k * period_s < seconds:
            deadline = start + k * period_s
            time.sleep(max(0.0, deadline - time.monotonic()))
            late = time.monotonic() - deadline
            wake.record(late)
            k += missed_slots(late, period_s) + 1  # an overrun skips the slots it lost, as the peers' runner does
            t0 = time.perf_counter()
            ping.send(frame)
            while True:
                msg = ping.recv(1.0)
                if msg is None or msg.arbitration_id == PONG_ID:
                    break
            samples.append(time.perf_counter() - t0)
    done.set()
    thread.join()
    ping.shutdown()
    pong.shutdown()
    return {**latency_summary(samples), **wake.summary(), "realtime": granted}


def flooder(interface, channel, kind, stop) -> threading.Thread:
    """Start a thread sending FLOOD_PER_S frames/s of ``kind`` (FLOODS) until ``stop``; XCP floods CONNECT first."""
    frame_id, payload = FLOODS[kind]
    bus = open_bus(interface, channel)
    per_batch = int(round(FLOOD_PER_S * FLOOD_BATCH_S))

    def run():
        with realtime_thread(True):  # a thread holding the GIL must not wait for a CPU behind the host's other tasks
            flood()

    def flood():
        if frame_id == MASTER_ID:
            bus.send(can.Message(arbitration_id=MASTER_ID, is_extended_id=False, data=bytes([0xFF, 0x00])))
        frame = can.Message(arbitration_id=frame_id, is_extended_id=False, data=payload)
        start, k = time.monotonic(), 0
        while not stop.wait(max(0.0, start + k * FLOOD_BATCH_S - time.monotonic())):
            for _ in range(per_batch):
                bus.send(frame)
            k += 1
        bus.shutdown()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def closed_loop(interface, channel, Ts, seconds, flood=None) -> tuple:
    """Run plant and ECU peers in real time (one thread each) for ``seconds`` at tick ``Ts`` (s).

    ``flood``: a FLOODS kind sent meanwhile (the ECU then has its XCP slave). Returns (ECU stats,
    round-trip samples s, plant stats).
    """
    signal_map = bus_map()
    cal = load_calibration().updated({"Ts": Ts})
    duty = start_duty(cal, {"p_ref": P_REF_KPA, "N": N_RPM})
    model = settled_plant(load_plant_parameters(), Conditions(warmup_s=3.0), N_RPM, 100.0, duty)
    plant = PlantPeer(_link(interface, channel), signal_map, model, N_rpm=N_RPM, throttle_pct=100.0,
                      duty_pct=duty)
    ecu = EcuPeer(_link(interface, channel), signal_map, cal, request_timeout_cycles=1e9,
                  xcp_ids=(MASTER_ID, SLAVE_ID) if flood else None)
    ecu.inputs["p_ref"], ecu.received_at["p_ref"] = P_REF_KPA, 0.0  # a standing reference: closed loop, no driver
    stop = StopFlag()
    plant_thread = threading.Thread(target=run_realtime, args=(plant, stop), kwargs={"realtime": True})
    plant_thread.start()
    flooding = flooder(interface, channel, flood, stop) if flood else None
    time.sleep(0.2)
    run_realtime(ecu, StopFlag(), duration_s=seconds, realtime=True)
    stop.set()
    plant_thread.join()
    if flooding is not None:
        flooding.join()
    return ecu.stats(), ecu.latency_s, plant.stats()


def _timed_us(function, number) -> float:
    """Return microseconds per call of ``function``, best of three runs of ``number`` calls."""
    return min(timeit.repeat(function, number=number, repeat=3)) / number * 1e6


def codec_speed(number=3000) -> dict:
    """Microseconds per frame, encode+decode (payload only, and with E2E where present), fast path vs cantools."""
    db = bus_map().db
    fast, slow = Codec(db, fast=True), Codec(db, fast=False)
    out = {}
    for message in db.messages:
        values = {s.name: (s.minimum + s.maximum) / 2 for s in message.signals}
        row = out.setdefault(message.name, {})
        for codec, key in ((fast, "fast"), (slow, "cantools")):
            mc = codec[message.name]

            def with_e2e():
                data = mc.encode_protected(values, 3) if mc.e2e else mc.encode(values)
                if mc.e2e:
                    mc.crc_ok(data)
                mc.decode(data)

            row[f"{key}_us"] = _timed_us(with_e2e, number)
        plain, quick = db.get_message_by_name(message.name), fast[message.name]
        row["cantools_payload_only_us"] = _timed_us(lambda: plain.decode(plain.encode(values), decode_choices=False),
                                                    number)
        row["fast_payload_only_us"] = _timed_us(lambda: quick.decode(quick.encode(values)), number)
    mean = {k: float(np.mean([m[k] for m in out.values()])) for k in next(iter(out.values()))}
    return {"per_message": out, "mean": mean, "ratio_with_e2e": mean["cantools_us"] / mean["fast_us"],
            "ratio_payload_only": mean["cantools_payload_only_us"] / mean["fast_payload_only_us"]}


def round_trip(bare, samples_s) -> dict:
    """Compare ECU -> plant -> ECU round-trip samples (s) with a bare ping-pong summary: ratios per percentile."""
    loop = latency_summary(samples_s)
    ratios = {f"ratio_{key.split('_')[1]}": loop[key] / bare[key] if loop[key] and bare[key] else None
              for key in ("latency_p50_ms", "latency_p99_ms", "latency_p99.9_ms", "latency_max_ms")}
    return {"bare_ping_pong": bare, "ecu_plant_ecu": loop, **ratios}


def tick_timing(stats) -> dict:
    """Return the ECU's timing figures, its misses as a share of the slots (%) and its real-time grant."""
    slots = stats["ticks"] + stats["deadline_misses"]
    return {**{k: stats[k] for k in TIMING_KEYS}, "miss_percent": 100.0 * stats["deadline_misses"] / max(slots, 1),
            "realtime": {k: v for k, v in stats.items() if k.startswith("rt_")}}


def targets(result) -> dict:
    """Return each target of the benchmark: its figure, its limit and whether the figure meets it."""
    rt, tick, codec = result["round_trip_1kHz"], result["tick_1kHz"], result["codec"]
    rows = {"round_trip_p50_ratio_1kHz": (rt["ratio_p50"], "<=", 1.3),
            "round_trip_p99_ratio_1kHz": (rt["ratio_p99"], "<=", 1.5),
            "jitter_p99_ms_1kHz": (tick["jitter_p99_ms"], "<=", 0.1),
            "miss_percent_1kHz": (tick["miss_percent"], "<=", 0.01),
            "codec_payload_ratio": (codec["ratio_payload_only"], ">=", 5.0)}
    rows.update({f"flood_{kind}_miss_percent": (flood["miss_percent"], "<=", 1.0)
                 for kind, flood in result["flood"].items()})
    return {name: {"value": value, "limit": f"{op} {limit}",
                   "met": value is not None and (value <= limit if op == "<=" else value >= limit)}
            for name, (value, op, limit) in rows.items()}


def _cases(args):
    """Yield (result key, thunk) for every measurement, in the order they run."""
    for rate, Ts in (("100Hz", 0.01), ("1kHz", 0.001)):
        yield f"bare_{rate}", lambda Ts=Ts: bare_ping_pong(args.interface, _channel(args.interface, args.channel),
                                                           Ts, args.seconds)
        yield f"loop_{rate}", lambda Ts=Ts: closed_loop(args.interface, _channel(args.interface, args.channel),
                                                        Ts, args.seconds)
    cal_Ts = load_calibration().Ts
    for kind in FLOODS:
        yield f"flood_{kind}", lambda kind=kind: closed_loop(args.interface, _channel(args.interface, args.channel),
                                                             cal_Ts, args.flood_seconds, flood=kind)
    yield "codec", codec_speed


def _progress(cases):
    """Return the cases with a tqdm bar on a terminal (stderr), as they are."""
    if not sys.stderr.isatty():
        return cases
    from tqdm import tqdm
    return tqdm(cases, desc="bus benchmarks", unit="case", leave=False)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--interface", default="virtual")
    parser.add_argument("--channel")
    parser.add_argument("--seconds", type=float, default=60.0, help="run time (s) of each rate, default 60")
    parser.add_argument("--flood-seconds", type=float, default=10.0, help="run time (s) of each flood, default 10")
    parser.add_argument("--quick", action="store_true", help="0.3 s per case: a check that the benchmark runs")
    args = parser.parse_args()
    if args.quick:
        args.seconds = args.flood_seconds = 0.3
    got = {key: run() for key, run in _progress(list(_cases(args)))}
    result = {"interface": args.interface, "seconds": args.seconds, "flood_seconds": args.flood_seconds,
              "flood_frames_per_s": FLOOD_PER_S}
    for rate in ("100Hz", "1kHz"):
        stats, samples, _ = got[f"loop_{rate}"]
        result[f"round_trip_{rate}"] = round_trip(got[f"bare_{rate}"], samples)
        result[f"tick_{rate}"] = tick_timing(stats)
    result["flood"] = {kind: {**tick_timing(got[f"flood_{kind}"][0]),
                              "xcp_commands": got[f"flood_{kind}"][0].get("xcp_commands"),
                              "frames_ignored": got[f"flood_{kind}"][0]["frames_ignored"]} for kind in FLOODS}
    result["codec"] = got["codec"]
    result["targets"] = targets(result)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
