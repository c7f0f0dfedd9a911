#!/usr/bin/env bash
# Regenerates every figure and table in docs/figures/ (used by docs/control.md):
# flat_steps and the ramps in all three modes, Appendix C, the look-ahead and
# fuel comparisons (`compare`, docs/control.md "Beyond the thesis"), and `analyze`. Batch
# simulator only: no DDS. Run from anywhere: scripts/figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
# WL_BIN=path uses that build instead (the figures are the same in a debug build).
[ -n "${WL_BIN:-}" ] || cargo build --release --quiet
wl=${WL_BIN:-target/release/wheel-loader}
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
# Appendix C: the shipped and the steep inverse-model efficiency slope, with
# and without the pressure filters (config/appendix_c/, docs/control.md "Appendix C").
for v in shipped shipped_unfiltered filtered unfiltered; do
  extra=()
  case $v in
    shipped_unfiltered) extra=(--overlay config/appendix_c/no_filters.yaml) ;;
    filtered) extra=(--overlay config/appendix_c/steep_efficiency.yaml) ;;
    unfiltered) extra=(--overlay config/appendix_c/steep_efficiency.yaml --overlay config/appendix_c/no_filters.yaml) ;;
  esac
  "$wl" simulate config/scenarios/appendix_c.yaml ${extra[@]+"${extra[@]}"} --out "$work/appendix_c-$v" --quiet
  cp "$work/appendix_c-$v/plots/overview.svg" "$dest/appendix_c-$v.svg"
  cp "$work/appendix_c-$v/summary.json" "$dest/appendix_c-$v.summary.json"
done
# Look-ahead control and fuel (docs/control.md "Beyond the thesis"): every
# mode on the ramps at 5, 9, 13, 18 and 22 km/h and on the mixed grades; the
# wrong maps; the fuel strategies (lowest_rpm, then min_fuel by overlay).
compare() { # scenario modes name [overlay...]
  local scn=$1 modes=$2 name=$3
  shift 3
  local extra=()
  for o in "$@"; do extra+=(--overlay "$o"); done
  "$wl" compare "config/scenarios/$scn.yaml" --modes "$modes" "${extra[@]}" --out "$work/cmp-$name" > /dev/null
  for f in md json svg; do cp "$work/cmp-$name/compare.$f" "$dest/compare-$name.$f"; done
}
all=open_loop,feedback,feedback_ff,predictive
for scn in ramp_10deg_low ramp_10deg_mid ramp_10deg ramp_10deg_fast ramp_10deg_high grades; do
  compare "$scn" "$all" "$scn"
done
for scn in ramp_10deg_map_steep ramp_10deg_map_shallow ramp_10deg_map_late ramp_10deg_map_early; do
  compare "$scn" feedback_ff,predictive "$scn"
done
compare flat_steps feedback_ff,predictive flat_steps
for scn in flat_steps ramp_10deg; do
  compare "$scn" feedback_ff,predictive "$scn-min_fuel" config/fuel/min_fuel.yaml
done
# The loading cycle (docs/control.md "The loading cycle"): one cycle drawn
# (simulate's plots/cycle.svg) in three modes, and every mode with both
# strategies compared, its per-cycle table spliced into docs/control.md.
for mode in open_loop feedback_ff predictive; do
  "$wl" simulate config/scenarios/loading_cycle.yaml --mode "$mode" --out "$work/loading_cycle-$mode" --quiet
  cp "$work/loading_cycle-$mode/plots/cycle.svg" "$dest/loading_cycle-$mode-cycle.svg"
done
"$wl" compare config/scenarios/loading_cycle.yaml --modes "$all" --strategies lowest_rpm,min_fuel \
  --update docs/control.md --out "$work/cmp-loading_cycle" > /dev/null
for f in md json svg; do cp "$work/cmp-loading_cycle/compare.$f" "$dest/compare-loading_cycle.$f"; done
# Linear analysis (docs/control.md "Linear analysis"): the thesis's gains,
# then the tuned overlay (config/tuned/, "Tuned gains").
"$wl" analyze --model simplified --out "$work/analyze" > /dev/null
"$wl" analyze --overlay config/tuned/gains.yaml --out "$work/analyze-tuned" > /dev/null
for f in analysis.md analysis.json step.svg bode_low.svg bode_intermediate.svg bode_high.svg; do
  cp "$work/analyze/$f" "$dest/analyze-$f"
  cp "$work/analyze-tuned/$f" "$dest/analyze-tuned-$f"
done
# docs/model.md's joint plant fit.
"$wl" plant-fit --update docs/model.md > /dev/null
# docs/control.md's inverse fit (the optimiser's assumed efficiencies) and its overlay.
"$wl" inverse-fit --write-overlay config/fitted/inverse.yaml --update docs/control.md > /dev/null
# docs/control.md's thesis-vs-project table, from the figures above.
"$wl" thesis-table --figures "$dest" --update docs/control.md > /dev/null
echo "figures written to $dest/"
