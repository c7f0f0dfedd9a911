#!/usr/bin/env bash
# Every test of the project: formatting, lints, docs, the purity of the
# core crates, and the whole test suite. The suite runs inside a private
# network namespace (scripts/in-netns) so that no test can put DDS traffic
# on the host's network.
set -euo pipefail
cd "$(dirname "$0")/.."
# Retries of a failed wall-clock DDS test (load); more than this is a failure.
DDS_RETRIES="${DDS_RETRIES:-2}"

echo "== fmt"; cargo fmt --all -- --check
echo "== clippy"; cargo clippy --workspace --all-targets --locked -- -D warnings
# --all-targets leaves out test targets with `test = false` (the dds target).
cargo clippy --test dds --locked -- -D warnings
echo "== doc"; RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

echo "== core crates depend on no DDS, async runtime, clock or I/O crate"
for core in wl-attitude wl-model wl-control wl-sim wl-node-core; do
  bad=$(cargo tree -p "$core" -e normal --prefix none --locked | grep -E '^(ros2-client|rustdds|tokio|futures|log|mio|rand) ' || true)
  if [ -n "$bad" ]; then echo "$core depends on: $bad" >&2; exit 1; fi
done

echo "== build tests (network available for crates.io)"
cargo test --workspace --locked --no-run
cargo test --test dds --locked --no-run
echo "== tests: deterministic (cores on virtual time, batch simulator, CLI; inside a private network namespace all the same)"
scripts/in-netns cargo test --workspace --locked --offline
echo "== tests: the node set over DDS (wall clock, load sensitive: up to $DDS_RETRIES retries each; inside a private network namespace)"
# cargo-nextest runs each test in its own process and retries a failed one;
# a test that passes on a retry is counted FLAKY in the summary line.
run_ignored=default
if chrt -f 7 true 2>/dev/null; then
  run_ignored=all
else
  echo "SCHED_FIFO is not permitted here (chrt -f 7 true failed): nodes_launch_realtime_* stays ignored"
fi
scripts/in-netns cargo nextest run --test dds --locked --offline --no-fail-fast \
  --retries "$DDS_RETRIES" --run-ignored "$run_ignored" --final-status-level flaky \
  --hide-progress-bar
echo "== interop with stock ROS 2 peers (Cyclone DDS, rosbags; own venv; inside a private network namespace)"
tests/interop/run.sh

echo "== fuzz (bounded; FUZZ_SECONDS per target, default 60)"
if command -v cargo-fuzz >/dev/null 2>&1; then
  scripts/fuzz.sh
else
  echo "cargo-fuzz is not installed: fuzzing skipped (cargo install cargo-fuzz --locked; .ci/run does)"
fi
