# Appendix C operating point: a slow climb (5 km/h) up a long 4 deg grade,
# with feedback. With the steep inverse-model efficiency slope
# (config/appendix_c/steep_efficiency.yaml) and no pressure filters the
# pressure loop oscillates (about 0.9 Hz, 80-180 bar); with the thesis's
# G1/G2 filters it is steady. With the shipped slope it is steady either way.
name: appendix_c
description: Slow climb at 5 km/h up a 4 deg grade, the pressure-loop operating point of Appendix C
duration_s: 80
mode: feedback
terrain:
  friction: 0.8
  segments:
    - {name: run_up, length_m: 60, slope_deg: 0}
    - {name: grade, length_m: 400, slope_deg: 4}
setpoint:
  - {t_s: 0, speed_kmh: 5}
