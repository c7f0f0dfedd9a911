#!/usr/bin/env bash
# Runs each cargo-fuzz target (fuzz/fuzz_targets) for a bounded time:
# FUZZ_SECONDS per target (default 60). New corpus entries go to
# fuzz/corpus/<target>; a crash leaves its input in fuzz/artifacts/ and
# fails the script. Needs cargo-fuzz (`cargo install cargo-fuzz`); the
# stable toolchain is asked for nightly flags with RUSTC_BOOTSTRAP=1.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
export RUSTC_BOOTSTRAP=1
log=$(mktemp)
trap 'rm -f "$log"' EXIT
for target in params scenario cdr; do
  echo "== fuzz $target for ${seconds}s"
  status=0
  cargo fuzz run "$target" "fuzz/corpus/$target" -- \
    -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=65536 -print_final_stats=1 \
    > "$log" 2>&1 || status=$?
  grep -E "stat::number_of_executed_units|stat::new_units_added|SUMMARY|panicked|deadly signal" "$log" || true
  if [ "$status" -ne 0 ]; then
    tail -40 "$log" >&2
    echo "fuzz target $target failed (exit $status); input in fuzz/artifacts/$target/" >&2
    exit 1
  fi
done
