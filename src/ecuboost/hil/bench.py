"""HIL bench: plant, ECU and driver on one recorded bus, evaluated into RUN/ (EmbeddedRun or ProcessRun).
"""

import json
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import can

from ecuboost.hil.driver import DriverPeer
from ecuboost.hil.ecu import EcuPeer
from ecuboost.can.link import BusLink, open_bus
from ecuboost.hil.lockstep import Recorder, close_lockstep, new_virtual_channel, run_lockstep, virtual_link
from ecuboost.hil.metrics import step_response_metrics
from ecuboost.hil.plant import PlantPeer, settled_plant
from ecuboost.hil.peerspec import BusEnd, EcuSpec, PlantSpec, to_json
from ecuboost.hil.plot import plot_run
from ecuboost.hil.realtime import StopFlag, run_realtime, stopping_on_signals
from ecuboost.can.log import decode_log, read_log
from ecuboost.can.mdf import add_decoded_signals
from ecuboost.calibration import load_calibration, write_calibration
from ecuboost.controller import Controller, read_learned, write_learned
from ecuboost.atomicfile import atomic_path, output_dir
from ecuboost.budget import check_steps
from ecuboost.errors import BusError, CalibrationError, Interrupted, OutputError
from ecuboost.jsonfile import write_json
from ecuboost.measured import write_measured

READY_TIMEOUT_S = 600.0
"""Wait (s) for the plant's and ECU's first frames (slow guests)."""
RECORDER_QUEUE_BYTES = 32 * 2**20
"""SocketCAN recorder receive queue (bytes), so a slow moment loses no frame."""
SO_RCVBUFFORCE = 33
"""Linux option (asm-generic/socket.h) setting SO_RCVBUF beyond rmem_max, for root; missing in Python's socket."""
LOG_FORMATS = ("blf", "asc", "mf4")
"""Bus log formats: python-can's BLF, ASC and MF4 (asammdf) writers."""
OPERATING_POINT = ("N_req", "throttle_req")
"""Driver quantities carrying the operating point; unmapped, the embedded plant follows the scenario."""
TICK_RESOLUTION_S = 1e-6
"""Time resolution (s): lockstep deadlines are whole microseconds."""
RUN_OUTPUTS = ("bus.*", "run.csv", "run.png", "metrics.json", "*_stats.json", "ecu_learned.toml")
"""Files (globs) a run writes into RUN/; an earlier run's are removed first."""
PREROLL_S = 1.0
"""Time (s) at the first point after both peers are up, before t = 0."""


def start_duty(cal, point, learned=None) -> float:
    """Duty (%) the controller holds at ``point`` with zero error."""
    return Controller(cal, learned).step(point["p_ref"], point["p_ref"], point["N"])


def run_embedded(setup, cal, log_path, *, channel=None, xcp_ids=None, cal_out=None, learned=None, stop=None) -> tuple:
    """Plant, ECU, driver and recorder in lockstep until the end or ``stop``: (stats, s run)."""
    channel = channel or new_virtual_channel()
    signal_map = setup.signal_map()
    start = setup.profile(0.0)
    duty = start_duty(cal, start, learned)
    model = settled_plant(setup.plant_parameters(), setup.conditions, start["N"], start["throttle"],
                          duty)  # a bad model stops here, before any bus opens
    recorder = Recorder(virtual_link(channel, can.Logger(str(log_path))), signal_map, sim_clock=True)
    driver = DriverPeer(virtual_link(channel), signal_map, setup.profile, sim_clock=True)
    on_bus = all(q in signal_map for q in OPERATING_POINT)
    plant = PlantPeer(virtual_link(channel), signal_map, model, operating_point=None if on_bus else setup.profile,
                      N_rpm=start["N"], throttle_pct=start["throttle"], duty_pct=duty, sim_clock=True)
    ecu = EcuPeer(virtual_link(channel), signal_map, cal, sim_clock=True, xcp_ids=xcp_ids, learned=learned)
    peers = [recorder, driver, plant, ecu]
    ran_s = 0.0
    try:
        ran_s = run_lockstep(peers, setup.duration_s, stop=stop)
    finally:
        close_lockstep(peers, ran_s)
    if cal_out:
        write_calibration(ecu.cal, cal_out)
    if learned is not None:
        learned[...] = ecu.controller.learned
    return {"ecu": ecu.stats(), "plant": plant.stats(), "driver": driver.link.stats()}, ran_s


class _Seen(can.Listener):
    """Frame IDs seen and the last one's time.monotonic (s)."""

    def __init__(self):
        self.ids = set()
        self.last = time.monotonic()
        self.changed = threading.Event()

    def wait_quiet(self, quiet_s=0.3, limit_s=10.0) -> None:
        """Once ``quiet_s`` pass without a frame, or after ``limit_s``."""
        end = time.monotonic() + limit_s
        while time.monotonic() - self.last < quiet_s and time.monotonic() < end:
            time.sleep(0.05)

    def on_message_received(self, msg):
        self.last = time.monotonic()
        if msg.arbitration_id not in self.ids:
            self.ids.add(msg.arbitration_id)
            self.changed.set()


class _HeldProfile:
    """Scenario held at t = 0 until ``start(offset_s)``, then shifted."""

    def __init__(self, profile):
        self.profile = profile
        self.offset_s = None

    def start(self, offset_s) -> None:
        """The scenario runs from driver time ``offset_s``."""
        self.offset_s = offset_s

    def __call__(self, t_s):
        """Point at driver time t_s."""
        return self.profile(0.0 if self.offset_s is None else max(0.0, t_s - self.offset_s))


def _peer_command(name, setup, cal, bus, *, xcp_ids=None, cal_out=None, learned_path=None) -> list:
    """argv of peer ``name``'s ``hil.peerprocess`` on ``bus``; the plant starts at ``cal``'s duty."""
    if name == "ecu":
        spec = EcuSpec(bus, setup.cal_path, xcp_ids, str(cal_out) if cal_out else None,
                       str(learned_path) if learned_path else None)
    else:
        start = setup.profile(0.0)
        learned = read_learned(learned_path, cal) if learned_path else None
        spec = PlantSpec(bus, setup.conditions, start["N"], start["throttle"], start_duty(cal, start, learned),
                         setup.model_path, pulsation_kPa=setup.pulsation_kPa)
    return [sys.executable, "-m", "ecuboost.hil.peerprocess", name, to_json(spec)]


def _stop(process, name, timeout_s=30.0):
    """SIGTERM, then kill after ``timeout_s``: the fault or None."""
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
        return f"ecuboost {name} did not stop within {timeout_s:g} s of SIGTERM"
    stopped = (0, 128 + signal.SIGINT, 128 + signal.SIGTERM)  # a peer ended by a signal exits 130 / 143
    return None if process.returncode in stopped else f"ecuboost {name} exited with code {process.returncode}"


def _enlarge_receive_queue(bus) -> None:
    """Receive queue of RECORDER_QUEUE_BYTES, as far as allowed."""
    sock = getattr(bus, "socket", None)
    if not isinstance(sock, socket.socket):
        return
    for option in (SO_RCVBUFFORCE, socket.SO_RCVBUF):
        try:
            sock.setsockopt(socket.SOL_SOCKET, option, RECORDER_QUEUE_BYTES)
            return
        except OSError:
            continue


def _wait_ready(seen, wanted, processes, where, interrupt) -> None:
    """Wait for every ID in ``wanted``; BusError if a process dies or on timeout."""
    deadline = time.monotonic() + READY_TIMEOUT_S
    while not wanted <= seen.ids and not interrupt.is_set():
        for name, process in processes.items():
            if process.poll() is not None:
                raise BusError(f"ecuboost {name} exited with code {process.returncode} before it was ready")
        if time.monotonic() > deadline:
            raise BusError(f"no frames from plant and ECU on {where} within {READY_TIMEOUT_S:g} s")
        seen.changed.wait(0.2)
        seen.changed.clear()


def run_processes(setup, cal, log_path, out_dir, *, interface, channel, xcp_ids=None, cal_out=None, learned=None,
                  interrupt=None) -> tuple:
    """Plant and ECU processes driven through the scenario, recorded: (stats, t0 log s, s run); PREROLL_S first."""
    signal_map = setup.signal_map()
    missing = [q for q in OPERATING_POINT if q not in signal_map]
    if missing:
        raise BusError(f"{signal_map.source}: the two-process bench drives the plant's operating point over the "
                       f"bus: map {', '.join(missing)}")
    recorder_bus = open_bus(interface, channel)
    _enlarge_receive_queue(recorder_bus)
    seen = _Seen()
    logger = can.Logger(str(log_path))
    notifier = can.Notifier(recorder_bus, [logger, seen])
    stats_paths = {name: Path(out_dir) / f"{name}_stats.json" for name in ("plant", "ecu", "driver")}
    learned_path = None
    if learned is not None:
        learned_path = write_learned(Path(out_dir) / "ecu_learned.toml", cal, learned)
    interrupt = interrupt or StopFlag()
    processes = {}
    profile = _HeldProfile(setup.profile)
    driver = DriverPeer(BusLink(lambda: open_bus(interface, channel)), signal_map, profile)
    stop = StopFlag()
    driver_thread = threading.Thread(target=run_realtime, args=(driver, stop))
    try:
        for name in ("plant", "ecu"):
            bus = BusEnd(interface, channel, stats_path=str(stats_paths[name]), dbc_path=setup.dbc_path,
                         signals_path=setup.signals_path)
            processes[name] = subprocess.Popen(_peer_command(name, setup, cal, bus, xcp_ids=xcp_ids, cal_out=cal_out,
                                                             learned_path=learned_path))
        driver_started = time.monotonic()
        driver_thread.start()
        wanted = {signal_map.codec[signal_map.bindings[q].message].frame_id for q in ("p_ic", "wg_dc")}
        _wait_ready(seen, wanted, processes, f"{interface} {channel}", interrupt)
        interrupt.wait(PREROLL_S)
        t0 = time.time()
        profile.start(time.monotonic() - driver_started)
        interrupt.wait(setup.duration_s)
        ran_s = min(time.time() - t0, setup.duration_s)
    finally:
        stop.set()
        if driver_thread.is_alive():
            driver_thread.join()
        problems = [p for p in (_stop(process, name) for name, process in processes.items()) if p]
        seen.wait_quiet()
        notifier.stop()  # stops the logger too: the log file is complete and closed
        recorder_bus.shutdown()
    if problems:
        raise BusError("; ".join(problems))
    write_json(driver.link.stats(), stats_paths["driver"])
    if learned is not None:
        learned[...] = read_learned(learned_path, cal)
    stats = {name: json.loads(path.read_text()) for name, path in stats_paths.items()}
    return stats, t0, ran_s


class EmbeddedRun:
    """Every peer in this process, in lockstep on a virtual bus."""

    interface, where, mode = "virtual", "in-process", "lockstep, one process"

    def __init__(self, channel=None):
        """On virtual ``channel`` (default: new)."""
        self.channel = channel

    def run(self, setup, cal, log_path, out_dir, **options) -> tuple:
        """:func:`run_embedded`, stats into ``out_dir``: (stats, 0, s run)."""
        stats, ran_s = run_embedded(setup, cal, log_path, channel=self.channel, **options)
        for name, peer_stats in stats.items():
            write_json(peer_stats, Path(out_dir) / f"{name}_stats.json")
        return stats, 0.0, ran_s


class ProcessRun:
    """Plant and ECU processes on ``interface``/``channel``, driven in real time."""

    mode = "plant and ECU processes"

    def __init__(self, interface, channel):
        self.interface, self.channel = interface, channel

    @property
    def where(self):
        """Bus channel as the metrics name it."""
        return self.channel

    def run(self, setup, cal, log_path, out_dir, stop=None, **options) -> tuple:
        """:func:`run_processes` until ``stop``: (stats, t0, s run)."""
        return run_processes(setup, cal, log_path, out_dir, interface=self.interface, channel=self.channel,
                             interrupt=stop, **options)


def bench_run(interface="virtual", channel=None):
    """EmbeddedRun for "virtual", else ProcessRun."""
    return EmbeddedRun(channel) if interface == "virtual" else ProcessRun(interface, channel)


def evaluate(setup, log_path, out_dir, stats, *, t0=None, meta=None) -> dict:
    """Bus log decoded into ``out_dir``'s run.csv and run.png: the metrics."""
    out_dir = Path(out_dir)
    frames = read_log(log_path)
    signal_map = setup.signal_map()
    columns, counts, order = decode_log(frames, signal_map, t0)
    ignored_in_log = counts.pop("ignored")
    if len(columns["t"]) < 2:
        raise BusError(f"{log_path}: fewer than two frames carrying p_ic in the log, nothing to evaluate")
    write_measured(out_dir / "run.csv", columns)
    ecu, plant = stats["ecu"], stats["plant"]
    response = step_response_metrics(columns["t"], columns["p_ref"], columns["p_ic"])
    steps = response.pop("steps")
    metrics = {
        **response,
        "deadline_misses": ecu["deadline_misses"],
        "latency_p50_ms": ecu["latency_p50_ms"],
        "latency_p99_ms": ecu["latency_p99_ms"],
        "frames_rejected": ecu["frames_rejected"] + plant["frames_rejected"],
        "jitter_p50_ms": ecu["jitter_p50_ms"],
        "jitter_p99_ms": ecu["jitter_p99_ms"],
        "failsafe_ticks": ecu["failsafe_ticks"],
        "frames_sent": ecu["link_sent"] + plant["link_sent"] + stats["driver"]["sent"],
        "frames_logged": len(frames),
        "frames_rejected_in_log": counts,
        "frames_ignored": ecu["frames_ignored"] + plant["frames_ignored"],
        "frames_ignored_in_log": ignored_in_log,
        "rows_merged_in_log": order["merged"],
        "rows_out_of_order_in_log": order["out_of_order"],
        **(meta or {}),
    }
    metrics["steps"] = steps
    plot_run(columns, out_dir / "run.png", title=f"{metrics.get('scenario', '')} on {metrics.get('interface', '')}")
    return metrics


def check_period(cal, duration_s) -> None:
    """CalibrationError if ``cal.Ts`` is under TICK_RESOLUTION_S or ticks exceed the step budget."""
    if not cal.Ts >= TICK_RESOLUTION_S:
        raise CalibrationError(f"{cal.source}: Ts = {cal.Ts:g} s is below the bench's tick resolution of "
                               f"{TICK_RESOLUTION_S:g} s")
    check_steps(duration_s / cal.Ts, "the ECU's ticks", cal.source)


def fresh_run_dir(out_dir) -> Path:
    """Create ``out_dir`` without a previous run's RUN_OUTPUTS."""
    out_dir = output_dir(out_dir)
    for pattern in RUN_OUTPUTS:
        for old in out_dir.glob(pattern):
            try:
                old.unlink()
            except OSError as exc:
                raise OutputError(f"{old}: cannot remove this file of an earlier run: {exc.strerror}") from None
    return out_dir


def run_bench(setup, out_dir, *, interface="virtual", channel=None, log_format="blf", xcp_ids=None, cal_out=None,
              learned=None, cal=None) -> dict:
    """Bench run into ``out_dir``: the metrics; ``cal`` None: ``setup.cal_path``; ``learned`` (%): final table.

    A signal ends the run: evaluated ``partial``, metrics.json last, then Interrupted.
    """
    if log_format not in LOG_FORMATS:
        raise BusError(f"log format {log_format!r}: use one of {', '.join(LOG_FORMATS)}")
    cal = cal or load_calibration(setup.cal_path)
    check_period(cal, setup.duration_s)
    runner = bench_run(interface, channel)
    out_dir = fresh_run_dir(out_dir)
    log_path = out_dir / f"bus.{log_format}"
    started = time.monotonic()
    interrupt = StopFlag()
    with stopping_on_signals(interrupt):
        with atomic_path(log_path) as temporary:
            stats, t0, ran_s = runner.run(setup, cal, temporary, out_dir, xcp_ids=xcp_ids, cal_out=cal_out,
                                          learned=learned, stop=interrupt)
        ran_to_end = interrupt.signum is None
        meta = {"interface": interface, "channel": runner.where, "mode": runner.mode,
                "scenario": Path(setup.scenario_path).name, "duration_s": setup.duration_s,
                "wall_time_s": time.monotonic() - started, "log": log_path.name, "ran_s": ran_s}
        try:
            metrics = evaluate(setup, log_path, out_dir, stats, t0=t0, meta=meta)
            if log_format == "mf4" and interrupt.signum is None:
                add_decoded_signals(log_path, setup.signal_map().dbc_path)
        except BusError as exc:
            if interrupt.signum is None:
                raise
            raise Interrupted(interrupt.signum, f"after {ran_s:.3g} s, log {log_path} written; {exc}") from None
        metrics["partial"] = interrupt.signum is not None  # a signal during the evaluation counts too
        write_json(metrics, out_dir / "metrics.json")  # last: metrics.json present means every other file is
    if interrupt.signum is not None:
        what = "partial run" if metrics["partial"] else "complete run (the signal came after its last file)"
        ran = f"{ran_s:.3g} of {setup.duration_s:g} s" + ("; the signal came during the evaluation" if ran_to_end else "")
        raise Interrupted(interrupt.signum, f"{what} ({ran}) written to {out_dir}/")
    return metrics
