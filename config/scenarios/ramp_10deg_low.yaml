# The thesis's ramp (90 m at 10 deg) at a low cruise speed (5 km/h), for
# comparing the modes across the gain regions (see ramp_10deg for the
# thesis's own 13 km/h run).
name: ramp_10deg_low
description: Cruise at 5 km/h over a flat run-up, a 10 deg ramp of 90 m and flat ground after
duration_s: 130
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 30, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 150, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 5}
