#!/usr/bin/env bash
# Runs inside the vcan0 guest (see ci-guest.sh): the vcan tests, each step timed and
# recorded in OUT/steps.txt. Usage: guest-stage.sh PYTHON OUT
set -uo pipefail
PY="$1"
OUT="$2"
status=0

step() {  # step NAME COMMAND...: run, time, record; a failure fails the stage
    local name="$1" t0 rc
    shift
    echo "== $name: $*"
    t0=$(date +%s.%N)
    "$@"
    rc=$?
    printf '  %-12s %3d %6.1f\n' "$name" "$rc" "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')" >> "$OUT/steps.txt"
    [ "$rc" -eq 0 ] || status=1
}

step vcan-tests "$PY" -m pytest -p no:cacheprovider -p no:hypothesispytest --color=no -m vcan \
    --junitxml="$OUT/vcan-tests.xml" tests/test_vcan_interop.py tests/test_vcan_socketcan.py

exit "$status"
