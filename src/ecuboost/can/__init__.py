"""The CAN layer: the DBC contract, frame codec, E2E and range checks, the reconnecting link, bus-log decoding.

``database`` loads the DBC, ``codec`` encodes and decodes frames, ``validation`` checks received
ones, ``link`` is a peer's reconnecting python-can bus, ``log`` turns a BLF/ASC bus log into
measured data. Nothing here knows the plant or the controller.
"""
