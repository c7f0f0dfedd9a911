#!/usr/bin/env bash
# Rewrites the generated tables of docs/reference/ (parameters, topics) from
# the code, through the tests that otherwise check them. The QoS matrix is
# measured by the interop suite: `WL_REGENERATE_DOCS=1 tests/interop/run.sh`.
set -euo pipefail
cd "$(dirname "$0")/.."
WL_REGENERATE_DOCS=1 cargo test --locked --test system docs_reference
