# ramp_10deg (13 km/h, 90 m at 10 deg) with a wrong map for the look-ahead:
# the map has the ramp 2 deg shallower than it is. Only mode predictive reads the map.
name: ramp_10deg_map_shallow
description: ramp_10deg, but the map has the ramp 2 deg shallower than it is
duration_s: 60
mode: predictive
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 75, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 150, slope_deg: 0}
controller_map: {slope_error_deg: -2, shift_m: 0}
setpoint:
  - {t_s: 0, speed_kmh: 13}
