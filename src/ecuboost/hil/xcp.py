"""XCP 1.x slave over CAN for the ECU peer: calibration memory and DAQ; no time stamps, no seed & key.
"""

import math
import struct
import time

from ecuboost.hil.xcpaddress import (
    ERR_CMD_BUSY, ERR_CMD_SYNCH, ERR_CMD_SYNTAX, ERR_CMD_UNKNOWN, ERR_DAQ_ACTIVE, ERR_DAQ_CONFIG, ERR_GENERIC,
    ERR_MEMORY_OVERFLOW, ERR_OUT_OF_RANGE, ERR_SEQUENCE, XcpRefused)

PID_RES, PID_ERR = 0xFF, 0xFE

CONNECT, DISCONNECT, GET_STATUS, SYNCH, GET_COMM_MODE_INFO, GET_ID = 0xFF, 0xFE, 0xFD, 0xFC, 0xFB, 0xFA
SET_MTA, UPLOAD, SHORT_UPLOAD, DOWNLOAD = 0xF6, 0xF5, 0xF4, 0xF0
SET_DAQ_PTR, WRITE_DAQ, SET_DAQ_LIST_MODE, GET_DAQ_LIST_MODE = 0xE2, 0xE1, 0xE0, 0xDF
START_STOP_DAQ_LIST, START_STOP_SYNCH, GET_DAQ_CLOCK = 0xDE, 0xDD, 0xDC
GET_DAQ_PROCESSOR_INFO, GET_DAQ_RESOLUTION_INFO, GET_DAQ_EVENT_INFO = 0xDA, 0xD9, 0xD7
FREE_DAQ, ALLOC_DAQ, ALLOC_ODT, ALLOC_ODT_ENTRY = 0xD6, 0xD5, 0xD4, 0xD3

MAX_CTO = 8
MAX_DTO = 8
RESOURCE_CAL_PAG, RESOURCE_DAQ = 0x01, 0x04
PROTOCOL_LAYER_VERSION, TRANSPORT_LAYER_VERSION = 1, 1
MAX_ODT_ENTRY_SIZE = MAX_DTO - 1
MAX_DAQ = 16
"""DAQ lists one ALLOC_DAQ may ask for."""
MAX_ODT_TOTAL = 0xFC
"""Absolute ODT numbers (PIDs 0x00 ... 0xFB) over all lists."""


class _DaqList:
    """Dynamic DAQ list: ODTs of (address, size), mode, event channel, prescaler."""

    def __init__(self):
        self.odts = []
        self.event = None
        self.prescaler = 1
        self.mode = 0
        self.selected = False
        self.running = False
        self.first_pid = 0
        self.count = 0


class XcpSlave:
    """XCP protocol layer of one slave."""

    def __init__(self, memory, identification, events, commit_budget_s=math.inf):
        """``identification``: GET_ID (address, length); ``events``: per channel (name address, length, cycle, unit);
        ``commit_budget_s``: DOWNLOAD time per tick.
        """
        self.memory = memory
        self.identification = identification
        self.events = list(events)
        self.connected = False
        self.mta = 0
        self.daq = []
        self._ptr = None
        self._odt_total = 0
        self.stats = {"commands": 0, "errors": 0, "handler_faults": 0, "dto_sent": 0, "daq_faults": 0,
                      "cal_commits": 0, "cal_refused": 0, "cal_discarded": 0, "cal_busy": 0}
        self._by_pid = self._handlers()
        self._now = 0.0
        self.commit_budget_s, self._spent_s = commit_budget_s, 0.0

    # -- dispatch -------------------------------------------------------------------------------

    def command(self, data: bytes, now=0.0) -> list:
        """Responses to one command packet received at ``now`` (s)."""
        self.stats["commands"] += 1
        self.expire(now)
        if not data:
            return []
        pid = data[0]
        if not self.connected and pid != CONNECT:
            return []
        self._now = now
        try:
            handler = self._by_pid.get(pid)
            if handler is None:
                raise XcpRefused(ERR_CMD_UNKNOWN)
            return handler(data)
        except XcpRefused as exc:
            code = exc.code
        except (IndexError, struct.error):
            code = ERR_CMD_SYNTAX
        except Exception:  # noqa: BLE001 - the bus must never reach the ECU's tick through a command
            self.stats["handler_faults"] += 1
            code = ERR_GENERIC
        self.stats["errors"] += 1
        return [bytes([PID_ERR, code])]

    def expire(self, now) -> None:
        """Drop a staged element older than STAGE_TIMEOUT_S."""
        self.stats["cal_discarded"] += self.memory.expire(now)

    def tick_started(self, now) -> None:
        """New tick at ``now`` (s): refill the DOWNLOAD budget."""
        self._spent_s = 0.0
        self.expire(now)

    def _handlers(self) -> dict:
        """PID -> handler."""
        return {
            CONNECT: self._connect, DISCONNECT: self._disconnect, GET_STATUS: self._get_status,
            SYNCH: self._synch, GET_COMM_MODE_INFO: self._get_comm_mode_info, GET_ID: self._get_id,
            SET_MTA: self._set_mta, UPLOAD: self._upload, SHORT_UPLOAD: self._short_upload,
            DOWNLOAD: self._download,
            GET_DAQ_PROCESSOR_INFO: self._get_daq_processor_info,
            GET_DAQ_RESOLUTION_INFO: self._get_daq_resolution_info, GET_DAQ_EVENT_INFO: self._get_daq_event_info,
            FREE_DAQ: self._free_daq, ALLOC_DAQ: self._alloc_daq, ALLOC_ODT: self._alloc_odt,
            ALLOC_ODT_ENTRY: self._alloc_odt_entry, SET_DAQ_PTR: self._set_daq_ptr, WRITE_DAQ: self._write_daq,
            SET_DAQ_LIST_MODE: self._set_daq_list_mode, GET_DAQ_LIST_MODE: self._get_daq_list_mode,
            START_STOP_DAQ_LIST: self._start_stop_daq_list, START_STOP_SYNCH: self._start_stop_synch,
            GET_DAQ_CLOCK: self._get_daq_clock,
        }

    @staticmethod
    def _ok(*fields) -> list:
        """Positive response: 0xFF then ``fields``."""
        return [bytes([PID_RES]) + b"".join(fields)]

    # -- standard commands ----------------------------------------------------------------------

    def _connect(self, data):
        """CAL/PAG, DAQ, Intel, byte granularity, slave block mode."""
        self.connected = True
        comm_mode_basic = 0x80 | 0x40  # OPTIONAL (GET_COMM_MODE_INFO), SLAVE_BLOCK_MODE; Intel, byte granularity
        return self._ok(bytes([RESOURCE_CAL_PAG | RESOURCE_DAQ, comm_mode_basic, MAX_CTO]),
                        struct.pack("<HBB", MAX_DTO, PROTOCOL_LAYER_VERSION, TRANSPORT_LAYER_VERSION))

    def _disconnect(self, data):
        """Stop DAQ, end the session."""
        self._stop_all()
        self.connected = False
        return self._ok()

    def _get_status(self, data):
        """Session status (DAQ running), nothing protected."""
        session = 0x40 if any(d.running for d in self.daq) else 0x00
        return self._ok(bytes([session, 0x00, 0x00]), struct.pack("<H", 0))

    def _synch(self, data):
        """Answered ERR_CMD_SYNCH, as the standard asks."""
        raise XcpRefused(ERR_CMD_SYNCH)

    def _get_comm_mode_info(self, data):
        """No master block mode, interleaving or queue; driver 1.0."""
        return self._ok(bytes([0x00, 0x00, 0x00, 0, 0, 0, 0x10]))

    def _get_id(self, data):
        """Identification text, uploaded from the MTA (mode 0)."""
        self.mta, length = self.identification
        return self._ok(bytes([0x00, 0x00, 0x00]), struct.pack("<I", length))

    def _set_mta(self, data):
        self.mta = struct.unpack_from("<I", data, 4)[0]
        return self._ok()

    def _read(self, address, n) -> bytes:
        return self.memory.read(address, n)

    def _upload(self, data):
        """n bytes from the MTA in ceil(n / 7) responses (slave block mode)."""
        n = data[1]
        if n == 0:
            raise XcpRefused(ERR_OUT_OF_RANGE)
        payload = self._read(self.mta, n)
        self.mta += n
        step = MAX_CTO - 1
        return [bytes([PID_RES]) + payload[i:i + step] for i in range(0, n, step)]

    def _short_upload(self, data):
        """Up to 7 bytes from the command's address."""
        n = data[1]
        if not 0 < n <= MAX_CTO - 1:
            raise XcpRefused(ERR_OUT_OF_RANGE)
        address = struct.unpack_from("<I", data, 4)[0]
        payload = self._read(address, n)
        self.mta = address + n
        return self._ok(payload)

    def _download(self, data):
        """Up to 6 bytes at the MTA (no master block mode)."""
        n = data[1]
        if not 0 < n <= MAX_CTO - 2:
            raise XcpRefused(ERR_OUT_OF_RANGE, "DOWNLOAD carries 1 to 6 bytes")
        if len(data) < 2 + n:
            raise XcpRefused(ERR_CMD_SYNTAX, f"DOWNLOAD of {n} bytes in a frame carrying {len(data) - 2}")
        return self._write(bytes(data[2:2 + n]))

    def _write(self, payload):
        """``payload`` at the MTA through the staged memory; the MTA advances."""
        address = self.mta
        started = time.perf_counter()
        try:
            committed, dropped = self.memory.write(address, payload, self._now, self._spent_s < self.commit_budget_s)
        except XcpRefused as exc:
            self.stats["cal_refused"] += exc.code == ERR_OUT_OF_RANGE
            self.stats["cal_busy"] += exc.code == ERR_CMD_BUSY
            if exc.code == ERR_OUT_OF_RANGE:  # validated, and refused: its time counts
                self._spent_s += time.perf_counter() - started
            if exc.code != ERR_CMD_BUSY:
                self.mta += len(payload)
            raise
        if committed:
            self._spent_s += time.perf_counter() - started
        self.mta += len(payload)
        self.stats["cal_commits"] += committed
        self.stats["cal_discarded"] += dropped
        return self._ok()

    # -- DAQ ------------------------------------------------------------------------------------

    def _get_daq_processor_info(self, data):
        """Dynamic config with prescaler, absolute ODT numbers."""
        properties = 0x01 | 0x02  # DAQ_CONFIG_TYPE dynamic, PRESCALER_SUPPORTED
        return self._ok(bytes([properties]), struct.pack("<HHB", MAX_DAQ, len(self.events), 0), bytes([0x00]))

    def _get_daq_resolution_info(self, data):
        """Byte granularity, entries up to 7 bytes, no time stamps."""
        return self._ok(bytes([1, MAX_ODT_ENTRY_SIZE, 1, 0, 0x00]), struct.pack("<H", 0))

    def _get_daq_event_info(self, data):
        """DAQ event, one list, name at the MTA, cycle and unit."""
        number = struct.unpack_from("<H", data, 2)[0]
        if number >= len(self.events):
            raise XcpRefused(ERR_OUT_OF_RANGE)
        address, length, cycle, unit = self.events[number]
        self.mta = address
        return self._ok(bytes([0x04, 0xFF, length, cycle, unit, 0]))

    def _configurable(self, daq=None) -> None:
        """ERR_DAQ_ACTIVE while ``daq`` (None: any list) runs."""
        if any(d.running for d in ([daq] if daq is not None else self.daq)):
            raise XcpRefused(ERR_DAQ_ACTIVE, "DAQ list running")

    def _free_daq(self, data):
        self._stop_all()
        self.daq = []
        self._ptr = None
        self._odt_total = 0
        return self._ok()

    def _daq_list(self, number) -> _DaqList:
        """DAQ list ``number`` or ERR_OUT_OF_RANGE."""
        if number >= len(self.daq):
            raise XcpRefused(ERR_OUT_OF_RANGE, f"no DAQ list {number}")
        return self.daq[number]

    def _alloc_daq(self, data):
        """n empty DAQ lists (after FREE_DAQ)."""
        self._configurable()
        if self.daq:
            raise XcpRefused(ERR_SEQUENCE, "ALLOC_DAQ after ALLOC_DAQ without FREE_DAQ")
        count = struct.unpack_from("<H", data, 2)[0]
        if count > MAX_DAQ:
            raise XcpRefused(ERR_MEMORY_OVERFLOW, f"at most {MAX_DAQ} DAQ lists")
        self.daq = [_DaqList() for _ in range(count)]
        return self._ok()

    def _alloc_odt(self, data):
        daq = self._daq_list(struct.unpack_from("<H", data, 2)[0])
        count = data[4]
        self._configurable()
        if daq.odts:
            raise XcpRefused(ERR_SEQUENCE, "ALLOC_ODT twice for one DAQ list")
        if self._odt_total + count > MAX_ODT_TOTAL:
            raise XcpRefused(ERR_MEMORY_OVERFLOW, "more ODTs than absolute ODT numbers")
        daq.odts = [[] for _ in range(count)]
        daq.first_pid = self._odt_total
        self._odt_total += count
        return self._ok()

    def _alloc_odt_entry(self, data):
        daq = self._daq_list(struct.unpack_from("<H", data, 2)[0])
        odt, count = data[4], data[5]
        self._configurable()
        if odt >= len(daq.odts):
            raise XcpRefused(ERR_OUT_OF_RANGE)
        if count > MAX_ODT_ENTRY_SIZE:
            raise XcpRefused(ERR_MEMORY_OVERFLOW, f"an ODT holds at most {MAX_ODT_ENTRY_SIZE} one-byte entries")
        daq.odts[odt] = [None] * count
        return self._ok()

    def _set_daq_ptr(self, data):
        """The ODT entry WRITE_DAQ fills next."""
        number, odt, entry = struct.unpack_from("<H", data, 2)[0], data[4], data[5]
        daq = self._daq_list(number)
        self._configurable(daq)
        if odt >= len(daq.odts) or entry >= len(daq.odts[odt]):
            raise XcpRefused(ERR_OUT_OF_RANGE)
        self._ptr = [daq, odt, entry]
        return self._ok()

    def _write_daq(self, data):
        """One ODT entry (size bytes at address); the pointer advances."""
        if self._ptr is None:
            raise XcpRefused(ERR_SEQUENCE, "WRITE_DAQ without SET_DAQ_PTR")
        daq, odt, entry = self._ptr
        self._configurable(daq)
        size, address = data[2], struct.unpack_from("<I", data, 4)[0]
        if entry >= len(daq.odts[odt]):
            raise XcpRefused(ERR_OUT_OF_RANGE, "ODT full")
        used = sum(e[1] for e in daq.odts[odt] if e is not None)
        if not 0 < size <= MAX_ODT_ENTRY_SIZE or used + size > MAX_DTO - 1:
            raise XcpRefused(ERR_OUT_OF_RANGE, "ODT entry too large")
        self._read(address, size)  # refuses addresses with no memory now, not at the first event
        daq.odts[odt][entry] = (address, size)
        self._ptr[2] += 1
        return self._ok()

    def _set_daq_list_mode(self, data):
        """Event channel and prescaler of one list."""
        mode = data[1]
        number, event = struct.unpack_from("<HH", data, 2)
        daq = self._daq_list(number)
        self._configurable(daq)
        if event >= len(self.events) or mode & 0x10 or mode & 0x02 or data[6] == 0:
            raise XcpRefused(ERR_OUT_OF_RANGE, "event, time stamp, STIM or prescaler not supported")
        daq.mode, daq.event, daq.prescaler = mode, event, data[6]
        return self._ok()

    def _get_daq_list_mode(self, data):
        """Mode, event channel, prescaler of one list."""
        daq = self._daq_list(struct.unpack_from("<H", data, 2)[0])
        status = (0x01 if daq.selected else 0) | (0x40 if daq.running else 0)
        return self._ok(bytes([status, 0, 0]), struct.pack("<H", daq.event or 0), bytes([daq.prescaler, 0]))

    def _start_stop_daq_list(self, data):
        """Stop (0), start (1) or select (2) one list."""
        mode, number = data[1], struct.unpack_from("<H", data, 2)[0]
        daq = self._daq_list(number)
        if mode > 2:
            raise XcpRefused(ERR_OUT_OF_RANGE)
        if mode != 0 and (daq.event is None or any(e is None for odt in daq.odts for e in odt)):
            raise XcpRefused(ERR_DAQ_CONFIG, "DAQ list not fully configured")
        daq.running = mode == 1
        daq.selected = mode == 2
        daq.count = 0
        return self._ok(bytes([daq.first_pid]))

    def _start_stop_synch(self, data):
        """Stop all (0), start selected (1), stop selected (2)."""
        mode = data[1]
        if mode == 0:
            self._stop_all()
        elif mode in (1, 2):
            for daq in self.daq:
                if daq.selected:
                    daq.running, daq.selected, daq.count = mode == 1, False, 0
        else:
            raise XcpRefused(ERR_OUT_OF_RANGE)
        return self._ok()

    def _get_daq_clock(self, data):
        """Zero: no DAQ clock (no time stamps)."""
        return self._ok(bytes([0, 0, 0]), struct.pack("<I", 0))

    def _stop_all(self) -> None:
        for daq in self.daq:
            daq.running = daq.selected = False

    def event(self, number) -> list:
        """DTOs of the lists on event channel ``number``; a failing list stops."""
        packets = []
        for daq in self.daq:
            if not daq.running or daq.event != number:
                continue
            daq.count += 1
            if daq.count % daq.prescaler:
                continue
            try:
                sampled = [bytes([daq.first_pid + k]) + b"".join(self._read(a, n) for a, n in odt)
                           for k, odt in enumerate(daq.odts)]
            except Exception:  # noqa: BLE001 - a DAQ list must never stop the tick
                daq.running = False
                self.stats["daq_faults"] += 1
                continue
            packets.extend(sampled)
        self.stats["dto_sent"] += len(packets)
        return packets
