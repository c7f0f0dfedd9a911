# A 10 deg descent at 10 km/h: level run-up, 80 m down, level after. The
# grade feeds back m g (sin 10 deg - f_r cos 10 deg) v, about 16.8 kW at
# 10 km/h, into the drive; the pump carries it to the engine, which absorbs
# it with its motoring drag (machine.engine.motoring_torque). docs/control.md
# ("Braking on descents") gives the figures.
name: descent_10deg
description: 10 km/h down a 10 deg descent (level run-up, 80 m down, level after)
duration_s: 60
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 40, slope_deg: 0}
    - {name: descent, length_m: 80, slope_deg: -10}
    - {name: level, length_m: 60, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 10}
