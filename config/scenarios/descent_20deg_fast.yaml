# A 20 deg descent at 20 km/h: level run-up, 120 m down, level after. The
# circuit holds the torque, but the power (about 50 kW from the grade) is
# more than the engine's motoring drag absorbs below 2600 rpm: hydrostatic
# braking alone drives the engine past it; the service brake takes what the
# engine cannot (cruise_controller.service_brake.engine_speed_on_rpm).
# docs/control.md ("The service brake") gives the figures.
name: descent_20deg_fast
description: 20 km/h down a 20 deg descent, beyond what the engine absorbs below 2600 rpm (level run-up, 120 m down, level after)
duration_s: 40
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 60, slope_deg: 0}
    - {name: descent, length_m: 120, slope_deg: -20}
    - {name: level, length_m: 80, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 20}
