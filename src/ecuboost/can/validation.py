"""Receiver-side frame checks: ID, DLC, E2E profile 2 CRC and counter, DBC ranges.

IDs outside ``known`` are ignored (counted), not rejected; remote or wrong-ID-format frames with a
contract ID are rejected. Counter (MaxDeltaCounter = 1): a repeat or a jump is rejected, and after
a jump the counter is the new reference.
"""

REASONS = ("remote_frame", "extended_id", "wrong_dlc", "bad_crc", "counter_repeat", "counter_jump", "out_of_range")


class FrameValidator:
    """Check frames for one peer; ``rejected[reason]`` counts refusals."""

    def __init__(self, codec, accept, known=None):
        """Accept messages ``accept``; other ``known`` IDs (default: the DBC's) pass silently."""
        self.codec = codec
        self.accept = {codec[name].frame_id for name in accept}
        self.known = frozenset(codec.by_id if known is None else known) | self.accept
        self.rejected = dict.fromkeys(REASONS, 0)
        self.ignored = 0
        self.error_frames = 0
        self.last_reason = None
        self._counters = {}

    @property
    def total_rejected(self) -> int:
        """Frames rejected so far."""
        return sum(self.rejected.values())

    def _reject(self, reason):
        """Count a rejection under ``reason``; None."""
        self.rejected[reason] += 1
        self.last_reason = reason

    def check(self, msg):
        """(message name, decoded values) of a valid accepted frame, else None."""
        if msg.is_error_frame:
            self.error_frames += 1
            return None
        if msg.arbitration_id not in self.known:
            self.ignored += 1
            return None
        if msg.is_remote_frame:
            return self._reject("remote_frame")
        codec = self.codec.by_id.get(msg.arbitration_id)
        if codec is not None and bool(msg.is_extended_id) != bool(codec.message.is_extended_frame):
            return self._reject("extended_id")
        if msg.arbitration_id not in self.accept:
            return None
        if msg.dlc != codec.length or len(msg.data) != codec.length:
            return self._reject("wrong_dlc")
        data = bytes(msg.data)
        if codec.e2e:
            if not codec.crc_ok(data):
                return self._reject("bad_crc")
            counter = data[1] & 0xF
            last = self._counters.get(codec.frame_id)
            if last is not None:
                delta = (counter - last) & 0xF
                if delta == 0:
                    return self._reject("counter_repeat")
                self._counters[codec.frame_id] = counter
                if delta > 1:
                    return self._reject("counter_jump")
            self._counters[codec.frame_id] = counter
        values = codec.decode(data)
        if codec.out_of_range(values) is not None:
            return self._reject("out_of_range")
        return codec.name, values
