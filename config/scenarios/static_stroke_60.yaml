# Thesis static test 2 (fig. 37): pump stroke held at 60 %, engine speed
# stepped from 1100 to 2200 rpm on smooth level ground. Steady speed should
# be almost linear in engine speed.
name: static_stroke_60
description: Pump stroke at 60 %, engine stepped 1100 -> 2200 rpm in 100 rpm steps, level ground
duration_s: 96
commands:
  stroke_percent: [{t_s: 0, value: 60}]
  engine_rpm:
    - {t_s: 0, value: 1100}
    - {t_s: 8, value: 1200}
    - {t_s: 16, value: 1300}
    - {t_s: 24, value: 1400}
    - {t_s: 32, value: 1500}
    - {t_s: 40, value: 1600}
    - {t_s: 48, value: 1700}
    - {t_s: 56, value: 1800}
    - {t_s: 64, value: 1900}
    - {t_s: 72, value: 2000}
    - {t_s: 80, value: 2100}
    - {t_s: 88, value: 2200}
