#!/usr/bin/env bash
# Runs inside the vcan0 guest (see ci-guest.sh): the vcan tests, then the two-process bench
# on vcan0 recorded by candump as well, then hil/check_bench.py. Each step is timed and
# recorded in OUT/steps.txt. Usage: guest-stage.sh PYTHON OUT SCENARIO
set -uo pipefail
HIL="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="$1"
OUT="$2"
SCENARIO="$3"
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
    return "$rc"
}

bench_on_vcan0() {  # the bench on vcan0, with candump -L recording the same bus
    mkdir -p "$OUT/bench"
    stdbuf -oL candump -L vcan0 > "$OUT/bench/candump.log" &
    local dump=$! rc
    "$PY" -m ecuboost bench --scenario "$SCENARIO" --interface socketcan --channel vcan0 -o "$OUT/bench"
    rc=$?
    kill -INT "$dump"
    wait "$dump"
    return "$rc"
}

step vcan-tests "$PY" -m pytest -p no:cacheprovider -p no:hypothesispytest --color=no -s -m vcan \
    --junitxml="$OUT/vcan-tests.xml" tests/test_vcan_interop.py tests/test_vcan_socketcan.py tests/test_vcan_hil.py
if step bench bench_on_vcan0; then
    step check "$PY" "$HIL/check_bench.py" "$OUT/bench" --baseline "$OUT/baseline" \
        --candump "$OUT/bench/candump.log"
fi
exit "$status"
