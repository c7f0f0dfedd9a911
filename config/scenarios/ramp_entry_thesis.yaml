# The thesis's ramp entry as it ran it (3.4, figs. 32-35): feedback only, the
# engine near 1000 rpm when the machine reaches the 10 deg ramp at about
# 23 s, the differential pressure rising from about 20 to about 250 bar over
# about 2 s (23-25 s), the engine taking about 2 s from 1000 to 2000 rpm, a
# large tracking error between 23 and 26 s. The thesis does not print this
# run's setpoint; an engine near 1000 rpm on level ground puts it under
# 9 km/h (stroke 0.8 at 1000 rpm, thesis 2.12), and here the optimiser
# holds 8 km/h at 992 rpm (9 km/h: 1109 rpm). The ramp's foot is a 4 m
# vertical curve (terrain.transition_m) that gives the thesis's 2 s pressure
# rise at that speed, where a sharp joint, felt over one wheelbase, gives
# 0.8 s (docs/control.md "Ramp entry as the thesis ran it").
name: ramp_entry_thesis
description: Feedback only at 8 km/h, the engine near 1000 rpm, into a 10 deg ramp whose foot is a 4 m vertical curve
duration_s: 70
mode: feedback
terrain:
  friction: 0.8
  transition_m: 4.0
  segments:
    - {name: run_up, length_m: 52, slope_deg: 0}
    - {name: ramp, length_m: 90, slope_deg: 10}
    - {name: top, length_m: 50, slope_deg: 0}
setpoint:
  - {t_s: 0, speed_kmh: 8}
