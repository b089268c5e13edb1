#!/usr/bin/env bash
# Fuzzes the inputs the service and the CLI read, each target for a bounded time
# (not in CI): `spec` (a tire spec parsed and validated), `job_request` (a job
# request body read and checked as POST /v1/jobs does) and `query` (every route's
# query extractor and the checks the route makes on a stored tire). A target fails
# on a panic, a refusal that is not a 4xx, or a 422 that names no field.
#
#   scripts/fuzz.sh                    # every target, 300 s each
#   SECONDS_EACH=60 scripts/fuzz.sh spec query
#   scripts/fuzz.sh --cmin [TARGET...] # fold what the runs found into the corpus
#
# Installs cargo-fuzz (pinned) when it is missing. It runs on the stable toolchain:
# without a sanitizer (--sanitizer none) cargo-fuzz passes no unstable flag, and
# libFuzzer's coverage instrumentation (-Cpasses=sancov-module and its -Cllvm-args)
# is made of stable options. The targets' own assertions and Rust's checks (debug
# assertions, overflow checks) catch what a sanitizer would not reach in safe code.
#
# Inputs of each target, in fuzz/:
#   seeds/<target>   hand-written (the cases, a few requests and queries), checked in
#   corpus/<target>  the minimized corpus of earlier runs, checked in; a run starts
#                    from it and from the seeds, and never writes to either
#   grown/<target>   what a run finds new (not checked in)
# `--cmin` merges grown/<target> into corpus/<target> and minimizes it in place
# (`cargo fuzz cmin`, none over MAX_LEN bytes), then empties grown/<target>; commit
# corpus/ after it. It keeps, smallest first, each input that reaches an edge no
# kept one reached (-use_counters=0): the same edges as a merge that also keeps every
# new hit count of an edge, in about a third of the inputs; a run finds the counts
# again in its first seconds. A failing input is
# written to artifacts/<target>/, with the run's log and final stats in
# artifacts/<target>/log (cmin's in artifacts/<target>/cmin.log).
# tests/input_properties.rs runs the checked-in corpus and seeds through the
# targets' checks (fuzz/checks.rs) in the normal test suite.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"

VERSION=0.13.2
SECONDS_EACH=${SECONDS_EACH:-300}
# The checked-in corpus holds no input longer than this; a run tries no longer one.
MAX_LEN=${MAX_LEN:-4096}
CMIN=0
if [ "${1:-}" = "--cmin" ]; then
  CMIN=1
  shift
fi
TARGETS=("$@")
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(spec job_request query)

if [ "$(cargo fuzz --version 2>/dev/null)" != "cargo-fuzz $VERSION" ]; then
  cargo install cargo-fuzz --version "$VERSION" --locked
fi
# The dependencies are built lightly optimised (fuzz/Cargo.toml), in parallel units.
cargo fuzz build --sanitizer none --codegen-units 16 2>&1 | tail -n 3

status=0
for target in "${TARGETS[@]}"; do
  mkdir -p "corpus/$target" "grown/$target" "artifacts/$target"
  if [ "$CMIN" = 1 ]; then
    before=$(find "corpus/$target" "grown/$target" -type f | wc -l)
    cp -r "grown/$target/." "corpus/$target/"
    if cargo fuzz cmin --sanitizer none --codegen-units 16 "$target" "corpus/$target" -- \
      -max_len="$MAX_LEN" -use_counters=0 -print_final_stats=1 >"artifacts/$target/cmin.log" 2>&1; then
      find "grown/$target" -type f -delete
      echo "== $target: $before inputs -> $(find "corpus/$target" -type f | wc -l)" \
        "($(cat "corpus/$target"/* | wc -c) bytes)"
    else
      status=1
      tail -n 20 "artifacts/$target/cmin.log" >&2
    fi
    grep -E "^MERGE-OUTER|^#[0-9]+.*(INITED|DONE)" "artifacts/$target/cmin.log" || true
    continue
  fi
  echo "== $target, ${SECONDS_EACH} s"
  if ! cargo fuzz run --sanitizer none --codegen-units 16 "$target" \
    "grown/$target" "corpus/$target" "seeds/$target" -- \
    -dict=json.dict -max_total_time="$SECONDS_EACH" -max_len="$MAX_LEN" \
    -artifact_prefix="artifacts/$target/" -print_final_stats=1 2>"artifacts/$target/log"; then
    status=1
    grep -m 3 -A 3 "panicked\|ERROR" "artifacts/$target/log" >&2 || true
  fi
  grep -E "^#[0-9]+.*(INITED|DONE)|^Done|stat::number_of_executed_units|stat::average_exec_per_sec" \
    "artifacts/$target/log" || true
done
exit "$status"
