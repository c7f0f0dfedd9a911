# The thesis's ramp (90 m at 10 deg) at 18 km/h: the highest speed the
# machine holds on 10 deg with a margin. At full stroke and 2200 rpm it
# holds 19.1 km/h there (241 bar: the pump's volumetric efficiency, Table 2,
# caps the flow), so at 22 km/h (ramp_10deg_high) the climb is a steady
# flow limit that no controller can remove; 18 km/h leaves the feedback
# 0.05-0.1 of stroke.
name: ramp_10deg_fast
description: Cruise at 18 km/h over a flat run-up, a 10 deg ramp of 90 m and flat ground after
duration_s: 60
mode: predictive
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 100, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 150, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 18}
