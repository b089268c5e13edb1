#!/usr/bin/env bash
# Load test of the request path, over loopback only, bounded in time.
#
# Builds the release binary, starts `carcass serve` on a free loopback port with a
# temporary data directory and stores the Brewer tire. Then, DURATION seconds per wrk
# run (2 threads), and prints throughput, latency percentiles and the checks:
# - inflation: times the first (uncached) inflation request, then drives /healthz
#   and the cached inflation summary (32 connections) and compares the two;
# - axle: times the first (uncached) axle-force request at 61 x 180 (3000 lbf at
#   95 psi: the prepared contact is built), then drives the axle force at that
#   cached pressure (8 connections) twice: the same request, answered from the
#   rendered-report cache, and requests whose load differs every time (2900 to
#   3100 lbf, no load asked twice in the whole test), so that each one runs the
#   contact solve and the report; the p50 target (10 ms) is on the second. Last,
#   the solved requests over one connection: their latency without a queue.
# - nonlinear (only when asked for, MODE=nonlinear): the nonlinear model's axle
#   force at 61 x 180, 95 psi. The first request queues the job that builds the
#   nonlinear road (202); the script waits for it and times it, then drives loads
#   that differ every time over one connection (the p50 target, 150 ms, is there).
# Exits non-zero when a target is missed.
#
#   scripts/loadtest.sh            # both, 10 s per run
#   MODE=axle DURATION=5 scripts/loadtest.sh   # one part: inflation or axle
#   MODE=nonlinear DURATION=30 scripts/loadtest.sh   # the nonlinear axle force
#   CARCASS_BIN=path/to/carcass scripts/loadtest.sh   # skip the build
#   SERVE_ARGS="--report-cache-mib 0" scripts/loadtest.sh  # extra `serve` flags
set -euo pipefail
cd "$(dirname "$0")/.."

MODE="${MODE:-all}"
DURATION="${DURATION:-10}"
CONNECTIONS="${CONNECTIONS:-32}"
AXLE_CONNECTIONS="${AXLE_CONNECTIONS:-8}"
THREADS="${THREADS:-2}"
# Targets (issues: the service layer; the loaded tire).
MIN_RPS=10000
MAX_P50_MS=1
MIN_RATIO=0.25
MAX_FIRST_MS=100
MAX_AXLE_P50_MS=10
MAX_NONLINEAR_P50_MS=150
case "$MODE" in all|inflation|axle|nonlinear) ;; *) echo "MODE must be all, inflation, axle or nonlinear, got $MODE" >&2; exit 2 ;; esac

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
AXLE="$BASE/v1/tires/$ID/axle-force?pressure=95&vertical_load=3000"

ms() { awk -v s="$1" 'BEGIN { printf "%.1f", s * 1000 }'; }
header() { # url name -> the response header's value
  curl -sf -o /dev/null -D - "$1" | tr -d '\r' | awk -F': ' -v h="$2" 'tolower($1) == h { print $2 }'
}
metric() { # name [label text] -> its value, summed over the label sets that contain the text
  curl -sf "$BASE/metrics" | awk -v m="$1" -v l="${2:-}" '($1 == m || index($1, m "{") == 1) && index($1, l) { n += $NF } END { print n + 0 }'
}
stage_ms() { # stage -> the server's mean time of that solver stage on the request path since `mark`, ms
  local sum count
  sum="$(metric carcass_solve_duration_seconds_sum "stage=\"$1\"")"
  count="$(metric carcass_solve_duration_seconds_count "stage=\"$1\"")"
  awk -v s="$sum" -v c="$count" -v s0="${MARK_SUM[$1]}" -v c0="${MARK_COUNT[$1]}" 'BEGIN { printf "%.3f", (c > c0 ? 1000 * (s - s0) / (c - c0) : 0) }'
}
declare -A MARK_SUM MARK_COUNT
mark() { # stages -> remembers their sums and counts
  for st in "$@"; do
    MARK_SUM[$st]="$(metric carcass_solve_duration_seconds_sum "stage=\"$st\"")"
    MARK_COUNT[$st]="$(metric carcass_solve_duration_seconds_count "stage=\"$st\"")"
  done
}
run() { # name connections [wrk options] url [-- script args] -> prints wrk's report, stores it in $DATA/name.txt
  local name="$1" conns="$2"; shift 2
  local threads=$(( THREADS < conns ? THREADS : conns ))
  echo "== $name: wrk -t$threads -c$conns -d${DURATION}s --latency $*"
  wrk -t"$threads" -c"$conns" -d"${DURATION}s" --latency "$@" | tee "$DATA/$name.txt"
}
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
FAIL=0
check() { # description condition
  if awk "BEGIN { exit !($2) }"; then echo "PASS  $1"; else echo "FAIL  $1"; FAIL=1; fi
}
ROWS=()

if [[ "$MODE" == all || "$MODE" == inflation ]]; then
  FIRST_MS="$(ms "$(curl -sf -o /dev/null -w '%{time_total}' "$INFLATION")")"
  CACHE="$(header "$INFLATION" x-carcass-cache)"
  echo "== first (uncached) inflation of the Brewer tire at 61x180: ${FIRST_MS} ms; the next one: cache ${CACHE}"
  echo "== warm-up"
  wrk -t"$THREADS" -c"$CONNECTIONS" -d2s "$INFLATION" >/dev/null
  wrk -t"$THREADS" -c"$CONNECTIONS" -d2s "$BASE/healthz" >/dev/null
  run healthz "$CONNECTIONS" "$BASE/healthz"
  run inflation "$CONNECTIONS" "$INFLATION"
  ROWS+=(healthz inflation)
fi

if [[ "$MODE" == all || "$MODE" == axle || "$MODE" == nonlinear ]]; then
  # Each thread asks for its own loads, each load once: no answer is in the report cache.
  cat >"$DATA/vary-load.lua" <<'LUA'
local threads = 0
function setup(thread)
  thread:set("id", threads)
  threads = threads + 1
end
function init(args)
  n = 0
  -- The run's own thousandths (args[1] = 1, 2, ...): never a load of another run,
  -- nor the 3000 of the cached one.
  run = tonumber(args[1])
  base = (string.gsub(wrk.path, "vertical_load=[^&]*", "vertical_load="))
end
function request()
  n = n + 1
  local load = 2900 + 0.01 * ((n * 2 + id) % 20000) + 0.001 * run
  return wrk.format("GET", base .. string.format("%.3f", load))
end
LUA
fi

if [[ "$MODE" == all || "$MODE" == axle ]]; then
  FIRST_AXLE_MS="$(ms "$(curl -sf -o /dev/null -w '%{time_total}' "$AXLE")")"
  AXLE_CACHE="$(header "$AXLE" x-carcass-cache)"
  echo "== first (uncached) axle force of the Brewer tire at 61x180, 3000 lbf at 95 psi: ${FIRST_AXLE_MS} ms (prepared contact built); the next one: cache ${AXLE_CACHE}"
  echo "== warm-up"
  wrk -t"$THREADS" -c"$AXLE_CONNECTIONS" -d2s "$AXLE" >/dev/null
  run axle-report-cached "$AXLE_CONNECTIONS" "$AXLE"
  REPORT_HITS_BEFORE="$(metric carcass_report_cache_hits_total)"
  mark contact_solve report
  run axle-solved "$AXLE_CONNECTIONS" -s "$DATA/vary-load.lua" "$AXLE" -- 1
  SOLVE_MS="$(stage_ms contact_solve)"; REPORT_MS="$(stage_ms report)"
  # One connection: the latency of a solved request without a queue in front of it.
  mark contact_solve
  run axle-solved-1conn 1 -s "$DATA/vary-load.lua" "$AXLE" -- 2
  SOLVE_1_MS="$(stage_ms contact_solve)"
  REPORT_HITS_DURING="$(awk -v a="$(metric carcass_report_cache_hits_total)" -v b="$REPORT_HITS_BEFORE" 'BEGIN { print a - b }')"
  CONTACT_BUILDS="$(metric carcass_contact_cache_misses_total)"
  ROWS+=(axle-report-cached axle-solved axle-solved-1conn)
fi

if [[ "$MODE" == nonlinear ]]; then
  NONLINEAR="$BASE/v1/tires/$ID/axle-force?pressure=95&model=nonlinear&vertical_load=3000"
  START="$(date +%s.%N)"
  LOCATION="$(curl -s -o /dev/null -D - "$NONLINEAR" | tr -d '\r' | awk -F': ' 'tolower($1) == "location" { print $2 }')"
  [[ -n "$LOCATION" ]] || { echo "the first nonlinear request did not queue a job" >&2; exit 1; }
  STATE=""
  for _ in $(seq 1 1200); do
    STATE="$(curl -sf "$BASE$LOCATION" | sed -n 's/.*"state":"\([a-z]*\)".*/\1/p')"
    [[ "$STATE" == queued || "$STATE" == running ]] || break
    sleep 0.5
  done
  BUILD_S="$(awk -v a="$START" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')"
  echo "== the nonlinear road's job ($LOCATION): $STATE after $BUILD_S s"
  [[ "$STATE" == succeeded ]] || { echo "the nonlinear road's job did not succeed" >&2; exit 1; }
  mark nonlinear_solve
  run nonlinear-solved-1conn 1 -s "$DATA/vary-load.lua" "$NONLINEAR" -- 3
  NONLINEAR_SOLVE_MS="$(stage_ms nonlinear_solve)"
  ROWS+=(nonlinear-solved-1conn)
fi

printf '\n== summary (%s s each, %s threads; connections: inflation %s, axle %s)\n' "$DURATION" "$THREADS" "$CONNECTIONS" "$AXLE_CONNECTIONS"
printf '%-30s %12s %9s %9s %9s %7s\n' route requests/s p50_ms p90_ms p99_ms errors
for n in "${ROWS[@]}"; do
  printf '%-30s %12s %9s %9s %9s %7s\n' "$n" "$(rps "$n")" "$(pct "$n" 50)" "$(pct "$n" 90)" "$(pct "$n" 99)" "$(errors "$n")"
done
echo
if [[ "$MODE" == all || "$MODE" == inflation ]]; then
  H_RPS="$(rps healthz)"; I_RPS="$(rps inflation)"
  RATIO="$(awk -v a="$I_RPS" -v b="$H_RPS" 'BEGIN { printf "%.2f", a / b }')"
  printf 'inflation / healthz throughput: %s\n' "$RATIO"
  printf 'first uncached inflation:       %s ms\n' "$FIRST_MS"
  check "cached inflation >= $MIN_RPS requests/s ($I_RPS)" "$I_RPS >= $MIN_RPS"
  check "cached inflation p50 < $MAX_P50_MS ms ($(pct inflation 50) ms)" "$(pct inflation 50) < $MAX_P50_MS"
  check "no errors ($(errors inflation) and $(errors healthz))" "$(errors inflation) + $(errors healthz) == 0"
  check "inflation >= $MIN_RATIO of /healthz throughput ($RATIO)" "$RATIO >= $MIN_RATIO"
  check "first uncached request < $MAX_FIRST_MS ms ($FIRST_MS ms)" "$FIRST_MS < $MAX_FIRST_MS"
  [[ "$CACHE" == "hit" ]] || { echo "FAIL  the second request was not a cache hit ($CACHE)"; FAIL=1; }
fi
if [[ "$MODE" == all || "$MODE" == axle ]]; then
  printf 'first uncached axle force:      %s ms\n' "$FIRST_AXLE_MS"
  printf 'axle-solved, server side:       contact solve %s ms, report and JSON %s ms a request (mean); contact solve alone (1 connection) %s ms\n' "$SOLVE_MS" "$REPORT_MS" "$SOLVE_1_MS"
  check "cached-pressure axle force, solved per request, p50 < $MAX_AXLE_P50_MS ms ($(pct axle-solved 50) ms)" "$(pct axle-solved 50) < $MAX_AXLE_P50_MS"
  check "every solved request ran the solve (report-cache hits during the runs: $REPORT_HITS_DURING)" "$REPORT_HITS_DURING == 0"
  check "one prepared contact for every load (contact builds: $CONTACT_BUILDS)" "$CONTACT_BUILDS == 1"
  check "no errors ($(errors axle-report-cached), $(errors axle-solved), $(errors axle-solved-1conn))" "$(errors axle-report-cached) + $(errors axle-solved) + $(errors axle-solved-1conn) == 0"
  [[ "$AXLE_CACHE" == "hit" ]] || { echo "FAIL  the second axle-force request was not a cache hit ($AXLE_CACHE)"; FAIL=1; }
fi
if [[ "$MODE" == nonlinear ]]; then
  printf 'nonlinear road, queued to built: %s s\n' "$BUILD_S"
  printf 'nonlinear-solved-1conn, server side: solve %s ms a request (mean)\n' "$NONLINEAR_SOLVE_MS"
  check "cached-pressure nonlinear axle force, one connection, p50 < $MAX_NONLINEAR_P50_MS ms ($(pct nonlinear-solved-1conn 50) ms)" "$(pct nonlinear-solved-1conn 50) < $MAX_NONLINEAR_P50_MS"
  check "no errors ($(errors nonlinear-solved-1conn))" "$(errors nonlinear-solved-1conn) == 0"
fi
exit "$FAIL"
