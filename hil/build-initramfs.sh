#!/usr/bin/env bash
# Build the guest initramfs: busybox, the virtio/9p/CAN modules of KERNEL_ROOT in
# dependency order, and hil/guest-init as /init.  Usage: build-initramfs.sh KERNEL_ROOT OUT.cpio.gz
set -euo pipefail
HIL="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
kroot="$(cd "$1" && pwd)"
out="$2"
# Modules the guest needs; their dependencies are added from each module's modinfo.
WANTED=(virtio_pci 9pnet_virtio 9p can_raw vcan)

busybox=/bin/busybox  # Debian's busybox-static puts its static binary here
[ -x "$busybox" ] || { echo "build-initramfs: busybox-static is not installed" >&2; exit 1; }
for tool in cpio gzip; do
    command -v "$tool" >/dev/null || { echo "build-initramfs: $tool is not installed" >&2; exit 1; }
done

moddir="$(echo "$kroot"/lib/modules/*)"
[ -d "$moddir" ] || { echo "build-initramfs: no lib/modules under $kroot" >&2; exit 1; }

declare -A path_of=() loaded=()
while IFS= read -r ko; do
    name="$(basename "$ko" .ko)"
    path_of["${name//-/_}"]="$ko"
done < <(find "$moddir/kernel" -name '*.ko')

order=()
add_module() {  # depth-first: dependencies first, each module once
    local name="${1//-/_}" dep deps
    [ -n "${loaded[$name]:-}" ] && return 0
    local ko="${path_of[$name]:-}"
    [ -n "$ko" ] || { echo "build-initramfs: module $name not found in $moddir" >&2; exit 1; }
    deps="$(grep -a -o 'depends=[^[:cntrl:]]*' "$ko" | head -n1 | cut -d= -f2)"
    for dep in ${deps//,/ }; do add_module "$dep"; done
    loaded[$name]=1
    order+=("$name")
}
for m in "${WANTED[@]}"; do add_module "$m"; done

stage="$(mktemp -d)"
trap 'rm -rf "$stage"' EXIT
mkdir -p "$stage"/{bin,dev,proc,sys,newroot,modules}
cp "$busybox" "$stage/bin/busybox"
cp "$HIL/guest-init" "$stage/init"
chmod 755 "$stage/init"
for name in "${order[@]}"; do
    cp "${path_of[$name]}" "$stage/modules/$name.ko"
done
printf '%s\n' "${order[@]}" > "$stage/modules/order"

(cd "$stage" && find . -print0 | cpio --null -o -H newc --quiet) | gzip -1 > "$out.part"
mv "$out.part" "$out"
echo "build-initramfs: $out (modules: ${order[*]})"
