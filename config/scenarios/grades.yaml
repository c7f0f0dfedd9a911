# Several grades up and down at 5 km/h, one steeper than the thesis's 10 deg
# limit (13 deg). The thesis (5.3): above 10 deg the machine "may stop
# completely for a short time, especially at low velocity". Physics bounds
# the grades at this speed for any controller (docs/control.md): 14 deg up
# needs more than the 350 bar relief at the motors' low-speed efficiency;
# the descents are held by hydrostatic braking into the engine's motoring
# drag (docs/control.md, "Braking on descents").
name: grades
description: 5 km/h over +6, -5, +13, -6 and +8 deg grades with level stretches between
duration_s: 190
mode: predictive
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 25, slope_deg: 0}
    - {name: up_6, length_m: 25, slope_deg: 6}
    - {name: level_1, length_m: 10, slope_deg: 0}
    - {name: down_5, length_m: 25, slope_deg: -5}
    - {name: level_2, length_m: 10, slope_deg: 0}
    - {name: up_13, length_m: 30, slope_deg: 13}
    - {name: level_3, length_m: 10, slope_deg: 0}
    - {name: down_6, length_m: 25, slope_deg: -6}
    - {name: level_4, length_m: 10, slope_deg: 0}
    - {name: up_8, length_m: 25, slope_deg: 8}
    - {name: top, length_m: 60, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 5}
