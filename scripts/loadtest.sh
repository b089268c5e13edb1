#!/usr/bin/env bash
# Load test of the request path, over loopback only, bounded in time.
#
# Builds the release binary, starts `carcass serve` on a free loopback port with a
# temporary data directory, stores the Brewer tire, times the first (uncached)
# inflation request, then drives /healthz and the cached inflation summary with wrk
# (32 connections, 2 threads, DURATION seconds each) and prints throughput, latency
# percentiles and the ratio between the two. Exits non-zero when a target is missed.
#
#   scripts/loadtest.sh            # 10 s per run
#   DURATION=5 scripts/loadtest.sh
#   CARCASS_BIN=path/to/carcass scripts/loadtest.sh   # skip the build
#   SERVE_ARGS="--report-cache-mib 0" scripts/loadtest.sh  # extra `serve` flags
set -euo pipefail
cd "$(dirname "$0")/.."

DURATION="${DURATION:-10}"
CONNECTIONS="${CONNECTIONS:-32}"
THREADS="${THREADS:-2}"
# Targets (issue: the service layer).
MIN_RPS=10000
MAX_P50_MS=1
MIN_RATIO=0.25
MAX_FIRST_MS=100

if ! command -v wrk >/dev/null 2>&1; then
  echo "== installing wrk"
  apt-get install -y -qq wrk >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq wrk >/dev/null; }
fi
command -v curl >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq curl >/dev/null; }

if [[ -z "${CARCASS_BIN:-}" ]]; then
  echo "== building the release binary"
  cargo build --release --locked --quiet
  CARCASS_BIN="${CARGO_TARGET_DIR:-target}/release/carcass"
fi

DATA="$(mktemp -d -t carcass-loadtest.XXXXXX)"
LOG="$DATA/server.log"
SERVER_PID=""
cleanup() {
  if [[ -n "$SERVER_PID" ]] && kill -0 "$SERVER_PID" 2>/dev/null; then
    kill -TERM "$SERVER_PID" 2>/dev/null || true
    wait "$SERVER_PID" 2>/dev/null || true
  fi
  rm -rf "$DATA"
}
trap cleanup EXIT

# Per-request logs off (they would measure the terminal); the start-up line on.
RUST_LOG="warn,carcass::service::app=info" "$CARCASS_BIN" serve --bind 127.0.0.1:0 --data-dir "$DATA" ${SERVE_ARGS:-} >"$LOG" 2>&1 &
SERVER_PID=$!
ADDR=""
for _ in $(seq 1 100); do
  ADDR="$(grep -o 'addr=127\.0\.0\.1:[0-9]*' "$LOG" | head -1 | cut -d= -f2 || true)"
  [[ -n "$ADDR" ]] && break
  kill -0 "$SERVER_PID" 2>/dev/null || { cat "$LOG"; echo "the server did not start" >&2; exit 1; }
  sleep 0.1
done
[[ -n "$ADDR" ]] || { cat "$LOG"; echo "the server did not report its address" >&2; exit 1; }
BASE="http://$ADDR"
echo "== server on $BASE (pid $SERVER_PID), $(nproc) cores shared with the load generator"

ID="$(curl -sf -X POST -H 'content-type: application/json' --data-binary @cases/brewer-32x8.8.json "$BASE/v1/tires" | sed -n 's/.*"id":"\([0-9a-f]*\)".*/\1/p')"
[[ -n "$ID" ]] || { echo "could not store the Brewer tire" >&2; exit 1; }
INFLATION="$BASE/v1/tires/$ID/inflation?pressure=95&detail=summary"

FIRST_S="$(curl -sf -o /dev/null -w '%{time_total}' "$INFLATION")"
FIRST_MS="$(awk -v s="$FIRST_S" 'BEGIN { printf "%.1f", s * 1000 }')"
CACHE="$(curl -sf -o /dev/null -D - "$INFLATION" | tr -d '\r' | awk -F': ' 'tolower($1) == "x-carcass-cache" { print $2 }')"
echo "== first (uncached) inflation of the Brewer tire at 61x180: ${FIRST_MS} ms; the next one: cache ${CACHE}"

echo "== warm-up"
wrk -t"$THREADS" -c"$CONNECTIONS" -d2s "$INFLATION" >/dev/null
wrk -t"$THREADS" -c"$CONNECTIONS" -d2s "$BASE/healthz" >/dev/null

run() { # name url -> prints wrk's report, stores it in $DATA/name.txt
  echo "== $1: wrk -t$THREADS -c$CONNECTIONS -d${DURATION}s --latency $2"
  wrk -t"$THREADS" -c"$CONNECTIONS" -d"${DURATION}s" --latency "$2" | tee "$DATA/$1.txt"
}
run healthz "$BASE/healthz"
run inflation "$INFLATION"

rps() { awk '/^Requests\/sec:/ { print $2 }' "$DATA/$1.txt"; }
pct() { # file percentile -> milliseconds
  awk -v p="$2%" '$1 == p {
    v = $2; unit = v; gsub(/[0-9.]/, "", unit); gsub(/[a-z]/, "", v)
    if (unit == "us") v /= 1000; else if (unit == "s") v *= 1000; else if (unit == "m") v *= 60000
    printf "%.3f", v }' "$DATA/$1.txt"
}
errors() { # non-2xx responses plus socket errors
  awk '/Non-2xx or 3xx responses:/ { n += $NF }
       /Socket errors:/ { for (i = 3; i <= NF; i += 2) { gsub(/,/, "", $(i+1)); n += $(i+1) } }
       END { print n + 0 }' "$DATA/$1.txt"
}

H_RPS="$(rps healthz)"; I_RPS="$(rps inflation)"
RATIO="$(awk -v a="$I_RPS" -v b="$H_RPS" 'BEGIN { printf "%.2f", a / b }')"
printf '\n== summary (%s connections, %s threads, %s s each)\n' "$CONNECTIONS" "$THREADS" "$DURATION"
printf '%-30s %12s %9s %9s %9s %7s\n' route requests/s p50_ms p90_ms p99_ms errors
for n in healthz inflation; do
  printf '%-30s %12s %9s %9s %9s %7s\n' "$n" "$(rps $n)" "$(pct $n 50)" "$(pct $n 90)" "$(pct $n 99)" "$(errors $n)"
done
printf 'inflation / healthz throughput: %s\n' "$RATIO"
printf 'first uncached inflation:       %s ms\n' "$FIRST_MS"

FAIL=0
check() { # description condition
  if awk "BEGIN { exit !($2) }"; then echo "PASS  $1"; else echo "FAIL  $1"; FAIL=1; fi
}
echo
check "cached inflation >= $MIN_RPS requests/s ($I_RPS)" "$I_RPS >= $MIN_RPS"
check "cached inflation p50 < $MAX_P50_MS ms ($(pct inflation 50) ms)" "$(pct inflation 50) < $MAX_P50_MS"
check "no errors ($(errors inflation) and $(errors healthz))" "$(errors inflation) + $(errors healthz) == 0"
check "inflation >= $MIN_RATIO of /healthz throughput ($RATIO)" "$RATIO >= $MIN_RATIO"
check "first uncached request < $MAX_FIRST_MS ms ($FIRST_MS ms)" "$FIRST_MS < $MAX_FIRST_MS"
[[ "$CACHE" == "hit" ]] || { echo "FAIL  the second request was not a cache hit ($CACHE)"; FAIL=1; }
exit "$FAIL"
