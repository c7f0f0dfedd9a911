# A 22 deg descent at 10 km/h: level run-up, 80 m down, level after. The
# grade's torque at the wheels needs more than the relief's 350 bar of
# braking pressure: hydrostatic braking alone lets the oil pass the relief
# and the machine runs away; the service brake takes what the circuit
# cannot (cruise_controller.service_brake.pressure_on_bar). docs/control.md
# ("The service brake") gives the figures.
name: descent_22deg
description: 10 km/h down a 22 deg descent, beyond what hydrostatic braking holds (level run-up, 80 m down, level after)
duration_s: 60
mode: feedback_ff
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 40, slope_deg: 0}
    - {name: descent, length_m: 80, slope_deg: -22}
    - {name: level, length_m: 60, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 10}
