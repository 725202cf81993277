"""A small MegaLogViewer MLVLG writer (v1 and v2) for tests, written from the format description with struct.

Big-endian header (magic, version, time stamp, data-info offset, first-block offset, record
length, field count), 55-byte (v1) or 89-byte (v2) field descriptors, record blocks (type 0,
counter, 10 µs time stamp, the record, checksum = sum of the record bytes mod 256) and marker
blocks (type 1, counter, time stamp, 50-byte message).
"""

import struct

FORMATS = {0: "B", 1: "b", 2: "H", 3: "h", 4: "I", 5: "i", 6: "q", 7: "f", 10: "B", 11: "H", 12: "I"}
"""Field type code -> struct format of its raw value."""


def descriptor(version, kind, name, units, scale=1.0, transform=0.0, digits=2, category="test"):
    """The field descriptor bytes of one field (55 bytes in v1, 89 in v2)."""
    body = struct.pack(">B34s10sBffb", kind, name.encode("latin-1"), units.encode("latin-1"), 0, scale, transform,
                       digits)
    return body + (struct.pack(">34s", category.encode()) if version == 2 else b"")


def record_block(counter, stamp, kinds, values):
    """One record block: header, the raw ``values`` packed per ``kinds``, the checksum byte."""
    record = b"".join(struct.pack(">" + FORMATS[k], v) for k, v in zip(kinds, values))
    return struct.pack(">BBH", 0, counter & 0xFF, stamp & 0xFFFF) + record + bytes([sum(record) & 0xFF])


def marker_block(counter, stamp, message):
    """One marker block: header and a 50-byte NUL-padded message."""
    return struct.pack(">BBH50s", 1, counter & 0xFF, stamp & 0xFFFF, message.encode())


def mlg_bytes(version, fields, rows, stamps, markers=None, info=b"written by the test writer\0"):
    """The bytes of an MLVLG file of ``fields`` (kind, name, units, scale, transform), raw ``rows``, ``stamps``, ``markers`` {row: text}."""
    kinds = [f[0] for f in fields]
    record_length = sum(struct.calcsize(">" + FORMATS[k]) for k in kinds)
    descriptors = b"".join(descriptor(version, *f) for f in fields)
    head_size = 22 if version == 1 else 24
    info_offset = head_size + len(descriptors)
    first_block = info_offset + len(info)
    if version == 1:
        head = struct.pack(">6shIHIHH", b"MLVLG\0", 1, 1700000000, info_offset, first_block, record_length,
                           len(fields))
    else:
        head = struct.pack(">6shIIIHH", b"MLVLG\0", 2, 1700000000, info_offset, first_block, record_length,
                           len(fields))
    blocks, counter = [], 0
    for index, (row, stamp) in enumerate(zip(rows, stamps)):
        if markers and index in markers:
            blocks.append(marker_block(counter, stamp, markers[index]))
            counter += 1
        blocks.append(record_block(counter, stamp, kinds, row))
        counter += 1
    return head + descriptors + info + b"".join(blocks)
