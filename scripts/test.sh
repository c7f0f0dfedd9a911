#!/usr/bin/env bash
# Every test of the project: formatting, lints, docs, the purity of the
# core crates, and the whole test suite. The suite runs inside a private
# network namespace (scripts/in-netns) so that no test can put DDS traffic
# on the host's network.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== fmt"; cargo fmt --all -- --check
echo "== clippy"; cargo clippy --workspace --all-targets --locked -- -D warnings
echo "== doc"; RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

echo "== core crates depend on no DDS, async runtime, clock or I/O crate"
for core in wl-model wl-control wl-sim wl-node-core; do
  bad=$(cargo tree -p "$core" -e normal --prefix none --locked | grep -E '^(ros2-client|rustdds|tokio|futures|log|mio|rand) ' || true)
  if [ -n "$bad" ]; then echo "$core depends on: $bad" >&2; exit 1; fi
done

echo "== build tests (network available for crates.io)"
cargo test --workspace --locked --no-run
echo "== tests (inside a private network namespace)"
scripts/in-netns cargo test --workspace --locked --offline
echo "== interop with stock ROS 2 peers (Cyclone DDS, rosbags; own venv; inside a private network namespace)"
tests/interop/run.sh

echo "== fuzz (bounded; FUZZ_SECONDS per target, default 60)"
if command -v cargo-fuzz >/dev/null 2>&1; then
  scripts/fuzz.sh
else
  echo "cargo-fuzz is not installed: fuzzing skipped (cargo install cargo-fuzz --locked; .ci/run does)"
fi
