# Monte Carlo over the thesis ramp (config/scenarios/ramp_10deg.yaml): 1000
# runs, each parameter drawn uniformly from its range by a generator seeded
# with `seed`, so the same spec gives the same runs on any machine and in
# any shard. The controller's feedback authority and the operator's speed
# vary with the machine and the ground.
#   wheel-loader sweep config/sweeps/ramp_monte_carlo.yaml --out out/mc
#   wheel-loader sweep config/sweeps/ramp_monte_carlo.yaml --out out/mc-2 --shard 2/4
# The format is in docs/sweep.md.
scenario: ../scenarios/ramp_10deg.yaml
params: ../iha_machine.yaml
model: simplified
sample: {random: {runs: 1000, seed: 7}}
parameters:
  - {name: machine.vehicle.mass_kg, range: [3500, 5000]}
  - {node: cruise_controller, name: feedback_authority, range: [0.1, 0.4]}
fields:
  - {name: terrain.segments.ramp.slope_deg, range: [4, 14]}
  - {name: terrain.friction, range: [0.4, 0.9]}
  - {name: setpoint.0.speed_kmh, range: [8, 16]}
plots:
  - {x: scenario/terrain.segments.ramp.slope_deg, y: [max_dip_on_grades_kmh, ramp.min_speed_kmh, peak_dp_bar]}
  - {x: cruise_controller/feedback_authority, y: [mean_abs_error_on_grades_kmh, ramp.exit_overshoot_percent]}
