"""A peer's python-can bus, reopened with back-off after bus errors; frames optionally logged."""

import logging
import time

import can

from ecuboost.errors import BusError

log = logging.getLogger(__name__)

BACKOFF_FIRST_S = 0.05
BACKOFF_MAX_S = 2.0


def open_bus(interface, channel, **kwargs) -> can.BusABC:
    """Open a python-can bus; BusError naming interface and channel on failure."""
    if interface == "udp_multicast":
        raise BusError("interface udp_multicast is refused: it sends to the LAN; use socketcan or virtual")
    try:
        return can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError) as exc:
        raise BusError(f"cannot open CAN bus interface={interface!r} channel={channel!r}: {exc}") from exc


class BusLink:
    """Bus from ``factory()`` whose send/recv survive bus errors by reconnecting."""

    def __init__(self, factory, logger=None, clock=time.monotonic):
        """Open now; ``logger`` (can.Listener) gets every frame sent or received."""
        self.factory = factory
        self.logger = logger
        self.clock = clock
        self.bus = factory()
        self.sent = 0
        self.received = 0
        self.send_failures = 0
        self.bus_errors = 0
        self.error_frames = 0
        self.reconnects = 0
        self._backoff_s = BACKOFF_FIRST_S
        self._retry_at = None

    @property
    def up(self) -> bool:
        """Whether the bus is open."""
        return self.bus is not None

    def _schedule_retry(self, what, exc) -> None:
        """Log ``what``; next reopen one back-off ahead, the back-off doubled."""
        log.warning("%s (%s); reopening in %.2f s", what, exc, self._backoff_s)
        self._retry_at = self.clock() + self._backoff_s
        self._backoff_s = min(2 * self._backoff_s, BACKOFF_MAX_S)

    def _fail(self, exc) -> None:
        """Record a bus error, close, schedule a reconnect."""
        self.bus_errors += 1
        try:
            self.bus.shutdown()
        except (can.CanError, OSError):
            pass
        self.bus = None
        self._schedule_retry("CAN bus error", exc)

    def _try_reconnect(self) -> None:
        """Reopen if down and the back-off passed."""
        if self.bus is not None or self.clock() < self._retry_at:
            return
        try:
            self.bus = self.factory()
        except BusError as exc:
            self._schedule_retry("CAN bus reopen failed", exc)
            return
        self.reconnects += 1
        self._backoff_s = BACKOFF_FIRST_S
        log.warning("CAN bus reconnected")

    def send(self, msg: can.Message) -> bool:
        """Send ``msg``; False (counted) if down or failed."""
        self._try_reconnect()
        if self.bus is None:
            self.send_failures += 1
            return False
        try:
            self.bus.send(msg)
        except (can.CanError, OSError) as exc:
            self.send_failures += 1
            self._fail(exc)
            return False
        self.sent += 1
        if self.logger is not None:
            self.logger.on_message_received(msg)
        return True

    def recv(self, timeout_s):
        """Next frame within ``timeout_s`` (s) or None; error frames counted and returned."""
        self._try_reconnect()
        if self.bus is None:
            time.sleep(max(0.0, min(timeout_s, self._retry_at - self.clock())))
            return None
        try:
            msg = self.bus.recv(timeout=max(0.0, timeout_s))
        except (can.CanError, OSError) as exc:
            self._fail(exc)
            return None
        if msg is None:
            return None
        self.received += 1
        if msg.is_error_frame:
            self.error_frames += 1
            log.warning("CAN error frame received: %s", msg)
        if self.logger is not None:
            self.logger.on_message_received(msg)
        return msg

    def __enter__(self):
        """Context manager; closed (log flushed) on exit."""
        return self

    def __exit__(self, *exc_info):
        """Close; exceptions propagate."""
        self.close()

    def close(self) -> None:
        """Close the bus and stop the logger (log flushed); safe to call twice."""
        if self.bus is not None:
            self.bus.shutdown()
            self.bus = None
        if self.logger is not None:
            self.logger.stop()
            self.logger = None

    def stats(self) -> dict:
        """Counters: sent, received, failures, bus errors, reconnects."""
        return {"sent": self.sent, "received": self.received, "send_failures": self.send_failures,
                "bus_errors": self.bus_errors, "error_frames": self.error_frames, "reconnects": self.reconnects}
