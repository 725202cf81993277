"""Receiver-side frame checks: ID, DLC, E2E profile 2 CRC and counter, DBC signal ranges.

Frames whose ID is not one of the bus contract's messages (``known``: those a signal map names)
are other traffic: ignored and counted in ``ignored``, never rejected. A frame with a contract ID
that only looks like a contract frame is rejected: ``remote_frame``, or ``extended_id`` (a 29-bit
frame for an 11-bit DBC message, or the reverse). Error frames are bus events, counted in
``error_frames``. A rejected frame is counted under its reason and never handed on. Counter rule (profile 2 with
MaxDeltaCounter = 1): the first frame is accepted; the same counter again is a repeat, a step of
more than one is a jump; after a jump the counter is taken as the new reference, so the next
consecutive frame is accepted again.
"""

REASONS = ("remote_frame", "extended_id", "wrong_dlc", "bad_crc", "counter_repeat", "counter_jump", "out_of_range")


class FrameValidator:
    """Check frames addressed to one peer; ``rejected[reason]`` counts what was refused."""

    def __init__(self, codec, accept, known=None):
        """Accept the DBC messages named in ``accept``; other ``known`` frame IDs (default: the DBC's) pass silently."""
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
        """Return the number of frames rejected so far."""
        return sum(self.rejected.values())

    def _reject(self, reason):
        """Count one rejection under ``reason`` and return None."""
        self.rejected[reason] += 1
        self.last_reason = reason

    def check(self, msg):
        """Return (message name, decoded values) for a valid accepted frame, else None."""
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
