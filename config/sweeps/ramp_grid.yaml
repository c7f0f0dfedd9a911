# A grid over the thesis ramp (config/scenarios/ramp_10deg.yaml): machine
# mass x ramp grade x surface friction, 4 x 4 x 2 = 32 runs, on the
# elaborated model (the simplified one has no tyres, so no friction).
#   wheel-loader sweep config/sweeps/ramp_grid.yaml --out out/ramp_grid
# The format is in docs/sweep.md.
scenario: ../scenarios/ramp_10deg.yaml
params: ../iha_machine.yaml
model: elaborated
sample: grid
parameters:
  - {name: machine.vehicle.mass_kg, values: [3500, 4000, 4500, 5000]}
fields:
  - {name: terrain.segments.ramp.slope_deg, range: [6, 12], steps: 4}
  - {name: terrain.friction, values: [0.5, 0.8]}
plots:
  - {x: scenario/terrain.segments.ramp.slope_deg, y: [ramp.traverse_s, ramp.min_speed_kmh, peak_dp_bar]}
  - {x: machine.vehicle.mass_kg, y: [max_dip_on_grades_kmh, fuel_g]}
