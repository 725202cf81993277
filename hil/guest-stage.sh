#!/usr/bin/env bash
# Runs inside the vcan0 guest (see ci-guest.sh): the vcan tests, then the two-process bench
# on vcan0 recorded by candump as well (ci-guest.sh checks its files on the host afterwards), then
# the bus timing benchmark on vcan0 (bench/bus.py; its figures are printed, a missed target does
# not fail the stage).
# Each step is timed and recorded in OUT/steps.txt. Usage: guest-stage.sh PYTHON OUT SCENARIO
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

BUS_BENCH_SECONDS=10      # run time (s) per rate in the guest (60 s on a host): emulation makes a minute cost many
BUS_BENCH_TIMEOUT_S=600   # the stage's other steps and this one stay within ci-guest.sh's GUEST_TIMEOUT_S

bus_bench_on_vcan0() {  # bench/bus.py on vcan0 into OUT/bus-bench.json, its headline figures printed
    local rc=0
    timeout "$BUS_BENCH_TIMEOUT_S" "$PY" bench/bus.py --interface socketcan --channel vcan0 \
        --seconds "$BUS_BENCH_SECONDS" --flood-seconds 3 > "$OUT/bus-bench.json" || rc=$?
    if [ "$rc" -eq 124 ]; then  # a benchmark, not a check: too slow a guest gives no figures, not a failure
        echo "bus-bench: no figures, bench/bus.py took more than $BUS_BENCH_TIMEOUT_S s (guest too slow)"
        return 0
    fi
    [ "$rc" -eq 0 ] || return "$rc"
    "$PY" - "$OUT/bus-bench.json" <<'SUMMARY'
import json, sys
result = json.load(open(sys.argv[1]))
for rate in ("100Hz", "1kHz"):
    trip, tick = result[f"round_trip_{rate}"], result[f"tick_{rate}"]
    loop, bare = trip["ecu_plant_ecu"], trip["bare_ping_pong"]
    print(f"{rate}: round trip p50/p99/p99.9/max " + "/".join(f"{loop[f'latency_{p}_ms']:.3f}" for p in
          ("p50", "p99", "p99.9", "max")) + " ms, bare " + "/".join(f"{bare[f'latency_{p}_ms']:.3f}" for p in
          ("p50", "p99", "p99.9", "max")) + f" ms; jitter p50/p99/p99.9/max " + "/".join(
          f"{tick[f'jitter_{p}_ms']:.3f}" for p in ("p50", "p99", "p99.9", "max")) +
          f" ms; {tick['deadline_misses']} misses in {tick['ticks'] + tick['deadline_misses']} slots; "
          f"{tick['realtime']['rt_scheduler']}")
for name, target in result["targets"].items():
    print(f"  {name:32s} {target['value']:.4g} (target {target['limit']}): {'met' if target['met'] else 'MISSED'}")
SUMMARY
}

step vcan-tests env ECUBOOST_NO_WARMUP=1 "$PY" -m pytest -n 0 -p no:cacheprovider -p no:hypothesispytest --color=no -s -m vcan \
    --junitxml="$OUT/vcan-tests.xml" tests/test_vcan_interop.py tests/test_vcan_socketcan.py tests/test_vcan_hil.py
step bench bench_on_vcan0
step bus-bench bus_bench_on_vcan0
exit "$status"
