#!/usr/bin/env bash
# Bring up a virtual CAN interface on a Linux host whose kernel has CAN (needs root).
# Usage: sudo hil/setup-vcan.sh [NAME]   (default vcan0)
set -euo pipefail
name="${1:-vcan0}"
if [ "$(id -u)" -ne 0 ]; then
    echo "setup-vcan: needs root (sudo $0 $name)" >&2
    exit 1
fi
modprobe vcan 2>/dev/null || true  # vcan may also be built into the kernel
if ! ip link show "$name" >/dev/null 2>&1 && ! ip link add dev "$name" type vcan; then
    echo "setup-vcan: this kernel has no vcan; use hil/guest-run instead (docs/guest.md)" >&2
    exit 1
fi
ip link set up "$name"
ip -details link show "$name"
