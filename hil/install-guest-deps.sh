#!/usr/bin/env bash
# Install what the vcan0 guest needs (Debian packages, needs root) and build its
# kernel + initramfs under hil/.cache/. Idempotent: a second run only checks and rebuilds the initramfs.
set -euo pipefail
HIL="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CACHE="${HIL}/.cache"
mkdir -p "$CACHE"

need_pkgs=()
for pkg in qemu-system-x86 busybox-static cpio can-utils; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need_pkgs+=("$pkg")
done
if [ "${#need_pkgs[@]}" -gt 0 ] || [ ! -d "${CACHE}/kernel/boot" ]; then
    apt-get update -qq
fi
if [ "${#need_pkgs[@]}" -gt 0 ]; then
    echo "install-guest-deps: apt-get install ${need_pkgs[*]}"
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need_pkgs[@]}"
fi

# The guest kernel: the package linux-image-amd64 points at, unpacked (not installed).
if [ ! -d "${CACHE}/kernel/boot" ]; then
    kpkg="$(apt-cache depends linux-image-amd64 | awk '/Depends: linux-image-/ {print $2; exit}')"
    [ -n "$kpkg" ] || { echo "install-guest-deps: cannot resolve linux-image-amd64" >&2; exit 1; }
    tmp="$(mktemp -d "${CACHE}/dl.XXXXXX")"
    (cd "$tmp" && apt-get download -qq -o APT::Sandbox::User=root "$kpkg")
    rm -rf "${CACHE:?}/${kpkg}"
    dpkg -x "$tmp"/"${kpkg}"_*.deb "${CACHE}/${kpkg}"
    rm -rf "$tmp"
    ln -sfn "$kpkg" "${CACHE}/kernel"
fi

"${HIL}/build-initramfs.sh" "${CACHE}/kernel" "${CACHE}/initramfs.cpio.gz"
