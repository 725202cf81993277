"""The XCP slave's address space: readable regions and one writable region whose writes are staged,
committed only when no element is half written (dropped if not continued, or after STAGE_TIMEOUT_S).
"""

ERR_CMD_SYNCH, ERR_CMD_BUSY, ERR_DAQ_ACTIVE, ERR_GENERIC = 0x00, 0x10, 0x11, 0x31
ERR_CMD_UNKNOWN, ERR_CMD_SYNTAX, ERR_OUT_OF_RANGE, ERR_WRITE_PROTECTED = 0x20, 0x21, 0x22, 0x23
ERR_ACCESS_DENIED, ERR_SEQUENCE, ERR_DAQ_CONFIG, ERR_MEMORY_OVERFLOW = 0x24, 0x29, 0x2A, 0x30

STAGE_TIMEOUT_S = 1.0
"""A half-written element older than this (s) is dropped: the T1 command timeout of the A2L."""


class XcpRefused(Exception):
    """A command the slave answers with an XCP error packet; ``code`` is the XCP error code."""

    def __init__(self, code, text=""):
        super().__init__(text or f"XCP error 0x{code:02X}")
        self.code = code


class Region:
    """``size`` bytes at ``base`` read by ``read(offset, n)``; writable per ``element`` (bytes) and ``writable``
    (element indices, None: all).
    """

    def __init__(self, name, base, size, read, *, element=None, writable=None):
        self.name, self.base, self.size, self.read, self.element = name, base, size, read, element
        self.writable = writable

    def holds(self, address, n) -> bool:
        """Tell whether [address, address + n) lies inside this region."""
        return self.base <= address and address + n <= self.base + self.size


class XcpMemory:
    """The slave's address space: read-only regions and one staged writable region."""

    def __init__(self, regions, writable, commit):
        """``writable``: a Region with ``element`` set; ``commit(image)`` raises XcpRefused to refuse."""
        self.regions = list(regions) + [writable]
        self.writable = writable
        self.commit = commit
        self._staged, self._touched, self._end, self._staged_at = None, set(), None, 0.0

    def region(self, address, n) -> Region:
        """Return the region holding [address, address + n), else ERR_ACCESS_DENIED."""
        for region in self.regions:
            if region.holds(address, n):
                return region
        raise XcpRefused(ERR_ACCESS_DENIED, f"no memory at 0x{address:08X}+{n}")

    def read(self, address, n) -> bytes:
        """Return ``n`` bytes at ``address`` (staged bytes where a write is pending)."""
        region = self.region(address, n)
        offset = address - region.base
        if region is self.writable and self._staged is not None:
            return bytes(self._staged[offset:offset + n])
        return region.read(offset, n)

    def expire(self, now) -> bool:
        """Drop a staged write untouched for STAGE_TIMEOUT_S at ``now`` (s); True if one was."""
        if self._staged is None or now - self._staged_at <= STAGE_TIMEOUT_S:
            return False
        self._drop()
        return True

    def _drop(self) -> None:
        """Forget the staged write."""
        self._staged, self._touched, self._end = None, set(), None

    def _check_writable(self, region, address, n) -> None:
        """Raise ERR_WRITE_PROTECTED unless all of [address, address + n) is writable."""
        offset, size = address - region.base, region.element
        if region is not self.writable or (region.writable is not None and not all(
                e in region.writable for e in range(offset // size, (offset + n - 1) // size + 1))):
            raise XcpRefused(ERR_WRITE_PROTECTED, f"0x{address:08X}+{n} is no calibration characteristic")

    def write(self, address, data, now=0.0, may_commit=True) -> tuple:
        """Stage ``data`` at ``address`` at ``now`` (s); return (committed, dropped an unfinished write).

        A write that would commit while ``may_commit`` is false is ERR_CMD_BUSY and stages nothing.
        """
        region = self.region(address, len(data))
        self._check_writable(region, address, len(data))
        dropped = self._staged is not None and address != self._end
        offset = address - region.base
        touched = (set() if dropped else self._touched) | set(range(offset, offset + len(data)))
        size = region.element
        whole = all(all(e * size + k in touched for k in range(size)) for e in {i // size for i in touched})
        if whole and not may_commit:
            raise XcpRefused(ERR_CMD_BUSY, "calibration commits of this tick used up; repeat the command")
        if dropped:
            self._drop()
        if self._staged is None:
            self._staged = bytearray(region.read(0, region.size))
        self._staged[offset:offset + len(data)] = data
        self._touched, self._staged_at, self._end = touched, now, address + len(data)
        if not whole:
            return False, dropped
        staged = bytes(self._staged)
        self._drop()
        if staged != region.read(0, region.size):
            self.commit(staged)
        return True, dropped
