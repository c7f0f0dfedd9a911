#!/usr/bin/env bash
# Regenerates every figure and table in docs/figures/ (used by docs/control.md):
# flat_steps and the ramps in all three modes, Appendix C, and `analyze`. Batch
# simulator only: no DDS. Run from anywhere: scripts/figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
wl=target/release/wheel-loader
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
dest=docs/figures
mkdir -p "$dest"
for scn in flat_steps ramp_10deg ramp_10deg_low ramp_10deg_high; do
  for mode in open_loop feedback feedback_ff; do
    "$wl" simulate "config/scenarios/$scn.yaml" --mode "$mode" --out "$work/$scn-$mode" --quiet
    cp "$work/$scn-$mode/plots/overview.svg" "$dest/$scn-$mode.svg"
    cp "$work/$scn-$mode/summary.json" "$dest/$scn-$mode.summary.json"
  done
done
# Appendix C: the steep inverse-model efficiency slope with and without the
# pressure filters (config/appendix_c/, docs/control.md "Appendix C").
for v in filtered unfiltered; do
  extra=(--overlay config/appendix_c/steep_efficiency.yaml)
  [ "$v" = unfiltered ] && extra+=(--overlay config/appendix_c/no_filters.yaml)
  "$wl" simulate config/scenarios/appendix_c.yaml "${extra[@]}" --out "$work/appendix_c-$v" --quiet
  cp "$work/appendix_c-$v/plots/overview.svg" "$dest/appendix_c-$v.svg"
  cp "$work/appendix_c-$v/summary.json" "$dest/appendix_c-$v.summary.json"
done
"$wl" analyze --model simplified --out "$work/analyze" > /dev/null
for f in analysis.md analysis.json step.svg bode_low.svg bode_intermediate.svg bode_high.svg; do
  cp "$work/analyze/$f" "$dest/analyze-$f"
done
echo "figures written to $dest/"
