#!/usr/bin/env bash
# CI stage for the real vcan0: install the guest's packages, run the bench scenario on the
# virtual bus on the host (the baseline; it also fills the numba cache the guest loads),
# boot the QEMU guest and run hil/guest-stage.sh in it, then check the guest's bench run on the
# host (hil/check_bench.py reads only files; the emulated guest takes ten times as long). Results
# land in hil/.cache/ci/ (or $1). Exits non-zero on any failure; every part is bounded by a timeout.
set -euo pipefail
HIL="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(dirname "$HIL")"
PY="$REPO/.venv/bin/python"
OUT="${1:-$HIL/.cache/ci}"
SCENARIO=bench_short
GUEST_TIMEOUT_S=2400

start=$(date +%s)
[ -x "$PY" ] || { echo "ci-guest: no virtual environment at $PY (install the package first)" >&2; exit 1; }
timeout 600 bash "$HIL/install-guest-deps.sh"

rm -rf "$OUT"
mkdir -p "$OUT" "$HIL/.cache/numba" "$HIL/.cache/matplotlib"
OUT="$(cd "$OUT" && pwd)"
cd "$REPO"

# Host and guest share these, so the guest loads compiled code and the font cache instead of building them.
export NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR="$HIL/.cache/numba" MPLCONFIGDIR="$HIL/.cache/matplotlib"
echo "== baseline: ecuboost bench --scenario $SCENARIO --interface virtual (host)"
timeout 600 "$PY" -m ecuboost bench --scenario "$SCENARIO" --interface virtual -o "$OUT/baseline"
for peer in plant ecu; do  # compiles what only the stand-alone peers call from Python
    timeout 300 "$PY" -m ecuboost "$peer" --interface virtual --channel ci-warmup --duration 0.5 > /dev/null
done

status=0
"$HIL/guest-run" --timeout "$GUEST_TIMEOUT_S" \
    --rw "$OUT" --rw "$NUMBA_CACHE_DIR" --rw "$MPLCONFIGDIR" \
    --env NUMBA_CPU_NAME=generic --env NUMBA_CACHE_DIR="$NUMBA_CACHE_DIR" --env MPLCONFIGDIR="$MPLCONFIGDIR" \
    -- bash "$HIL/guest-stage.sh" "$PY" "$OUT" "$SCENARIO" || status=$?

if grep -Eq '^ +bench +0 ' "$OUT/steps.txt" 2>/dev/null; then  # the bench ran on vcan0: its files are there
    t0=$(date +%s.%N)
    rc=0
    timeout 300 "$PY" "$HIL/check_bench.py" "$OUT/bench" --baseline "$OUT/baseline" \
        --candump "$OUT/bench/candump.log" || rc=$?
    printf '  %-12s %3d %6.1f\n' "check" "$rc" "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')" \
        >> "$OUT/steps.txt"
    [ "$rc" -eq 0 ] || status=1
fi

echo "ci-guest: steps (name, exit code, seconds):"
cat "$OUT/steps.txt" 2>/dev/null || echo "  (the guest recorded no steps)"
echo "ci-guest: stage took $(( $(date +%s) - start )) s, exit $status"
exit "$status"
