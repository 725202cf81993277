"""CAN layer: DBC contract, codec, E2E and range checks, reconnecting link, bus logs; no plant or controller."""
