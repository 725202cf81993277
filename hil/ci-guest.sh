#!/usr/bin/env bash
# CI stage for the real vcan0: install the guest's packages, boot the QEMU guest and
# run hil/guest-stage.sh in it. Results land in hil/.cache/ci/ (or $1). Non-zero on any failure.
set -euo pipefail
HIL="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$HIL")"
PY="$REPO/.venv/bin/python"
OUT="${1:-$HIL/.cache/ci}"
STAGE_TIMEOUT_S=1200

start=$(date +%s)
[ -x "$PY" ] || { echo "ci-guest: no virtual environment at $PY (install the package first)" >&2; exit 1; }
timeout 600 bash "$HIL/install-guest-deps.sh"

rm -rf "$OUT"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
cd "$REPO"
status=0
"$HIL/guest-run" --timeout "$STAGE_TIMEOUT_S" --rw "$OUT" \
    -- bash "$HIL/guest-stage.sh" "$PY" "$OUT" || status=$?

echo "ci-guest: steps (name, exit code, seconds):"
cat "$OUT/steps.txt" 2>/dev/null || echo "  (the guest recorded no steps)"
echo "ci-guest: stage took $(( $(date +%s) - start )) s, exit $status"
exit "$status"
