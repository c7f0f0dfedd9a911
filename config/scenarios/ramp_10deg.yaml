# Thesis ramp test (5.2, figs. 42-45): a flat run-up, a 10 deg ramp 90 m
# long, flat ground after it. The thesis's machine enters the ramp at about
# 23 s and, with feedback, needs 25 s to climb it (about 13 km/h).
name: ramp_10deg
description: Cruise at 13 km/h over a flat run-up, a 10 deg ramp of 90 m and flat ground after
duration_s: 60
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 75, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 150, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 13}
