# ramp_10deg (the thesis's ramp at 13 km/h) in mode predictive: the node
# set's look-ahead reads /terrain_ahead and /odom (tests/nodes.rs checks it
# against the batch run; `compare` runs any mode on ramp_10deg itself).
name: ramp_10deg_predictive
description: Cruise at 13 km/h over a flat run-up, a 10 deg ramp of 90 m and flat ground after, look-ahead control
duration_s: 60
mode: predictive
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 75, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 150, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 13}
